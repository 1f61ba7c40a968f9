"""toppra, imported without matplotlib: the planner times strokes, it never plots with toppra.

toppra's package imports ``matplotlib.pyplot`` on import (``toppra.algorithm.algorithm``
unconditionally, ``toppra.parametrizer`` when it is installed) for plotting helpers that the
planner never calls; pyplot with matplotlib is about 0.5 s of a plan's start-up, for nothing on
``plan --no-plots`` (the plots import it themselves, in :mod:`planner.io.plots`).
:func:`import_toppra` imports toppra with stand-ins for ``matplotlib`` and
``matplotlib.pyplot`` in ``sys.modules`` for the duration of that import only; toppra's modules
keep the stand-in as their ``plt``, which imports the real pyplot on first use (a toppra plot
helper still works).  Afterwards the stand-ins are gone from ``sys.modules``, so every other
import gets the real matplotlib.  When matplotlib is already imported, nothing is stood in.
"""

from __future__ import annotations

import importlib
import sys
import threading
import types
from typing import Any

__all__ = ["import_toppra"]

_LOCK = threading.Lock()  # held while the stand-ins stand in
_PYPLOT = "matplotlib.pyplot"
#: The thread importing toppra while the stand-ins stand in (empty: none).
_IMPORTER: list[int] = []


class _Deferred(types.ModuleType):
    """A module that imports the real one of its name on first attribute use.

    While it stands in (in ``sys.modules``), toppra's own import gets nothing from it, and
    another thread that found it there (its own first ``import matplotlib``) waits until toppra
    is in and the stand-ins are gone, then gets the real module's attributes."""

    def __getattr__(self, name: str) -> Any:
        if sys.modules.get(self.__name__) is self:
            if _IMPORTER and _IMPORTER[0] == threading.get_ident():
                raise AttributeError(name)  # toppra's import: no real module to ask yet
            with _LOCK:  # another thread: wait for the end of toppra's import
                pass
        elif name.startswith("__"):
            raise AttributeError(name)
        return getattr(importlib.import_module(self.__name__), name)


def import_toppra() -> None:
    """Import toppra (once) without importing matplotlib's pyplot; then ``import toppra...``
    statements find it in ``sys.modules``."""
    with _LOCK:
        if "toppra" in sys.modules or _PYPLOT in sys.modules:
            return
        stand_ins = {n: _Deferred(n) for n in ("matplotlib", _PYPLOT) if n not in sys.modules}
        if "matplotlib" in stand_ins:  # ``import matplotlib.pyplot as plt`` reads the attribute
            stand_ins["matplotlib"].pyplot = stand_ins[_PYPLOT]  # type: ignore[attr-defined]
        sys.modules.update(stand_ins)
        _IMPORTER.append(threading.get_ident())
        try:
            importlib.import_module("toppra")
        finally:
            _IMPORTER.clear()
            for name, stand_in in stand_ins.items():
                if sys.modules.get(name) is stand_in:
                    del sys.modules[name]
