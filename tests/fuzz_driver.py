"""The driver of ``make fuzz``: a million inputs in-process, seeded, resumable, bounded per input.

Input ``i`` of seed ``S`` is a pure function of ``(S, i)`` (``random.Random``), so a run can stop
and resume (``--state``: the next index and the counts, saved every :data:`CHECKPOINT` inputs)
and any input can be regenerated from its index.  Each input is one of:

* a reader input (:data:`tests.fuzz_readers.READERS`): a valid seed of
  :mod:`tests.fuzz_seeds` changed by byte-level edits (awkward tokens, random bytes, deletions,
  duplicated or repeated lines, truncation) or typed edits (a TOML value replaced, deleted or
  added; a CSV cell replaced), fed to its reader (contract: :mod:`tests.fuzz_readers`);
* a command line (:mod:`tests.fuzz_cli`): random arguments to every sub-command, run through
  ``cli.main`` (or only its parser, for the commands that would start long work).

Per input: a wall-clock bound (:data:`INPUT_TIMEOUT_S`, SIGALRM; an input that overran it is a
hang even when its exception was swallowed) and a memory bound for the whole process
(``RLIMIT_AS``, :data:`MEMORY_HEADROOM_BYTES` above the footprint after the imports: a runaway
allocation is a MemoryError, i.e. a crash).  After each input: no file left in the reader's
directory but its input, nothing new in the command sandbox (staging directories, created
parents, lock files), no child process, no extra thread.  A crash, hang or leftover is written
to ``--crash-dir`` with its index and traceback.  Exit status 1 when any was found.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import resource
import shutil
import signal
import sys
import tempfile
import threading
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import tomllib  # noqa: E402

from tests.fuzz_inputs import TOKENS, dump_toml  # noqa: E402
from tests.fuzz_readers import INPUT_TIMEOUT_S, Hang, run_reader  # noqa: E402
from tests.fuzz_seeds import EXT, KINDS, MESH_EXT, SEEDS, URDF_TOML, write_support  # noqa: E402

#: Inputs between two saves of the state file.
CHECKPOINT = 2000
#: assumption: no reader needs 2 GiB beyond the imported libraries for a file of a few kB.
MEMORY_HEADROOM_BYTES = 2 * 1024**3
#: Largest input file. assumption: 1 MB is far beyond any seed's structure (the seeds are a few
#: kB); a larger input (a 200 kB line repeated 1000 times: 200 MB) only measures the reader's
#: linear speed, and its seconds would count as a hang on a loaded machine.
MAX_INPUT_BYTES = 1_000_000
#: What each input is (weights): every reader, and the command line.
FAMILIES = {"waypoints": 8, "trajectory": 2, "job": 2, "robot": 2, "urdf": 3, "mesh": 3, "cli": 3}
#: Tokens this issue's fixes are about, on top of tests.fuzz_inputs.TOKENS.
EXTRA_TOKENS = [
    b"5_0",
    "\u0663".encode(),  # ARABIC-INDIC DIGIT THREE
    "1\u00a0".encode(),  # a non-breaking space
    b'"1',
    b"\x0c",
    "\u2028".encode(),
    b"\x0b",
    b"../../../../etc/passwd",
    b"1e-300",
    b"1e300",
]
ALL_TOKENS = TOKENS + EXTRA_TOKENS
CELLS = [
    "abc", "nan", "inf", "-inf", "1e999", "", "0", "-0", "1e308", "1e-320", "1e300", "-1e300",
    "0x1p3", " ", '"1"', '"1', "--1", "1e6", "1e7", "5_0", "\u0663", "1\u00a0", "1\x0c", "\u2028",
]  # fmt: skip


# ----------------------------------------------------------------------------------- mutators
def _toml_value(rng: random.Random) -> Any:
    pick = rng.randrange(11)
    if pick == 0:
        return rng.randint(-(2**63), 2**63 - 1)
    if pick == 1:
        return rng.choice([0, -1, 1, 2, 7, 1000000])
    if pick == 2:
        return rng.choice([float("nan"), float("inf"), -float("inf"), 1e-300, 1e300, -5.0, 0.5])
    if pick == 3:
        return rng.uniform(-1e3, 1e3)
    if pick == 4:
        return "".join(chr(rng.randrange(32, 0x3000)) for _ in range(rng.randrange(8)))
    if pick == 5:
        return rng.choice(["", "suspended7", "qp", "circle", "shell", "\x00", "../../etc/passwd"])
    if pick == 6:
        return rng.random() < 0.5
    if pick == 7:
        return [rng.choice([0.0, 1.0, -1.0, 1e300, float("nan")]) for _ in range(rng.randrange(8))]
    if pick == 8:
        return [rng.randint(-10, 10) for _ in range(rng.randrange(8))]
    if pick == 9:
        return [rng.choice(["a", "", "q1"]) for _ in range(rng.randrange(4))]
    return {rng.choice(["a", "joint", "mass"]): rng.randint(-3, 3)}


def _paths(d: Any, prefix: tuple = ()) -> list[tuple]:
    out: list[tuple] = []
    if isinstance(d, dict):
        for k, v in d.items():
            out.append(prefix + (k,))
            out.extend(_paths(v, prefix + (k,)))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            if isinstance(v, dict):
                out.extend(_paths(v, prefix + (i,)))
    return out


_PARSED: dict[bytes, bytes] = {}


def toml_edit(rng: random.Random, seed: bytes) -> bytes:
    """A TOML seed with 1-3 values set, deleted or added."""
    import pickle

    if seed not in _PARSED:  # parse each seed once; a pickle round trip is a fast deep copy
        _PARSED[seed] = pickle.dumps(tomllib.loads(seed.decode()))
    data = pickle.loads(_PARSED[seed])
    for _ in range(rng.randint(1, 3)):
        paths = _paths(data)
        op = rng.choice(["set", "set", "set", "delete", "add"]) if paths else "add"
        if op == "add":
            data[rng.choice(["x", "joint_names", "inertia", "speed", "zz"])] = _toml_value(rng)
            continue
        path = rng.choice(paths)
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        if op == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = _toml_value(rng)
    return dump_toml(data).encode()


def csv_edit(rng: random.Random, seed: bytes) -> bytes:
    """A CSV seed with 1-3 cells replaced."""
    lines = seed.decode().split("\n")
    for _ in range(rng.randint(1, 3)):
        i = rng.randrange(len(lines))
        cells = lines[i].split(",")
        cells[rng.randrange(len(cells))] = rng.choice(CELLS)
        lines[i] = ",".join(cells)
    return "\n".join(lines).encode()


def byte_edit(rng: random.Random, seed: bytes) -> bytes:
    """A seed with 1-4 byte-level edits."""
    data = bytearray(seed)
    for _ in range(rng.randint(1, 4)):
        op = rng.choice(["token"] * 3 + ["insert", "delete", "truncate", "lines"])
        pos = rng.randrange(max(len(data), 1))
        if op == "token":
            data[pos : pos + rng.randrange(13)] = rng.choice(ALL_TOKENS)
        elif op == "insert":
            data[pos:pos] = rng.randbytes(rng.randint(1, 16))
        elif op == "delete":
            del data[pos : pos + rng.randint(1, 64)]
        elif op == "truncate":
            del data[pos:]
        else:
            lines = bytes(data).split(b"\n")
            i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
            how = rng.randrange(4)
            if how == 0:
                lines.insert(i, lines[i])
            elif how == 1:
                del lines[i]
            elif how == 2:
                lines[i : i + 1] = [lines[i]] * rng.choice([2, 10, 1000])
            else:
                lines[i], lines[j] = lines[j], lines[i]
            data = bytearray(b"\n".join(lines))
    return bytes(data[:MAX_INPUT_BYTES])


def reader_input(rng: random.Random, kind: str) -> tuple[str, bytes, str]:
    """``(kind, data, ext)`` of one reader input."""
    typed = rng.random() < 0.4
    if kind == "urdf" and typed:
        return "robot", toml_edit(rng, URDF_TOML), "toml"
    seeds = SEEDS[kind]
    # half of the robot inputs from the small seed (the bundled files take most of the time in
    # tomllib, the same for every mutation of them)
    seed = seeds[-1] if kind == "robot" and rng.random() < 0.5 else rng.choice(seeds)
    ext = MESH_EXT.get(seed, EXT[kind])
    if typed and kind in ("job", "robot"):
        return kind, toml_edit(rng, seed), "toml"
    if typed and kind in ("waypoints", "trajectory"):
        return kind, csv_edit(rng, seed), "csv"
    return kind, byte_edit(rng, seed), ext


def input_of(seed: int, index: int) -> tuple[str, Any]:
    """Input ``index`` of ``seed``: ``("cli", argv)`` or ``(kind, (kind, data, ext))``."""
    rng = random.Random(seed * 1_000_000_007 + index)
    family = rng.choices(list(FAMILIES), weights=list(FAMILIES.values()))[0]
    if family == "cli":
        from tests.fuzz_cli import cli_case

        return "cli", cli_case(rng)
    return family, reader_input(rng, family)


# ----------------------------------------------------------------------------------- driver
class _silence_fd:
    """Redirect a file descriptor to /dev/null inside a ``with`` block (C-level output)."""

    def __init__(self, fd: int):
        self.fd = fd

    def __enter__(self) -> None:
        sys.stderr.flush()
        self.saved = os.dup(self.fd)
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, self.fd)
        os.close(null)

    def __exit__(self, *exc: Any) -> None:
        sys.stderr.flush()
        os.dup2(self.saved, self.fd)
        os.close(self.saved)


class _Bounds:
    """Time bound per input (SIGALRM) and memory bound of the process (RLIMIT_AS)."""

    def __init__(self) -> None:
        signal.signal(signal.SIGALRM, self._alarm)
        vm = _vm_size()
        if vm:
            limit = vm + MEMORY_HEADROOM_BYTES
            resource.setrlimit(
                resource.RLIMIT_AS, (limit, resource.getrlimit(resource.RLIMIT_AS)[1])
            )

    @staticmethod
    def _alarm(signum: int, frame: Any) -> None:  # noqa: ARG004
        raise Hang(f"input took more than {INPUT_TIMEOUT_S} s")

    def arm(self) -> None:
        signal.setitimer(signal.ITIMER_REAL, INPUT_TIMEOUT_S)

    def disarm(self) -> None:
        signal.setitimer(signal.ITIMER_REAL, 0)


def _vm_size() -> int | None:
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmSize:"):
                return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _record(crash_dir: Path, index: int, what: str, case: Any, text: str) -> None:
    crash_dir.mkdir(parents=True, exist_ok=True)
    base = crash_dir / f"{what}-{index}"
    if isinstance(case, tuple) and len(case) == 3:
        base.with_suffix("." + case[2]).write_bytes(case[1])
    else:
        base.with_suffix(".argv.json").write_text(json.dumps(case))
    base.with_suffix(".txt").write_text(text)


def _one(case_kind: str, case: Any, workdir: Path, sandbox: Any) -> str:
    """Run one input; its outcome (``ok``, ``input_error``, ``other_error``, ``exit<N>``)."""
    if case_kind == "cli":
        return sandbox.run(case)
    kind, data, ext = case
    return run_reader(kind, data, workdir, ext)


def _leftovers(workdir: Path, expected: set[str], threads: int) -> list[str]:
    import multiprocessing as mp

    found = [f"file {n}" for n in sorted(set(os.listdir(workdir)) - expected)]
    found += [f"child pid {p.pid}" for p in mp.active_children()]
    if threading.active_count() > threads:
        found.append(f"{threading.active_count() - threads} extra thread(s)")
    return found


def fuzz(
    inputs: int, seed: int = 0, state: Path | None = None, crash_dir: Path | None = None
) -> dict[str, Any]:
    """Run inputs ``[start, inputs)`` of ``seed`` (start from ``state`` when it exists)."""
    import warnings

    from tests.fuzz_cli import Sandbox

    st = {"seed": seed, "next": 0, "counts": {}, "seconds": 0.0}
    if state is not None and state.exists():
        saved = json.loads(state.read_text())
        if saved.get("seed") == seed:
            st = saved
    counts = Counter(st["counts"])
    crash_dir = crash_dir or Path("fuzz-crashes")
    workdir = Path(tempfile.mkdtemp(prefix="sprayplan-fuzz-", dir=_fast_tmp()))
    write_support(workdir)
    expected = set(os.listdir(workdir)) | {
        "in.csv", "traj.csv", "in.toml", "in.urdf", "robot.toml", "urdf_robot.toml",
    } | {f"in.{e}" for e in ("stl", "obj")}  # fmt: skip
    sandbox = Sandbox(Path(tempfile.mkdtemp(prefix="sprayplan-fuzz-cli-", dir=_fast_tmp())))
    _warm_up()
    bounds = _Bounds()
    threads = threading.active_count()
    t0, done0 = time.monotonic(), st["next"]
    try:
        with _silence_fd(2), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            for i in range(st["next"], inputs):
                what, case = input_of(seed, i)
                t_in = time.monotonic()
                bounds.arm()
                try:
                    outcome = _one(what, case, workdir, sandbox)
                    bounds.disarm()
                    if time.monotonic() - t_in > INPUT_TIMEOUT_S:
                        raise Hang("overran its time bound (the alarm was swallowed)")
                    counts[outcome] += 1
                except KeyboardInterrupt:
                    bounds.disarm()
                    raise
                except Hang:
                    bounds.disarm()
                    counts["hang"] += 1
                    _record(crash_dir, i, f"hang-{what}", case, traceback.format_exc())
                except BaseException:  # noqa: BLE001 - every other exception is a finding
                    bounds.disarm()
                    counts["crash"] += 1
                    _record(crash_dir, i, f"crash-{what}", case, traceback.format_exc())
                left = _leftovers(workdir, expected, threads)
                left += sandbox.leftovers() if what == "cli" else []
                if left:
                    counts["leftover"] += 1
                    _record(crash_dir, i, f"leftover-{what}", case, "\n".join(left))
                    sandbox.reset()
                counts["tried"] += 1
                counts[what] += 1
                st["next"] = i + 1
                if state is not None and (i + 1) % CHECKPOINT == 0:
                    _save(state, st, counts, t0, done0)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        if state is not None:
            _save(state, st, counts, t0, done0)
        shutil.rmtree(workdir, ignore_errors=True)
        sandbox.close()
    st["counts"] = dict(counts)
    return st


def _warm_up() -> None:
    """One-off costs of a process (matplotlib's font set-up on its first text) before the time
    bounds start: they belong to no input."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    fig.text(0.5, 0.5, "warm-up")
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)


def _fast_tmp() -> str | None:
    """A RAM file system for the many small input files when there is one (else the default)."""
    return "/dev/shm" if os.access("/dev/shm", os.W_OK) else None


def _save(state: Path, st: dict, counts: Counter, t0: float, done0: int) -> None:
    st = dict(st, counts=dict(counts))
    st["seconds"] = st.get("seconds", 0.0) + 0.0
    st["this_run_seconds"] = time.monotonic() - t0
    st["this_run_inputs"] = st["next"] - done0
    tmp = state.with_suffix(".tmp")
    tmp.write_text(json.dumps(st, indent=1))
    os.replace(tmp, state)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="make fuzz: every reader and the command line")
    ap.add_argument("--inputs", type=int, default=1_000_000, help="total inputs (default 1e6)")
    ap.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    ap.add_argument("--state", default=None, help="state file: resume from it, save to it")
    ap.add_argument("--crash-dir", default="fuzz-crashes", help="where findings are written")
    args = ap.parse_args(argv)
    t0 = time.monotonic()
    st = fuzz(
        args.inputs, args.seed, Path(args.state) if args.state else None, Path(args.crash_dir)
    )
    c = st["counts"]
    bad = c.get("crash", 0) + c.get("hang", 0) + c.get("leftover", 0)
    kinds = ", ".join(f"{k} {c.get(k, 0)}" for k in (*KINDS, "cli"))
    outcomes = ", ".join(
        f"{k} {v}" for k, v in sorted(c.items()) if k not in (*KINDS, "cli", "tried")
    )
    print(
        f"fuzz: seed {args.seed}, inputs 0..{st['next']} ({c.get('tried', 0)} run; this run "
        f"{time.monotonic() - t0:.0f} s): {kinds}; outcomes: {outcomes}; crashes "
        f"{c.get('crash', 0)}, hangs {c.get('hang', 0)}, leftovers {c.get('leftover', 0)}"
    )
    if bad:
        print(f"findings written to {args.crash_dir}/")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
