"""Decoding protobuf messages by the schema an MCAP channel carries (a serialised
``google.protobuf.FileDescriptorSet``), with no protobuf runtime: the wire format read by hand.

A Foxglove MCAP keeps, beside each channel, the descriptors of its message type and of every
type it uses; :class:`Schemas` reads them (``descriptor.proto``'s own field numbers, below)
and :meth:`Schemas.decode` turns a message's bytes into nested
:class:`~types.SimpleNamespace` objects, field by field name. A field the message leaves out
reads as proto3 has it: 0, '', an empty list, or the message type with every field so.
Packed repeated ``double`` and ``float`` fields (a LaserScan's ranges) read as numpy arrays.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

VARINT, FIXED64, LENGTH, FIXED32 = 0, 1, 2, 5  # wire types

# FieldDescriptorProto.Type
DOUBLE, FLOAT, INT64, UINT64, INT32, FIXED64_T, FIXED32_T, BOOL, STRING = 1, 2, 3, 4, 5, 6, 7, 8, 9
MESSAGE, BYTES, UINT32, ENUM, SFIXED32, SFIXED64, SINT32, SINT64 = 11, 12, 13, 14, 15, 16, 17, 18
REPEATED = 3  # FieldDescriptorProto.Label
VARINT_TYPES = (INT64, UINT64, INT32, BOOL, UINT32, ENUM, SINT32, SINT64)
FIXED = {DOUBLE: "<d", FLOAT: "<f", FIXED64_T: "<Q", FIXED32_T: "<I", SFIXED32: "<i", SFIXED64: "<q"}
PACKED_ARRAYS = {DOUBLE: "<f8", FLOAT: "<f4"}
MAX_DEPTH = 32  # nesting of left-out message fields filled in


class ProtobufError(ValueError):
    """Bytes that are not a message of the schema (truncated, or another type)."""


def _varint(buf: bytes, i: int) -> tuple[int, int]:
    value, shift = 0, 0
    while True:
        if i >= len(buf):
            raise ProtobufError("a varint runs past the end of the message")
        b = buf[i]
        i += 1
        value |= (b & 0x7F) << shift
        if not b & 0x80:
            return value, i
        shift += 7
        if shift > 63:
            raise ProtobufError("a varint longer than 10 bytes")


def fields(buf: bytes) -> Iterator[tuple[int, int, Any]]:
    """(field number, wire type, value) of each field of ``buf``: an int for a varint, the
    bytes of a fixed-size or length-delimited field."""
    i, n = 0, len(buf)
    while i < n:
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == VARINT:
            value, i = _varint(buf, i)
        elif wire in (FIXED64, FIXED32):
            size = 8 if wire == FIXED64 else 4
            value, i = buf[i:i + size], i + size
        elif wire == LENGTH:
            size, i = _varint(buf, i)
            value, i = buf[i:i + size], i + size
        else:
            raise ProtobufError(f"field {number}: wire type {wire} is not one proto3 writes")
        if i > n:
            raise ProtobufError(f"field {number} runs past the end of the message")
        yield number, wire, value


def _signed(value: int, bits: int = 64) -> int:
    return value - (1 << bits) if value >= 1 << (bits - 1) else value


def _scalar(kind: int, value: int) -> Any:
    """A varint as the field's type: two's complement for int32/int64, zigzag for sint."""
    if kind in (SINT32, SINT64):
        return (value >> 1) ^ -(value & 1)
    if kind in (INT32, INT64, ENUM):
        return _signed(value)
    if kind == BOOL:
        return bool(value)
    return value


@dataclass(frozen=True)
class Field:
    name: str
    number: int
    kind: int
    repeated: bool
    type_name: str  # a message or enum field's type, fully qualified without the leading dot


class Schemas:
    """The message types of a serialised ``FileDescriptorSet``, by full name."""

    def __init__(self, descriptor_set: bytes) -> None:
        self.types: dict[str, dict[int, Field]] = {}
        for number, _, file in fields(descriptor_set):
            if number == 1:  # FileDescriptorSet.file
                package = ""
                messages = []
                for n, _, v in fields(file):
                    if n == 2:  # FileDescriptorProto.package
                        package = bytes(v).decode()
                    elif n == 4:  # FileDescriptorProto.message_type
                        messages.append(v)
                for m in messages:
                    self._message(m, package)

    def _message(self, buf: bytes, scope: str) -> None:
        name, found, nested = "", {}, []
        for n, _, v in fields(buf):
            if n == 1:  # DescriptorProto.name
                name = bytes(v).decode()
            elif n == 2:  # DescriptorProto.field
                f = {"name": "", "number": 0, "kind": 0, "repeated": False, "type_name": ""}
                for fn, _, fv in fields(v):
                    if fn == 1:
                        f["name"] = bytes(fv).decode()
                    elif fn == 3:
                        f["number"] = fv
                    elif fn == 4:
                        f["repeated"] = fv == REPEATED
                    elif fn == 5:
                        f["kind"] = fv
                    elif fn == 6:
                        f["type_name"] = bytes(fv).decode().lstrip(".")
                found[f["number"]] = Field(**f)
            elif n == 3:  # DescriptorProto.nested_type
                nested.append(v)
        full = f"{scope}.{name}" if scope else name
        self.types[full] = found
        for m in nested:
            self._message(m, full)

    def decode(self, type_name: str, buf: bytes, depth: int = 0) -> SimpleNamespace:
        """The message ``type_name`` (e.g. ``foxglove.LaserScan``) of ``buf``."""
        try:
            schema = self.types[type_name]
        except KeyError:
            raise ProtobufError(f"the schema has no message type {type_name!r}") from None
        out: dict[str, Any] = {}
        for number, wire, value in fields(buf):
            f = schema.get(number)
            if f is None:
                continue  # a field this schema does not know: skipped, as protobuf does
            if wire == LENGTH and f.kind == MESSAGE:
                item: Any = self.decode(f.type_name, value, depth + 1)
            elif wire == LENGTH and f.kind in (STRING, BYTES):
                item = bytes(value).decode() if f.kind == STRING else bytes(value)
            elif wire == LENGTH and f.repeated:  # packed scalars
                out.setdefault(f.name, [])
                out[f.name] = _concat(out[f.name], self._packed(f, value))
                continue
            elif wire == VARINT and f.kind in VARINT_TYPES:
                item = _scalar(f.kind, value)
            elif wire in (FIXED64, FIXED32) and f.kind in FIXED:
                (item,) = struct.unpack(FIXED[f.kind], value)
            else:
                raise ProtobufError(f"{type_name}.{f.name}: wire type {wire} for field type {f.kind}")
            if f.repeated:
                out[f.name] = _concat(out.get(f.name, []), [item])
            else:
                out[f.name] = item
        for f in schema.values():
            if f.name not in out:
                out[f.name] = self._default(f, depth)
        return SimpleNamespace(**out)

    def _packed(self, f: Field, buf: bytes) -> Any:
        if f.kind in PACKED_ARRAYS:
            dtype = np.dtype(PACKED_ARRAYS[f.kind])
            if len(buf) % dtype.itemsize:
                raise ProtobufError(f"field {f.name}: {len(buf)} bytes are not whole values")
            return np.frombuffer(bytes(buf), dtype=dtype).astype(float)
        if f.kind in FIXED:
            fmt = FIXED[f.kind]
            size = struct.calcsize(fmt)
            return [struct.unpack_from(fmt, buf, i)[0] for i in range(0, len(buf), size)]
        values, i = [], 0
        while i < len(buf):
            v, i = _varint(buf, i)
            values.append(_scalar(f.kind, v))
        return values

    def _default(self, f: Field, depth: int) -> Any:
        if f.repeated:
            return []
        if f.kind == MESSAGE:
            return self.decode(f.type_name, b"", depth + 1) if depth < MAX_DEPTH else None
        if f.kind == STRING:
            return ""
        if f.kind == BYTES:
            return b""
        if f.kind == BOOL:
            return False
        return 0.0 if f.kind in (DOUBLE, FLOAT) else 0


def _concat(have: Any, more: Any) -> Any:
    if isinstance(have, np.ndarray) or isinstance(more, np.ndarray):
        return np.concatenate([np.asarray(have, dtype=float), np.asarray(more, dtype=float)])
    return list(have) + list(more)


__all__ = ["ProtobufError", "Schemas", "fields"]
