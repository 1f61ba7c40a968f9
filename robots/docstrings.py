"""Numpydoc text that several functions share, written once and filled into their docstrings.

A module keeps, say, the description of the parameters all its functions take in one constant; a
function's docstring names it as a field (``{params}``) and :func:`shared_doc` fills it in, so
``help()`` and the rendered docs show the whole text.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable)

__all__ = ["shared_doc"]


def shared_doc(**texts: str) -> Callable[[F], F]:
    """Decorator: replace each field ``{name}`` of the docstring by ``texts[name]``.

    The text's lines after the first are indented like the field, so a numpydoc section written
    flush left (``"q\\n    Joint angles (rad)."``) lands at the docstring's indentation.
    """

    def fill(function: F) -> F:
        doc = function.__doc__ or ""
        for name, text in texts.items():
            field = "{" + name + "}"
            start = doc.index(field)
            indent = doc[doc.rindex("\n", 0, start) + 1 : start]
            doc = doc.replace(field, text.strip("\n").replace("\n", "\n" + indent))
        function.__doc__ = doc
        return function

    return fill
