"""Keep numba's on-disk cache of the compiled IK kernels in step with their sources.

numba's ``cache=True`` checks only the file that defines a function: a kernel compiled together
with callees from another file (``robots.ik_compiled`` calls ``robots.ik_kernels_*``) would be
loaded stale after an edit of the callee's file.  :func:`sync` hashes every kernel source; when
the hash differs from the one stamped beside the cache, it removes the kernels' cache files, so
they are compiled again (about 20-35 s once) and stamped.  Imported by
:mod:`robots.ik_kernels_base` before any kernel is defined.

What enters: nothing (the files of this package).  What leaves: a stamp file
``__pycache__/ik_kernels.stamp``; cache files ``__pycache__/ik_*.nbi`` / ``.nbc`` removed when
stale.  Failures to write (a read-only install) are ignored: numba then keeps its own behaviour.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

#: The modules whose numba functions are compiled into one another.
KERNEL_FILES = ("ik_kernels_base.py", "ik_kernels_srs.py", "ik_kernels_6r.py", "ik_compiled.py")
_HERE = Path(__file__).resolve().parent
_STAMP = _HERE / "__pycache__" / "ik_kernels.stamp"


def source_hash() -> str:
    """SHA-256 of the kernel sources (and this file), hex."""
    h = hashlib.sha256()
    for name in (*KERNEL_FILES, "ik_cache.py"):
        try:
            h.update((_HERE / name).read_bytes())
        except OSError:
            h.update(name.encode())
    return h.hexdigest()


def sync() -> bool:
    """Remove the kernels' numba cache files if the sources changed since they were stamped.

    Returns
    -------
    bool
        True when stale files were removed (or there was no stamp), False when up to date.
    """
    digest = source_hash()
    try:
        if _STAMP.read_text(encoding="ascii").strip() == digest:
            return False
    except OSError:
        pass
    try:
        for path in _HERE.joinpath("__pycache__").glob("ik_*.nb[ic]"):
            path.unlink(missing_ok=True)
        _STAMP.parent.mkdir(exist_ok=True)
        _STAMP.write_text(digest + "\n", encoding="ascii")
    except OSError:
        pass
    return True
