"""The MPC's code generation: ``ddp`` compiles by default where a C compiler is found, a second
solver of the same shape loads the cached library, no compiler (or ``jit: false``) leaves it
interpreted; and the ``fatrop`` variant's first solve succeeds."""

from __future__ import annotations

import dataclasses
import shutil
import warnings

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

import sidestep  # noqa: E402
from sidestep.controllers import make  # noqa: E402
from sidestep.controllers.base import Observation  # noqa: E402
from sidestep.controllers.mpc import codegen, ddp, problem  # noqa: E402

SHAPE = problem.OcpShape(3, 0.4, 8, "unicycle", "exact", "cost", "ddp", 100, 1e-6, 3, 0, 8)
HAS_CC = bool(shutil.which("cc") or shutil.which("gcc"))


def _problem() -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(3)
    par = np.concatenate([[0, 0, 0.2], [3, 0.4], [0.5, 0], rng.uniform(0.5, 2.5, 16), np.full(8, 0.2),
                          [0.5, 1, 0.5, 1, 0.01, 0.01, 0.05, 0.02, 0, 0, 0, 1]])
    return par, np.array([0.0, -2.0]), np.array([1.0, 2.0]), np.tile([0.5, 0.0], (3, 1))


def _compiled(solver: ddp.Ddp) -> bool:
    return "external" in solver._direction.class_name().lower()


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
def test_a_second_solver_of_the_same_shape_loads_the_cached_library(tmp_path, monkeypatch):
    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path))
    monkeypatch.delenv("SIDESTEP_JIT", raising=False)
    shape = dataclasses.replace(SHAPE, jit=True)
    before = codegen.compiles
    first = ddp.Ddp(shape)
    libs = sorted(tmp_path.glob("ddp_*.so"))
    assert codegen.compiles == before + 1 and len(libs) == 1 and _compiled(first)
    stamp = libs[0].stat().st_mtime_ns
    second = ddp.Ddp(shape)  # a new solver object, as a new process would make
    assert codegen.compiles == before + 1 and _compiled(second)
    assert sorted(tmp_path.glob("ddp_*.so")) == libs and libs[0].stat().st_mtime_ns == stamp
    par, lo, hi, u0 = _problem()
    a, b = first.solve(u0, par, lo, hi, 100, 1e-9), second.solve(u0, par, lo, hi, 100, 1e-9)
    assert a.status == b.status and np.array_equal(a.w, b.w)


def test_ddp_compiles_by_default_where_a_compiler_is_found(monkeypatch):
    monkeypatch.delenv("SIDESTEP_JIT", raising=False)
    c = make("mpc", solver="ddp")
    assert c.params.jit is None and c._jit() == HAS_CC
    monkeypatch.setenv("SIDESTEP_JIT", "0")
    assert make("mpc", solver="ddp")._jit() is False
    assert make("mpc", solver="ddp", jit=False)._jit() is False


def test_without_a_compiler_the_default_runs_interpreted_without_a_warning(tmp_path, monkeypatch):
    monkeypatch.delenv("SIDESTEP_JIT", raising=False)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path / "cache"))
    assert codegen.compiler() is None and not codegen.default_on()
    sc = sidestep.load("crossing")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "compiling failed" warning: nothing was tried
        ep, = sc.run(controller="mpc", params={"solver": "ddp", "horizon": 3}, seed=0,
                     sim={"t_max": 1.0})
    assert ep.status in ("running", "timeout", "reached") and not (tmp_path / "cache").exists()


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="CasADi without its fatrop plugin")
def test_the_fatrop_variant_solves_its_first_problem():
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mpc", params={"solver": "fatrop", "restarts": False}, seed=0)
    a = sim.agents[0]
    pose = sim.tracks[0].x.copy()
    obs = Observation(t=0.0, pose=pose, velocity=np.zeros(2), goal=a.goal.copy(), dt=sim.config.dt,
                      proximity=a.sensors["proximity"].measure(sim.world, pose, 0.0))
    a.controller.compute(obs)
    assert a.controller.info.success, a.controller.info.status
