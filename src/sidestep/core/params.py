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

The pieces live beside this module, each name importable from here as well: declaring a model
(:mod:`.spec`), building and changing one (:mod:`.validation`), reading it back (:mod:`.schema`)
and the grammar and parameter files (:mod:`.overrides`).
"""

from __future__ import annotations

from .overrides import (
    Overrides,
    load_yaml,
    overrides_from,
    parse_overrides,
    parse_value,
    read_overrides,
)
from .schema import FieldDoc, dumps_schema, fields_of, json_schema, tune_range
from .spec import (
    CONFIG,
    TUNE_KEY,
    Spec,
    _numeric,  # noqa: F401 - read by sidestep.tune.space
    param,
    params_model,
)
from .validation import (
    Invalid,
    _message,  # noqa: F401 - read by sidestep.tune.space
    as_dict,
    fields_names,
    invalid_from,
    override,
    unknown_key,
    validate,
)

__all__ = [
    "CONFIG",
    "TUNE_KEY",
    "FieldDoc",
    "Invalid",
    "Overrides",
    "Spec",
    "as_dict",
    "dumps_schema",
    "fields_names",
    "fields_of",
    "invalid_from",
    "json_schema",
    "load_yaml",
    "override",
    "overrides_from",
    "param",
    "params_model",
    "parse_overrides",
    "parse_value",
    "read_overrides",
    "tune_range",
    "unknown_key",
    "validate",
]
