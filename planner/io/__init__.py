"""Files in and out: job and scene tables, meshes, trajectory files, reports and plots.

In: user files (job TOML, meshes, trajectory CSV) and in-memory results.  Out: ``Job``
(path, robot, options), obstacles, and the files a run writes, staged and moved atomically.
"""
