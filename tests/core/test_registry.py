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
    parts: Registry[Part] = Registry(
        "part", Part, load=lambda: loaded.append(parts.register(Wheel))
    )
    assert not loaded
    assert parts.names() == ["wheel"] and len(loaded) == 1

    class Other(Part):
        name = "wheel"

    with pytest.raises(TypeError, match="already registered"):
        parts.register(Other)


def test_a_registry_reads_as_a_mapping_of_names_to_classes() -> None:
    parts: Registry[Part] = Registry("part", Part)
    parts.register(Wheel)
    assert parts["wheel"] is Wheel and list(parts) == ["wheel"] and len(parts) == 1
    assert parts.items() == [("wheel", Wheel)] and parts.values() == [Wheel]
    assert parts.name_of(Wheel) == "wheel" and parts.name_of(Part) is None
    with pytest.raises(KeyError):
        parts["whel"]
    assert parts.pop("wheel") is Wheel and "wheel" not in parts and parts.pop("wheel") is None


def test_the_controllers_registry_keeps_its_mapping_and_functions() -> None:
    from sidestep.controllers import REGISTRY, controller_class, names, register
    from sidestep.controllers.base import Controller

    assert names() == REGISTRY.names() and "potential_field" in REGISTRY
    assert controller_class("potential_field") is REGISTRY["potential_field"]
    assert (
        controller_class("sidestep.controllers.field.potential_field:PotentialField")
        is REGISTRY["potential_field"]
    )

    class Spin(Controller):
        name = "spin_for_test"

    try:
        assert register(Spin) is Spin and controller_class("spin_for_test") is Spin
    finally:
        REGISTRY.pop("spin_for_test")
    assert "spin_for_test" not in names()
