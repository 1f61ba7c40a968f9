"""Benchmarks of sprayplan (run as modules, e.g. ``python -m benchmarks.bench_ik``)."""
