"""Renamed names kept for one release: an old name still works, warns once per process
(:class:`FutureWarning`, shown by default, naming the new name) and gives the new one.

>>> import warnings
>>> from sidestep.core.deprecation import renamed
>>> with warnings.catch_warnings(record=True) as caught:
...     warnings.simplefilter("always")
...     renamed("example", "old_name", "new_name"), renamed("example", "old_name", "new_name")
('new_name', 'new_name')
>>> [str(w.message) for w in caught]
["example 'old_name' is deprecated: use 'new_name' (the old name goes in the next release)"]
"""

from __future__ import annotations

import os
import sys
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from types import FrameType
from typing import Any

_warned: set[tuple[str, str]] = set()
"""The (kind, old name) pairs warned about in this process."""


def renamed(kind: str, old: str, new: str) -> str:
    """``new``, the name that replaces ``kind`` ``old``; the first use of ``old`` in the process
    warns, at the first line outside sidestep that led here."""
    if (kind, old) not in _warned:
        _warned.add((kind, old))
        warnings.warn(
            f"{kind} {old!r} is deprecated: use {new!r} (the old name goes in the next release)",
            FutureWarning,
            stacklevel=_outside(),
        )
    return new


def renamed_attributes(
    module: str, names: Mapping[str, str], namespace: Mapping[str, Any], kind: str = "class"
) -> Callable[[str], Any]:
    """A module ``__getattr__`` that gives ``namespace[new]`` for every old attribute name of
    ``names`` (old → new), warning once per old name."""

    def __getattr__(name: str) -> Any:
        if name in names:
            return namespace[renamed(kind, name, names[name])]
        raise AttributeError(f"module {module!r} has no attribute {name!r}")

    return __getattr__


_PACKAGE = str(Path(__file__).resolve().parents[1]) + os.sep


def _outside() -> int:
    """The ``stacklevel`` of :func:`warnings.warn` called in :func:`renamed` that names the first
    frame outside the package."""
    frame: FrameType | None = sys._getframe(1)
    level = 1
    while frame is not None and str(Path(frame.f_code.co_filename).resolve()).startswith(_PACKAGE):
        frame, level = frame.f_back, level + 1
    return level


__all__ = ["renamed", "renamed_attributes"]
