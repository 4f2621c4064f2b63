"""ROS 2 parameters declared from sidestep's parameter model, and their values read back.

Each field of a model (:func:`sidestep.core.params.fields_of`) becomes one ROS parameter, declared
up front with a ``ParameterDescriptor``: its one-line doc (unit included) and bounds as the
description, its range as a ``FloatingPointRange`` or ``IntegerRange`` (ROS ranges are closed:
a strict bound such as ``> 0`` is given as its end point and the model refuses the end point
itself), and its choices as ``additional_constraints``. Types map as

    float → double        int → integer        bool → bool        str, Literal → string/integer
    tuple of floats → double array (pairs of pairs flattened: [x0, y0, x1, y1, …])
    X | None → X with dynamic typing (None is "not set")

A value set through the ROS parameter services goes back through :func:`model_value` and is
validated again by the model (:func:`sidestep.core.params.override`) before anything changes.
"""

from __future__ import annotations

import math
import types
import typing
from dataclasses import dataclass
from typing import Any, Literal

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

from ..core.params import FieldDoc, Spec, fields_of

INT_MIN, INT_MAX = -(2**63), 2**63 - 1


@dataclass(frozen=True)
class RosField:
    """How one model field is a ROS parameter."""

    doc: FieldDoc
    ros_type: int  # a ParameterType constant
    optional: bool  # the model takes None: declared with dynamic typing
    pairs: bool  # a tuple of (x, y) pairs, flattened in ROS
    choices: tuple[Any, ...]  # a Literal's values
    low: float | None
    low_strict: bool
    high: float | None
    high_strict: bool


def _base(tp: Any) -> tuple[Any, bool]:
    """``tp`` without ``None``, and whether it allowed None."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        optional = len(args) < len(typing.get_args(tp))
        return (args[0] if len(args) == 1 else tp), optional
    return tp, False


def _kind(tp: Any) -> tuple[int, bool, tuple[Any, ...]]:
    """(ParameterType, pairs, choices) of a field type."""
    if typing.get_origin(tp) is Literal:
        choices = typing.get_args(tp)
        if all(isinstance(c, int) and not isinstance(c, bool) for c in choices):
            return ParameterType.PARAMETER_INTEGER, False, choices
        return ParameterType.PARAMETER_STRING, False, choices
    if tp is bool:
        return ParameterType.PARAMETER_BOOL, False, ()
    if tp is int:
        return ParameterType.PARAMETER_INTEGER, False, ()
    if tp is float:
        return ParameterType.PARAMETER_DOUBLE, False, ()
    if tp is str:
        return ParameterType.PARAMETER_STRING, False, ()
    if typing.get_origin(tp) in (tuple, list):
        args = [a for a in typing.get_args(tp) if a is not Ellipsis]
        if args and all(typing.get_origin(a) in (tuple, list) for a in args):
            return ParameterType.PARAMETER_DOUBLE_ARRAY, True, ()
        if args and all(a in (float, int) for a in args):
            return ParameterType.PARAMETER_DOUBLE_ARRAY, False, ()
    raise TypeError(f"no ROS parameter type for {tp!r}")


def ros_fields(cls: type[Spec]) -> list[RosField]:
    """Every field of model ``cls`` as a ROS parameter (fields of other types are left out)."""
    out = []
    for doc in fields_of(cls):
        f = cls.__pydantic_fields__[doc.name]
        tp, optional = _base(f.annotation)
        try:
            ros_type, pairs, choices = _kind(tp)
        except TypeError:
            continue
        low = high = None
        low_strict = high_strict = False
        for m in f.metadata:
            for op, is_low, strict in (
                ("gt", True, True),
                ("ge", True, False),
                ("lt", False, True),
                ("le", False, False),
            ):
                v = getattr(m, op, None)
                if isinstance(v, (int, float)):
                    if is_low:
                        low, low_strict = float(v), strict
                    else:
                        high, high_strict = float(v), strict
        out.append(
            RosField(doc, ros_type, optional, pairs, choices, low, low_strict, high, high_strict)
        )
    return out


def descriptor(field: RosField, name: str) -> ParameterDescriptor:
    """The descriptor of ``field`` declared as ``name``."""
    d = field.doc
    text = d.doc + (f" [{d.bounds}]" if d.bounds else "")
    desc = ParameterDescriptor(
        name=name, type=field.ros_type, description=text, dynamic_typing=field.optional
    )
    if field.choices:
        desc.additional_constraints = "one of: " + ", ".join(str(c) for c in field.choices)
    if field.optional:
        desc.type = ParameterType.PARAMETER_NOT_SET
    elif field.low is not None or field.high is not None:
        if field.ros_type == ParameterType.PARAMETER_DOUBLE:
            desc.floating_point_range = [
                FloatingPointRange(
                    from_value=-math.inf if field.low is None else field.low,
                    to_value=math.inf if field.high is None else field.high,
                    step=0.0,
                )
            ]
        elif field.ros_type == ParameterType.PARAMETER_INTEGER:
            lo = (
                INT_MIN
                if field.low is None
                else math.floor(field.low) + (1 if field.low_strict else 0)
            )
            hi = (
                INT_MAX
                if field.high is None
                else math.ceil(field.high) - (1 if field.high_strict else 0)
            )
            desc.integer_range = [
                IntegerRange(
                    from_value=int(max(lo, INT_MIN)), to_value=int(min(hi, INT_MAX)), step=1
                )
            ]
    return desc


def ros_value(field: RosField, value: Any) -> Any:
    """A model value as a ROS parameter value (tuples as lists, pairs flattened)."""
    if value is None:
        return None
    if field.pairs:
        return [float(c) for pair in value for c in pair]
    if field.ros_type == ParameterType.PARAMETER_DOUBLE_ARRAY:
        return [float(c) for c in value]
    if field.ros_type == ParameterType.PARAMETER_DOUBLE:
        return float(value)
    return value


def model_value(field: RosField, value: Any) -> Any:
    """A ROS parameter value as the model takes it (arrays as tuples, pairs paired up); the
    model validates the result."""
    if value is None:
        return None
    if field.pairs or field.ros_type == ParameterType.PARAMETER_DOUBLE_ARRAY:
        v = [float(c) for c in value]
        if field.pairs:
            if len(v) % 2:
                raise ValueError(f"{field.doc.name}: {len(v)} numbers do not make (x, y) pairs")
            return tuple(zip(v[0::2], v[1::2]))
        return tuple(v)
    return value


__all__ = ["RosField", "descriptor", "model_value", "ros_fields", "ros_value"]
