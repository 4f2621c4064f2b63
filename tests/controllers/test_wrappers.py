"""Arrival and the collision monitor are wrappers a reader sees where a controller is built."""

import numpy as np

import sidestep
from sidestep.controllers import Arriving, Wrapper, build
from sidestep.controllers.observation import observe
from sidestep.controllers.safety import CollisionMonitor
from sidestep.controllers.window.dwa import DynamicWindow
from sidestep.sensors.range import Scan


def test_make_composes_the_wrappers_visibly():
    ctrl = sidestep.make("dwa", monitor=True)
    assert type(ctrl) is CollisionMonitor
    assert type(ctrl.inner) is Arriving and type(ctrl.inner.inner) is DynamicWindow
    assert repr(ctrl).startswith("CollisionMonitor(Arriving(DynamicWindow(")
    assert ctrl.name == "dwa" and ctrl.params is ctrl.inner.inner.params
    assert type(sidestep.make("dwa")) is Arriving


def test_the_bare_law_does_not_arrive_and_the_wrapped_one_does():
    """Near the goal the bare potential field still drives; Arriving stops inside the
    tolerance and slows before it."""
    goal = np.array([1.0, 0.0])
    bare = sidestep.controllers.controller_class("potential_field")(sensing="scan")
    wrapped = build(type(bare), bare.params)
    assert isinstance(wrapped, Wrapper) and not isinstance(bare, Wrapper)
    for c in (bare, wrapped):
        c.reset(goal)
    angles = np.linspace(-np.pi, np.pi, 36, endpoint=False)
    empty = Scan(angles, np.full(36, 3.0), 3.0, np.zeros(36, dtype=bool))
    inside = observe(
        0.0, np.array([0.95, 0.0, 0.0]), np.zeros(2), goal, 0.1, {"scan": empty}, goal_tolerance=0.1
    )
    assert np.allclose(wrapped.compute(inside), 0.0)
    assert bare.compute(inside)[0] > 0.0


def test_a_class_without_arrival_is_built_bare():
    class Fixed(DynamicWindow):
        arrival = False

    assert type(build(Fixed, Fixed.Params())) is Fixed
