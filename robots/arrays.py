"""Conversion of caller-supplied values to float arrays, with the caller's own message.

Library entry points take array-likes from cell software; a value numpy cannot convert (a string,
a ragged list, ``None``) is bad input, reported with a message that names the argument.  Each
caller keeps its own wording (users and tests know it), given as a ``str.format`` template with
the fields ``value`` (the value found), ``type`` (its type name), ``where`` and ``reason`` (numpy's
own words for the failure).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from robots.errors import InputError

__all__ = ["float_array"]


def float_array(
    value: Any, message: str, *, where: str, error: type[InputError] = InputError
) -> np.ndarray:
    """``np.asarray(value, dtype=float)``, or ``error(message)`` naming ``where``.

    Parameters
    ----------
    value
        Any array-like (numbers in the caller's units; nothing is scaled).
    message
        The failure message, a template with the fields ``value``, ``type``, ``where`` and
        ``reason`` (formatted only on failure).
    where
        The argument or key named in the error.
    error
        The :class:`~robots.errors.InputError` subclass raised.
    """
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        text = message.format(value=value, type=type(value).__name__, where=where, reason=exc)
        raise error(text, where=where) from None
