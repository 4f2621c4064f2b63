"""The override grammar of every command, ``[target.]key=value`` (:func:`parse_overrides`), and
parameter files (:func:`read_overrides`), grouped by target in :class:`Overrides`; values are
read as YAML 1.2 numbers (:func:`load_yaml`).
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import yaml

from .errors import ParameterError
from .validation import Invalid, override

_M = TypeVar("_M")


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
        return yaml.load(text, Loader=_Loader)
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

    def check(self, allowed: Iterable[str | None], option: str = "--set") -> None:
        """Refuse a target outside ``allowed`` (``None``, untargeted, only if listed)."""
        allowed = list(allowed)
        for t in self.targets():
            if t not in allowed:
                names = ", ".join(str(a) for a in allowed if a is not None)
                what = "a key without a target" if t is None else f"target {t!r}"
                where = self.origin(t) if t in self.origins else option
                raise ParameterError(f"{where}: {what} is not allowed here (targets: {names})")

    def validated(
        self, base: _M, targets: Sequence[str | None], path: str = "", what: str = ""
    ) -> _M:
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
    "Overrides",
    "load_yaml",
    "overrides_from",
    "parse_overrides",
    "parse_value",
    "read_overrides",
]
