"""The parameter model: validated, documented, bounded settings, and one override grammar.

Every controller's ``Params``, :class:`~sidestep.sim.loop.SimConfig`, the dynamics and sensor specs
and the scenario schema are pydantic v2 dataclasses declared with :func:`params_model`. They
validate on construction — from Python, a YAML file or ``--set`` alike — and stay frozen:

>>> from sidestep.controllers.field import PotentialFieldParams
>>> PotentialFieldParams(rho_0=-1)                                     # doctest: +ELLIPSIS
Traceback (most recent call last):
pydantic_core._pydantic_core.ValidationError: 1 validation error for PotentialFieldParams
...

Each field carries its bounds (``gt``, ``ge``, ``le``, ``lt``), its choices (``Literal``) and a
one-line doc with its unit in the field's description; :func:`fields_of` reads them back for
``sidestep controllers``, the JSON Schema (:func:`json_schema`) for editors and for tools that
build search spaces or ROS parameter descriptors. Overrides are applied to a validated object
and validated again (:func:`override`), never merged as dicts.

The override grammar of every command is ``[target.]key=value`` (:func:`parse_overrides`);
values are read as YAML 1.2 numbers (``1e-3``, ``2E5`` are numbers, as users write them, not
strings as in PyYAML's YAML 1.1), see :func:`load_yaml`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import re
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import pydantic
import pydantic.dataclasses
import yaml
from pydantic import ConfigDict, ValidationError, field_validator
from pydantic_core import PydanticUndefined

from .errors import ParameterError

# Unknown keys are errors; NaN and ±inf are rejected unless a field allows them; values are
# checked again on assignment (the models are frozen, so only replace() re-builds them).
CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True,
                    arbitrary_types_allowed=True)


class Invalid(Exception):
    """A value at key path ``path`` failed validation."""

    def __init__(self, path: str, message: str) -> None:
        self.path, self.message = path, message
        super().__init__(f"{path}: {message}" if path else message)


def params_model(cls: type | None = None, /, **kw: Any) -> Any:
    """Class decorator: a frozen pydantic dataclass validated on construction."""

    def wrap(c: type) -> type:
        return pydantic.dataclasses.dataclass(frozen=True, config=CONFIG, **kw)(c)

    return wrap if cls is None else wrap(cls)


@params_model
class Spec:
    """Base of every model: numbers are numbers — ``true`` is not 1.0 and ``"0.5"`` is not 0.5.

    (pydantic's lax mode would coerce both; its strict mode would also refuse a YAML list for a
    tuple field, which is how users write pairs.)
    """

    @field_validator("*", mode="before")
    @classmethod
    def _numbers_are_numbers(cls, value: Any, info: Any) -> Any:
        f = cls.__pydantic_fields__.get(info.field_name)
        kind = _numeric(f.annotation) if f is not None and isinstance(value, (bool, str)) else None
        if kind:
            raise ValueError(f"must be {'an integer' if kind == 'int' else 'a number'}, got {value!r}")
        return value


TUNE_KEY = "x-tune"
"""The JSON Schema key of a tunable parameter's search range (``{low, high, log}``)."""


def _numeric(tp: Any) -> str | None:
    """'float' or 'int' when every non-None alternative of ``tp`` is that number type."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
    elif origin is None:
        args = [tp]
    else:
        return None
    kinds = {("int" if a is int else "float" if a is float else None) for a in args}
    return kinds.pop() if len(kinds) == 1 else None


def param(default: Any, doc: str, *, gt: float | None = None, ge: float | None = None,
          lt: float | None = None, le: float | None = None, min_length: int | None = None,
          max_length: int | None = None, allow_inf: bool = False,
          tune: tuple[float, float] | None = None, log: bool = False, **extra: Any) -> Any:
    """A field with a one-line ``doc`` (unit included, e.g. "distance of influence ρ_0 (m)"),
    its bounds, and whether ±inf is allowed.

    ``tune=(low, high)`` marks the parameter tunable: the default search range of
    ``sidestep tune`` (inside the bounds), sampled on a log scale with ``log=True``; it is kept
    in the JSON Schema as ``x-tune`` and read back by :func:`fields_of`."""
    kw: dict[str, Any] = {"description": doc}
    if tune is not None:
        low, high = tune
        if not low < high or (log and low <= 0):
            raise ValueError(f"param {doc!r}: tune range {tune} must be low < high (> 0 with log)")
        extra = {**extra, TUNE_KEY: {"low": low, "high": high, "log": bool(log)}}
    if isinstance(default, (list, dict, set)):
        kw["default_factory"] = lambda d=default: type(d)(d)
    else:
        kw["default"] = default
    for k, v in (("gt", gt), ("ge", ge), ("lt", lt), ("le", le), ("min_length", min_length),
                 ("max_length", max_length)):
        if v is not None:
            kw[k] = v
    if allow_inf:
        kw["allow_inf_nan"] = True
    if extra:
        kw["json_schema_extra"] = extra
    return pydantic.Field(**kw)


# ------------------------------------------------------------------------------- validation
def _path(loc: Sequence[Any], base: str = "") -> str:
    """``('agents', 0, 'radius')`` as ``agents[0].radius`` below ``base``."""
    out = base
    for k in loc:
        out = f"{out}[{k}]" if isinstance(k, int) else (f"{out}.{k}" if out else str(k))
    return out


def _message(err: Mapping[str, Any]) -> str:
    msg = str(err["msg"])
    msg = msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    for pydantic_words in ("Input should be", "Tuple should have", "List should have"):
        msg = msg.replace(pydantic_words, "must " + pydantic_words.split()[-1], 1)
    if err["type"] == "unexpected_keyword_argument" or err["type"] == "extra_forbidden":
        return "unknown key"
    if err["type"] == "missing" or err["type"] == "missing_keyword_argument":
        return "required key is missing"
    inp = err.get("input")
    if err["type"] == "dataclass_type" and isinstance(inp, list):
        model = _spec_named(err.get("ctx", {}).get("class_name", ""))
        keys = f" with keys {', '.join(fields_names(model))}" if model else ""
        return f"must be a mapping{keys}, got a list {inp!r}"
    if err["type"] != "value_error" and not isinstance(inp, (Mapping, list, tuple)):
        msg = f"{msg}, got {inp!r}"
    return msg


def _spec_named(name: str) -> type | None:
    """The model class called ``name`` (a subclass of :class:`Spec`), if any."""
    todo = list(Spec.__subclasses__())
    while todo:
        c = todo.pop()
        if c.__name__ == name:
            return c
        todo += c.__subclasses__()
    return None


def _model_at(cls: type | None, loc: Sequence[Any]) -> type | None:
    """The model found at key path ``loc`` below model ``cls`` (through optional, list, tuple
    and mapping fields), or None."""
    for k in loc:
        if cls is None:
            return None
        if isinstance(k, int):
            continue
        f = getattr(cls, "__pydantic_fields__", {}).get(k)
        cls = _model_in(f.annotation) if f is not None else None
    return cls if dataclasses.is_dataclass(cls) else None


def _model_in(tp: Any) -> type | None:
    if dataclasses.is_dataclass(tp):
        return tp
    for a in typing.get_args(tp):
        found = _model_in(a)
        if found is not None:
            return found
    return None


def unknown_key(cls: type, key: str, path: str = "") -> Invalid:
    """Key ``key`` is not a field of model ``cls``: the error names it and the known keys."""
    return Invalid(_path([key], path), f"unknown key (known: {', '.join(sorted(fields_names(cls)))})")


def invalid_from(e: ValidationError, base: str = "", cls: type | None = None) -> Invalid:
    """The first error of ``e`` as :class:`Invalid`, its key path joined to ``base``; an
    unknown key of a model found below ``cls`` lists the known ones."""
    err = e.errors(include_url=False)[0]
    loc = list(err["loc"])
    if err["type"] in ("unexpected_keyword_argument", "extra_forbidden") and loc:
        model = _model_at(cls, loc[:-1])
        if model is not None:
            return unknown_key(model, str(loc[-1]), _path(loc[:-1], base))
    return Invalid(_path(loc, base), _message(err))


@functools.lru_cache(maxsize=None)
def _adapter(cls: type) -> pydantic.TypeAdapter:
    return pydantic.TypeAdapter(cls)


def validate(cls: type, data: Any, path: str = "") -> Any:
    """Build model ``cls`` from a mapping (or return an instance unchanged); errors are
    :class:`Invalid` naming the key path below ``path``."""
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        names = ", ".join(fields_names(cls))
        raise Invalid(path, f"must be a mapping of {cls.__name__} fields ({names}), got {data!r}")
    _check_keys(cls, data, path)
    try:
        return _adapter(cls).validate_python(dict(data))
    except ValidationError as e:
        raise invalid_from(e, path, cls) from None


def _check_keys(cls: type, keys: Iterable[Any], path: str) -> None:
    known = set(fields_names(cls))
    for k in keys:
        if k not in known:
            raise unknown_key(cls, str(k), path)


def override(obj: Any, changes: Mapping[str, Any], path: str = "") -> Any:
    """``obj`` with ``changes`` applied, validated again (``dataclasses.replace``)."""
    if not changes:
        return obj
    _check_keys(type(obj), changes, path)
    try:
        return dataclasses.replace(obj, **dict(changes))
    except ValidationError as e:
        raise invalid_from(e, path, type(obj)) from None


def as_dict(obj: Any) -> dict[str, Any]:
    """The fields of a model as a plain mapping (for records and JSON), recursively."""
    return dataclasses.asdict(obj)


def fields_names(cls: type) -> list[str]:
    return [f.name for f in dataclasses.fields(cls) if f.init]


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
    for name, f in cls.__pydantic_fields__.items():
        if f.default is not PydanticUndefined:
            default = f.default
        elif f.default_factory is not None:
            default = f.default_factory()
        else:
            default = None
        bounds = []
        for m in f.metadata:
            for op, sym in (("gt", ">"), ("ge", "≥"), ("lt", "<"), ("le", "≤")):
                v = getattr(m, op, None)
                if v is not None:
                    bounds.append(f"{sym} {v:g}" if isinstance(v, (int, float)) else f"{sym} {v}")
        out.append(FieldDoc(name, _type_text(f.annotation), default, f.description or "",
                            ", ".join(bounds), *tune_range(f)))
    return out


def json_schema(cls: type) -> dict[str, Any]:
    """The JSON Schema of model ``cls`` (±inf defaults written as strings, as JSON has none)."""
    return _finite(_adapter(cls).json_schema())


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


# ------------------------------------------------------------------------------------- YAML
class _Loader(yaml.SafeLoader):
    """``yaml.SafeLoader`` with YAML 1.2 floats: ``1e-3``, ``1.0e+3``, ``2E5`` and ``.5``."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(
        r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
            |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
            |[-+]?\.[0-9_]+(?:[eE][-+]?[0-9]+)?
            |[-+]?\.(?:inf|Inf|INF)
            |\.(?:nan|NaN|NAN))$""",
        re.X,
    ),
    list("-+0123456789."),
)


def load_yaml(text: str) -> Any:
    """Parse YAML safely (no code is ever evaluated) with numbers as users write them. A value
    that Python cannot hold (the date 2020-13-01, an integer of 5000 digits) or nesting deeper
    than the recursion limit is a ``yaml.YAMLError`` like any other malformed YAML."""
    try:
        return yaml.load(text, Loader=_Loader)  # noqa: S506 - _Loader is a SafeLoader
    except ValueError as e:
        raise yaml.constructor.ConstructorError(None, None, str(e)) from None
    except RecursionError:
        raise yaml.constructor.ConstructorError(None, None, "nested too deeply") from None


def parse_value(text: str) -> Any:
    """A ``--set`` value: YAML (numbers, true/false, lists ``[1, 2]``, null), else the text."""
    try:
        return load_yaml(text)
    except yaml.YAMLError:
        return text


# -------------------------------------------------------------------------------- overrides
@dataclass(frozen=True)
class Overrides:
    """``[target.]key=value`` settings grouped by target (``None``: the untargeted ones), and
    where each was given (``origins``: ``--set``, or ``--params FILE``).

    Targets are ``sim`` (:class:`~sidestep.sim.loop.SimConfig`), ``robot`` (the benchmark robot),
    ``controller`` or a controller's name (its parameters); what a command accepts is checked
    by :meth:`check`, the settings themselves by :meth:`validated`.
    """

    groups: Mapping[str | None, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    origins: Mapping[str | None, Mapping[str, str]] = dataclasses.field(default_factory=dict)

    def get(self, target: str | None) -> dict[str, Any]:
        return dict(self.groups.get(target, {}))

    def targets(self) -> set[str | None]:
        return {t for t, g in self.groups.items() if g}

    def origin(self, target: str | None, key: str | None = None) -> str:
        """Where ``key`` of ``target`` was given (of any key of ``target`` when ``key`` is
        None): ``--set``, ``--params FILE``, or both joined by "and"."""
        given = self.origins.get(target, {})
        keys = self.groups.get(target, {}) if key is None else [key]
        return " and ".join(dict.fromkeys(given.get(k, "--set") for k in keys)) or "--set"

    def merged(self, other: Overrides) -> Overrides:
        out: dict[str | None, dict[str, Any]] = {t: dict(g) for t, g in self.groups.items()}
        origins: dict[str | None, dict[str, str]] = {t: dict(g) for t, g in self.origins.items()}
        for t, g in other.groups.items():
            out.setdefault(t, {}).update(g)
            origins.setdefault(t, {}).update({k: other.origin(t, k) for k in g})
        return Overrides(out, origins)

    def controller(self, name: str) -> dict[str, Any]:
        """The parameters for controller ``name``: untargeted, ``controller.`` and ``name.``."""
        return {**self.get(None), **self.get("controller"), **self.get(name)}

    def check(self, allowed: Iterable[str], option: str = "--set") -> None:
        """Refuse a target outside ``allowed`` (``None``, untargeted, only if listed)."""
        allowed = list(allowed)
        for t in self.targets():
            if t not in allowed:
                names = ", ".join(str(a) for a in allowed if a is not None)
                what = "a key without a target" if t is None else f"target {t!r}"
                where = self.origin(t) if t in self.origins else option
                raise ParameterError(f"{where}: {what} is not allowed here (targets: {names})")

    def validated(self, base: Any, targets: Sequence[str | None], path: str = "",
                  what: str = "") -> Any:
        """Model instance ``base`` with the settings of ``targets`` (later ones over earlier)
        applied and validated again (:func:`override`). A :class:`ParameterError` names where
        the failing key was given, ``what`` it sets, the key below ``path`` and, for an
        unknown key, the known ones: ``--params p.yaml: sim.dtt: unknown key (known: ...)``."""
        values: dict[str, Any] = {}
        given: dict[str, str] = {}
        for t in targets:
            for k, v in self.get(t).items():
                values[k], given[k] = v, self.origin(t, k)
        try:
            return override(base, values, path)
        except Invalid as e:
            rest = e.path.removeprefix(f"{path}.") if path else e.path
            key = re.split(r"[.\[]", rest, maxsplit=1)[0]
            where = given.get(key) or " and ".join(dict.fromkeys(given.values()))
            raise ParameterError(f"{where}: {what}{e}") from None


def parse_overrides(items: Sequence[str], option: str = "--set") -> Overrides:
    """``[target.]key=value`` items into :class:`Overrides`; the value is read by
    :func:`parse_value`. ``sim.dt=0.05``, ``k_rep=0.8``, ``potential_field.k_rep=0.8``."""
    groups: dict[str | None, dict[str, Any]] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"{option} {item!r}: expected [target.]key=value")
        key, text = item.split("=", 1)
        key = key.strip()
        target, _, name = key.rpartition(".")
        if not name or (target == "" and "." in key):
            raise ParameterError(f"{option} {item!r}: empty key")
        groups.setdefault(target or None, {})[name] = parse_value(text)
    return Overrides(groups, {t: dict.fromkeys(g, option) for t, g in groups.items()})


def read_overrides(path: str | Path, option: str = "--params") -> Overrides:
    """A YAML parameter file: ``target: {key: value}`` mappings, and bare ``key: value``
    pairs for the untargeted group, e.g. ``{k_rep: 0.8, sim: {dt: 0.05}}``."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        reason = getattr(e, "strerror", None) or "not a text file"
        raise ParameterError(f"{option} {p}: cannot read ({reason})") from None
    try:
        data = load_yaml(text)
    except yaml.YAMLError as e:
        raise ParameterError(f"{option} {p}: not valid YAML ({getattr(e, 'problem', e)})") from None
    if data is None:
        return Overrides({})
    if not isinstance(data, Mapping):
        raise ParameterError(f"{option} {p}: must be a mapping of target: {{key: value}}")
    groups: dict[str | None, dict[str, Any]] = {}
    for k, v in data.items():
        if not isinstance(k, str):
            raise ParameterError(f"{option} {p}: key {k!r} must be a string")
        if isinstance(v, Mapping):
            groups.setdefault(k, {}).update({str(kk): vv for kk, vv in v.items()})
        else:
            groups.setdefault(None, {})[k] = v
    return Overrides(groups, {t: dict.fromkeys(g, f"{option} {p}") for t, g in groups.items()})


def overrides_from(sets: Sequence[str] | None, params_file: str | None) -> Overrides:
    """What a command line says: ``--params FILE`` first, ``--set`` items over it."""
    base = read_overrides(params_file) if params_file else Overrides({})
    return base.merged(parse_overrides(sets or []))


__all__ = [
    "CONFIG", "FieldDoc", "TUNE_KEY", "Invalid", "Overrides", "Spec", "as_dict", "dumps_schema", "fields_of",
    "json_schema", "load_yaml", "override", "unknown_key", "param", "params_model", "parse_overrides",
    "parse_value", "read_overrides", "overrides_from", "tune_range", "validate",
]
