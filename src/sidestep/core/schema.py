"""Reading models back: :func:`fields_of` (each field's doc, default, bounds and search range)
for ``sidestep controllers`` and ROS parameter descriptors, and the JSON Schema
(:func:`json_schema`) for editors and tools that build search spaces.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from .spec import TUNE_KEY
from .validation import _adapter


@dataclass(frozen=True)
class FieldDoc:
    """One documented field: name, type, default, one-line doc, and its bounds as text."""

    name: str
    type: str
    default: Any
    doc: str
    bounds: str
    tune: tuple[float, float] | None = None  # the default search range of ``sidestep tune``
    log: bool = False  # that range is sampled on a log scale


def tune_range(f: Any) -> tuple[tuple[float, float] | None, bool]:
    """The ``(low, high)`` search range and log flag of pydantic field ``f`` (None: not tunable)."""
    extra = f.json_schema_extra if isinstance(f.json_schema_extra, dict) else {}
    t = extra.get(TUNE_KEY)
    return ((t["low"], t["high"]), bool(t["log"])) if t else (None, False)


def _type_text(tp: Any) -> str:
    text = getattr(tp, "__name__", None) if not getattr(tp, "__args__", None) else None
    return text or str(tp).replace("typing.", "")


def fields_of(cls: type) -> list[FieldDoc]:
    """Every field of model ``cls`` with its doc, default and bounds."""
    out = []
    fields: dict[str, FieldInfo] = getattr(cls, "__pydantic_fields__")  # noqa: B009 - set by pydantic
    for name, f in fields.items():
        if f.default is not PydanticUndefined:
            default = f.default
        elif f.default_factory is not None:
            default = f.default_factory()  # type: ignore[call-arg]  # param()'s take no data
        else:
            default = None
        bounds = []
        for m in f.metadata:
            for op, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
                v = getattr(m, op, None)
                if v is not None:
                    bounds.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
        out.append(
            FieldDoc(
                name,
                _type_text(f.annotation),
                default,
                f.description or "",
                ", ".join(bounds),
                *tune_range(f),
            )
        )
    return out


def json_schema(cls: type) -> dict[str, Any]:
    """The JSON Schema of model ``cls`` (±inf defaults written as strings, as JSON has none)."""
    out: dict[str, Any] = _finite(_adapter(cls).json_schema())
    return out


def _finite(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return "inf" if v > 0 else "-inf" if v < 0 else None
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    return v


def dumps_schema(cls: type) -> str:
    return json.dumps(json_schema(cls), indent=2, ensure_ascii=False)


__all__ = ["FieldDoc", "dumps_schema", "fields_of", "json_schema", "tune_range"]
