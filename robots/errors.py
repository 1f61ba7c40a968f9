"""The one exception tree of sprayplan.

Every error the product raises on purpose derives from :class:`SprayplanError`.
The CLI maps :class:`InputError` (and its children) to exit code 2 and
:class:`InfeasibleError` to exit code 1.  Messages name the file, line or key
(or the argument), what was expected and what was found.
"""

from __future__ import annotations


class SprayplanError(Exception):
    """Base of every error raised on purpose by sprayplan."""


class InputError(SprayplanError, ValueError):
    """Bad input: a file, key, argument or value that is not what was expected.

    Parameters
    ----------
    message
        What was expected and what was found.
    source
        The file (or argument) the bad value came from, if any.
    where
        The line number, key or field inside ``source``, if any.
    """

    def __init__(self, message: str, source: str | None = None, where: str | int | None = None):
        self.source = source
        self.where = where
        prefix = ""
        if source is not None:
            prefix = f"{source}"
            if where is not None:
                prefix += f":{where}" if isinstance(where, int) else f": {where}"
            prefix += ": "
        elif where is not None:
            prefix = f"{where}: "
        super().__init__(prefix + message)
        self.detail = message


class RobotDescriptionError(InputError):
    """A robot description (TOML or URDF) is missing, unreadable or inconsistent."""


class PoseError(InputError):
    """A pose argument is not a finite, orthonormal homogeneous transform."""


class InfeasibleError(SprayplanError):
    """The input is valid but the requested result cannot be produced safely."""


class SolverError(SprayplanError):
    """An optimisation backend is missing or failed in a way that is not infeasibility."""
