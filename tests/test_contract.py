"""One contract, every registered controller (the Gymnasium env_checker idea)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import sidestep
from sidestep.controllers import controller_class, describe, names
from sidestep.errors import ParameterError
from sidestep.sim import SimConfig


def _run(name: str, seed: int, steps: int = 30):
    sc = sidestep.load("seed_bug")
    known = "world" if "map" in controller_class(name).requires else None
    sim = sc.simulator(name, seed=seed, sim={"t_max": steps * sc.sim.dt}, prior_map=known)
    raw = []
    for a in sim.agents:
        ctrl = a.controller
        compute = ctrl.compute

        def spy(obs, compute=compute, ctrl=ctrl):
            u = compute(obs)
            raw.append((np.array(u, dtype=float), dict(ctrl.info)))
            return u

        ctrl.compute = spy
    ep, = sim.run()
    return ep, raw, sim.agents[0]


@pytest.mark.parametrize("name", names())
def test_controller_contract(name):
    ep, raw, agent = _run(name, seed=1)
    assert ep.status != "error", ep.reason
    assert raw, "compute was never called"
    dyn = agent.dynamics
    for u, info in raw:
        assert u.shape == (dyn.n_u,)
        assert np.all(np.isfinite(u))
        assert np.allclose(dyn.clip(u), u, atol=1e-9), f"{name} returned {u} outside the input bounds"
        assert isinstance(info, dict) and info, f"{name} left controller.info empty"
    ep2, _, _ = _run(name, seed=1)
    assert np.array_equal(ep.x, ep2.x) and np.array_equal(ep.u, ep2.u)


@pytest.mark.parametrize("name", names())
def test_parameters_are_documented_and_validated(name):
    cls = controller_class(name)
    assert cls.name == name and (cls.summary or cls.__doc__)
    for f in describe(name):
        assert f.doc, f"{name}.{f.name} has no doc"
    assert dataclasses.is_dataclass(cls.Params)
    with pytest.raises(ParameterError, match="no_such_parameter"):
        sidestep.make(name, no_such_parameter=1)
    numeric = [f for f in describe(name) if f.type == "float"]
    if numeric:
        with pytest.raises(ParameterError, match=numeric[0].name):
            sidestep.make(name, **{numeric[0].name: "not a number"})
        with pytest.raises(ParameterError, match=numeric[0].name):
            sidestep.make(name, **{numeric[0].name: True})
    # a bounded field refuses a value outside its bound, on construction in Python too
    bounded = [f for f in describe(name) if f.bounds.startswith(">")]
    if bounded:
        with pytest.raises(ValueError):
            cls.Params(**{bounded[0].name: -1e9})


def test_unknown_controller_is_named():
    with pytest.raises(ParameterError, match="unknown controller 'nope'"):
        sidestep.make("nope")


def test_simconfig_defaults_are_sane():
    c = SimConfig()
    assert c.dt > 0 and c.t_max > c.stuck_window > 0
