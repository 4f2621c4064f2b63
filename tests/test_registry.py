"""The registries' machinery: names, ``package.module:Class``, and errors that list what is known."""

from __future__ import annotations

import pytest

from sidestep.core.errors import ParameterError
from sidestep.core.registry import Registry


class Part:
    name = ""


class Wheel(Part):
    name = "wheel"


def test_a_registered_class_is_found_by_its_name_and_by_its_path() -> None:
    parts: Registry[Part] = Registry("part", Part)
    parts.register(Wheel)
    assert parts.get("wheel") is Wheel and "wheel" in parts and parts.names() == ["wheel"]
    assert parts.get(f"{__name__}:Wheel") is Wheel


def test_unknown_names_and_foreign_classes_are_errors_that_say_what_is_known() -> None:
    parts: Registry[Part] = Registry("part", Part)
    parts.register(Wheel)
    with pytest.raises(ParameterError, match=r"unknown part 'whel' \(known: wheel"):
        parts.get("whel")
    with pytest.raises(ParameterError, match="not a Part class"):
        parts.get("collections:OrderedDict")
    with pytest.raises(ParameterError, match="cannot import 'no_such_module'"):
        parts.get("no_such_module:X")
    with pytest.raises(TypeError, match="derives from Part"):
        parts.register(dict)  # type: ignore[arg-type]


def test_a_taken_name_is_refused_and_the_built_ins_load_on_first_use() -> None:
    loaded = []
    parts: Registry[Part] = Registry("part", Part, load=lambda: loaded.append(parts.register(Wheel)))
    assert not loaded
    assert parts.names() == ["wheel"] and len(loaded) == 1

    class Other(Part):
        name = "wheel"

    with pytest.raises(TypeError, match="already registered"):
        parts.register(Other)
