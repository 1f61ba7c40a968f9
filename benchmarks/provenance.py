"""Where a benchmark result comes from: the checkout's commit and the machine.

In: nothing (the ``.git`` directory beside ``benchmarks/``, the platform).  Out: the short commit
and a dict describing the machine, both recorded in every suite result.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

import numpy as np


def checkout_commit() -> str:
    """Short commit of the checkout read from ``.git`` (no git process), ``"nogit"`` if none."""
    git = Path(__file__).resolve().parent.parent / ".git"
    try:
        if git.is_file():  # a worktree: "gitdir: <path>"
            git = Path(git.read_text().split(":", 1)[1].strip())
        head = (git / "HEAD").read_text().strip()
        if not head.startswith("ref:"):
            return head[:7]
        ref = head[4:].strip()
        common = git
        if (git / "commondir").is_file():
            common = (git / (git / "commondir").read_text().strip()).resolve()
        for base in (git, common):
            if (base / ref).is_file():
                return (base / ref).read_text().strip()[:7]
        packed = common / "packed-refs"
        if packed.is_file():
            for line in packed.read_text().splitlines():
                parts = line.split()
                if len(parts) == 2 and parts[1] == ref:
                    return parts[0][:7]
    except (OSError, IndexError):
        pass
    return "nogit"


def machine_info() -> dict[str, Any]:
    """Platform, Python and numpy versions, CPU count and processor of this machine."""
    return {
        "platform": platform.platform(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "cpu_count": os.cpu_count(),
        "processor": platform.processor(),
    }


__all__ = ["checkout_commit", "machine_info"]
