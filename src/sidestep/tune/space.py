"""The search space of a tune: which parameters of a controller, over which ranges.

By default it is every parameter the controller's model marks tunable
(``param(..., tune=(low, high), log=...)`` in :mod:`sidestep.core.params`), over that range. A YAML
space file replaces it; each key is a parameter of the controller, each value one of

```yaml
alpha: [0.05, 5.0]                      # a range: floats, or integers for an integer parameter
beta: {low: 0.05, high: 5.0, log: true} # sampled uniformly in log(value)
n_v: {low: 10, high: 40, step: 5}       # an integer grid
sensing: {choices: [proximity, scan]}   # a choice among values the parameter accepts
```

Every end of a range and every choice is checked against the parameter's own bounds and type
(its field in the controller's ``Params``) before any run starts: a bad file is a one-line
:class:`~sidestep.core.errors.ParameterError` naming the file and the key. Limits that tie two
parameters together (VFH+'s τ_low ≤ τ_high) are checked on each sampled set, and a set that
breaks one is a failed trial.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import pydantic
import yaml

from ..controllers.base import Controller, controller_class
from ..core.errors import ParameterError
from ..core.params import _message, _numeric, fields_of, load_yaml


@dataclass(frozen=True)
class Dim:
    """One tuned parameter: ``kind`` is ``float``, ``int`` or ``choice``."""

    name: str
    kind: str
    low: float | int | None = None
    high: float | int | None = None
    log: bool = False
    step: float | int | None = None
    choices: tuple[Any, ...] = ()

    def text(self) -> str:
        if self.kind == "choice":
            return "{" + ", ".join(repr(c) for c in self.choices) + "}"
        step = f" step {self.step:g}" if self.step else ""
        return f"[{self.low:g}, {self.high:g}]" + (" log" if self.log else "") + step

    def as_dict(self) -> dict[str, Any]:
        if self.kind == "choice":
            return {"choices": list(self.choices)}
        out: dict[str, Any] = {"low": self.low, "high": self.high, "log": self.log}
        if self.step:
            out["step"] = self.step
        return out


def _is_int_field(f: Any) -> bool:
    return f.annotation is int


def default_space(controller: str) -> list[Dim]:
    """The parameters ``controller`` marks tunable, with their ranges and scales."""
    cls = controller_class(controller)
    fields = cls.Params.__pydantic_fields__
    out = []
    for d in fields_of(cls.Params):
        if d.tune is None:
            continue
        kind = "int" if _is_int_field(fields[d.name]) else "float"
        low, high = d.tune
        out.append(
            Dim(
                d.name,
                kind,
                int(low) if kind == "int" else float(low),
                int(high) if kind == "int" else float(high),
                d.log,
            )
        )
    if not out:
        raise ParameterError(
            f"controller {controller!r} marks no parameter tunable: give a search space with "
            "--space FILE"
        )
    return out


def _check_value(cls: type[Controller], name: str, value: Any, where: str) -> None:
    """``value`` must be a valid value of field ``name`` alone (its type, bounds, choices)."""
    f = cls.Params.__pydantic_fields__[name]
    if isinstance(value, (bool, str)) and _numeric(f.annotation):  # as Spec refuses them
        raise ParameterError(f"{where}: {value!r} is not a number")
    try:
        field_type: Any = Annotated[f.annotation, f]
        pydantic.TypeAdapter(field_type).validate_python(value)
    except pydantic.ValidationError as e:
        err = e.errors(include_url=False)[0]
        bounds = next((d.bounds for d in fields_of(cls.Params) if d.name == name), "")
        hint = f" (the parameter's bounds: {bounds})" if bounds else ""
        raise ParameterError(
            f"{where}: {value!r} is refused by the parameter: {_message(err)}{hint}"
        ) from None


def _number(v: Any, where: str, integer: bool) -> float | int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ParameterError(f"{where}: expected a finite number, got {v!r}")
    if integer and not isinstance(v, int):
        raise ParameterError(f"{where}: the parameter is an integer, got {v!r}")
    return v


def parse_dim(controller: str, name: str, spec: Any, where: str) -> Dim:
    """One entry of a space file (see the module's docstring), checked."""
    cls = controller_class(controller)
    fields = cls.Params.__pydantic_fields__
    if name not in fields:
        known = ", ".join(sorted(fields))
        raise ParameterError(
            f"{where}: controller {controller!r} has no parameter {name!r} (known: {known})"
        )
    here = f"{where}: {name}"
    if isinstance(spec, (list, tuple)):
        if len(spec) != 2:
            raise ParameterError(f"{here}: a range is [low, high], got {spec!r}")
        spec = {"low": spec[0], "high": spec[1]}
    if not isinstance(spec, Mapping):
        raise ParameterError(
            f"{here}: expected [low, high], {{low, high, log}} or {{choices}}, got {spec!r}"
        )
    if "choices" in spec:
        extra = set(spec) - {"choices"}
        choices = spec["choices"]
        if extra or not isinstance(choices, list) or not choices:
            raise ParameterError(f"{here}: expected {{choices: [a, b, ...]}}, got {dict(spec)!r}")
        for c in choices:
            if not (c is None or isinstance(c, (str, int, float, bool))):
                raise ParameterError(f"{here}: a choice must be a plain value, got {c!r}")
            _check_value(cls, name, c, here)
        return Dim(name, "choice", choices=tuple(choices))
    unknown = set(spec) - {"low", "high", "log", "step"}
    if unknown or "low" not in spec or "high" not in spec:
        bad = f"unknown key {min(unknown)!r}" if unknown else "needs low and high"
        raise ParameterError(f"{here}: {bad} (a range is {{low, high, log, step}})")
    integer = _is_int_field(fields[name])
    low = _number(spec["low"], f"{here}.low", integer)
    high = _number(spec["high"], f"{here}.high", integer)
    log = spec.get("log", False)
    if not isinstance(log, bool):
        raise ParameterError(f"{here}.log: expected true or false, got {log!r}")
    step = spec.get("step")
    if step is not None and (_number(step, f"{here}.step", integer) <= 0 or log):
        raise ParameterError(f"{here}.step: must be positive, and not with log: true")
    if not low < high:
        raise ParameterError(f"{here}: low {low!r} must be below high {high!r}")
    if log and low <= 0:
        raise ParameterError(f"{here}: a log range needs low > 0, got {low!r}")
    _check_value(cls, name, low, f"{here}.low")
    _check_value(cls, name, high, f"{here}.high")
    return Dim(name, "int" if integer else "float", low, high, log, step)


def read_space(path: str | Path, controller: str) -> list[Dim]:
    """The search space of a YAML space file (``--space FILE``) for ``controller``."""
    p = Path(path)
    where = f"--space {p}"
    try:
        data = load_yaml(p.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise ParameterError(
            f"{where}: cannot read ({getattr(e, 'strerror', None) or e})"
        ) from None
    except yaml.YAMLError as e:
        raise ParameterError(f"{where}: not valid YAML ({getattr(e, 'problem', e)})") from None
    if not isinstance(data, Mapping) or not data:
        raise ParameterError(f"{where}: must be a mapping of parameter: range")
    return [parse_dim(controller, str(k), v, where) for k, v in data.items()]


def space_of(controller: str, path: str | Path | None) -> list[Dim]:
    return read_space(path, controller) if path else default_space(controller)


def inside(dims: Sequence[Dim], values: Mapping[str, Any]) -> dict[str, Any]:
    """The entries of ``values`` for the tuned parameters that lie inside their ranges (the
    starting point a tune enqueues as its first trial)."""
    out = {}
    for d in dims:
        v = values.get(d.name)
        if d.kind == "choice":
            ok = v in d.choices
        else:
            low, high = d.low, d.high  # set for numbers
            ok = (
                isinstance(v, (int, float))
                and not isinstance(v, bool)
                and low is not None
                and high is not None
                and low <= v <= high
                and (d.kind == "float" or isinstance(v, int))
                and (not d.step or (v - low) % d.step == 0)
            )
        if ok:
            out[d.name] = v
    return out


__all__ = ["Dim", "default_space", "inside", "parse_dim", "read_space", "space_of"]
