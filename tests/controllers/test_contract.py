"""One contract, every registered controller (the Gymnasium env_checker idea)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import sidestep
import sidestep.sim.loop
from sidestep import ContractViolation
from sidestep.controllers import (
    Controller,
    Observation,
    controller_class,
    describe,
    names,
    register,
)
from sidestep.core.errors import ParameterError
from sidestep.core.params import Spec, param, params_model
from sidestep.sim.check import GOAL, _episode
from sidestep.sim.loop import SimConfig


@pytest.mark.parametrize("name", names())
def test_controller_contract(name):
    result = sidestep.check_controller(name)
    assert set(result) == {"unicycle", "single_integrator", "differential_drive", "bicycle"}
    cls = controller_class(name)
    assert all(result[m] == ("ok" if m in cls.supports else "refused") for m in result)


_READ: set[str] = set()


class _Watched(Observation):
    """An observation that notes which of its readings the controller looked at."""

    def __getattribute__(self, key):
        value = object.__getattribute__(self, key)
        if key in ("scan", "proximity", "map") and value is not None:
            _READ.add(key)
        return value


@pytest.mark.parametrize(
    "name, params",
    [(n, {}) for n in names()]
    + [
        ("potential_field", {"sensing": "scan"}),
        ("global_dwa", {"use_map": True}),
        ("mpc", {"obstacles": "scan"}),
        ("mpc", {"obstacles": "map"}),
    ],
)
def test_needs_is_what_the_controller_reads_and_info_is_its_familys_dataclass(
    name, params, monkeypatch
):
    """check_controller hands a controller only what ``needs`` declares (a reading missing from
    it fails the run); here every declared reading must also be read, and every step's info is
    a new instance of a dataclass defined in the controller's family package."""
    ctrl = sidestep.make(name, **params)
    _READ.clear()
    monkeypatch.setattr(
        sidestep.controllers.observation, "Observation", _Watched
    )  # observe() builds it
    ep, calls = _episode(ctrl, "unicycle", 1, GOAL, 20)
    assert ep.status != "error", ep.reason
    assert ctrl.needs == _READ
    family = type(ctrl).__module__.rsplit(".", 1)[0]
    infos = [c[1] for c in calls]
    assert len({id(i) for i in infos}) == len(infos)
    for info in infos:
        assert dataclasses.is_dataclass(info) and not isinstance(info, type)
        assert type(info).__module__.startswith(family), type(info)
        assert isinstance(dataclasses.asdict(info), dict)


# ------------------------------------------------------- the checker catches what it claims to
@params_model
class _GainParams(Spec):
    gain: float = param(1.0, "speed gain (1/s)", gt=0)


@dataclasses.dataclass(frozen=True)
class _TowardInfo:
    distance: float


class _Toward(Controller):
    """Drives at the goal; the variants below each break one rule."""

    name = "_toward"
    Params = _GainParams

    def compute(self, obs):
        d = self.goal - obs.pose[:2]
        self.info = _TowardInfo(distance=float(np.hypot(*d)))
        return self.steer(
            obs,
            min(0.5, self.params.gain * float(np.hypot(*d))),
            float(np.arctan2(d[1], d[0])),
            2.0,
        )


class _Leaky(_Toward):
    """Creates its step counter in __init__, not in reset: a second run inherits it."""

    def __init__(self, params=None):
        super().__init__(params)
        self.steps_ever = 0

    def compute(self, obs):
        self.steps_ever += 1
        u = super().compute(obs)
        return u * (1.0 if self.steps_ever < 60 else 0.5)


class _Peeker(_Toward):
    """Reads the scan without declaring it."""

    def compute(self, obs):
        u = super().compute(obs)
        return u * float(obs.scan.ranges.min() > 0)


class _Wild(_Toward):
    def compute(self, obs):
        super().compute(obs)
        return np.array([5.0, 0.0]) if self.dynamics.n_u == 2 else np.zeros(self.dynamics.n_u)


class _DictInfo(_Toward):
    def compute(self, obs):
        u = super().compute(obs)
        self.info = dataclasses.asdict(self.info)
        return u


class _SameInfo(_Toward):
    """Keeps one info object for the whole run."""

    def compute(self, obs):
        u = super().compute(obs)
        if getattr(self, "kept", None) is None:
            self.kept = self.info
        self.info = self.kept
        return u


class _UnicycleOnly(_Toward):
    supports = frozenset({"unicycle"})


class _ClaimsTooLittle(_Toward):
    supports = frozenset({"unicycle"})

    def reset(self, goal, robot=None):  # forgets to refuse
        self.goal = np.asarray(goal, dtype=float)[:2]
        if robot is not None:
            self.robot = robot


def test_a_well_behaved_controller_passes():
    assert set(sidestep.check_controller(_Toward).values()) == {"ok"}
    assert sidestep.check_controller(_UnicycleOnly) == {
        "unicycle": "ok",
        "single_integrator": "refused",
        "differential_drive": "refused",
        "bicycle": "refused",
    }


@pytest.mark.parametrize(
    "cls, words",
    [
        (_Leaky, "after reset"),
        (_Peeker, "ended 'error'"),
        (_Wild, "outside the input bounds"),
        (_ClaimsTooLittle, "did not refuse"),
        (_DictInfo, "not a dataclass instance"),
        (_SameInfo, "object of the previous step"),
    ],
)
def test_the_checker_catches_each_broken_rule(cls, words):
    with pytest.raises(ContractViolation, match=words):
        sidestep.check_controller(cls)


def test_a_name_is_registered_once():
    class Again(Controller):
        name = "potential_field"

    with pytest.raises(TypeError, match="already registered"):
        register(Again)
    assert controller_class("potential_field").__name__ == "PotentialField"


def test_a_run_that_lacks_a_reading_is_refused_before_it_starts(capsys):
    from sidestep.cli.app import main
    from sidestep.sim.loop import Agent, Simulator
    from sidestep.world.obstacles import World

    assert main(["run", "mitjans_bug", "-c", "bubble_band", "--set", "use_map=true"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "reads map" in err[0] and "--map world" in err[0]
    with pytest.raises(ParameterError, match="reads scan"):
        Simulator(World(()), [Agent(sidestep.make("vfh"), start=[0, 0, 0], goal=[1, 0])])
    # with the reading given, it runs
    (ep,) = sidestep.load("mitjans_bug").run(
        "bubble_band", {"use_map": True}, prior_map="world", sim={"t_max": 1.0}
    )
    assert ep.status == "timeout"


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
