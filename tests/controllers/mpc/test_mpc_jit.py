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

from test_mpc_ddp import _recorded_solves  # noqa: E402 - the same recording of each solve's inputs

import sidestep  # noqa: E402
from sidestep.controllers import make  # noqa: E402
from sidestep.controllers.base import Observation  # noqa: E402
from sidestep.controllers.mpc import codegen, ddp, problem  # noqa: E402

SHAPE = problem.OcpShape(3, 0.4, 8, "unicycle", "exact", "cost", "ddp", 100, 1e-6, 3, 0, 8)
HAS_CC = bool(shutil.which("cc") or shutil.which("gcc"))


def _problem() -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(3)
    par = np.concatenate(
        [
            [0, 0, 0.2],
            [3, 0.4],
            [0.5, 0],
            rng.uniform(0.5, 2.5, 16),
            np.full(8, 0.2),
            [0.5, 1, 0.5, 1, 0.01, 0.01, 0.05, 0.02, 0, 0, 0, 1],
        ]
    )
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
    # two libraries: the point kernels (loaded to build the passes) and the passes with them
    assert codegen.compiles == before + 2 and len(libs) == 1 and _compiled(first)
    assert len(list(tmp_path.glob("kernels_*.so"))) == 1
    stamp = libs[0].stat().st_mtime_ns
    second = ddp.Ddp(shape)  # a new solver object, as a new process would make
    assert codegen.compiles == before + 2 and _compiled(second)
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


def test_the_kernels_switch_reaches_the_ddp_c(monkeypatch):
    """SIDESTEP_KERNELS=numpy, the switch of every compiled kernel, leaves the C uncompiled."""
    from sidestep.core import kernels

    monkeypatch.delenv("SIDESTEP_JIT", raising=False)
    monkeypatch.setenv("SIDESTEP_KERNELS", "numpy")
    kernels._env_backend.cache_clear()
    try:
        assert kernels.env_backend() == "numpy" and not codegen.default_on()
        assert make("mpc", solver="ddp")._jit() is False
        assert kernels.compiled("sidestep.world._raycast_jit") is None
    finally:
        monkeypatch.delenv("SIDESTEP_KERNELS")
        kernels._env_backend.cache_clear()
    assert codegen.default_on() == HAS_CC


def test_without_a_compiler_the_default_runs_interpreted_without_a_warning(tmp_path, monkeypatch):
    monkeypatch.delenv("SIDESTEP_JIT", raising=False)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path / "cache"))
    assert codegen.compiler() is None and not codegen.default_on()
    sc = sidestep.load("crossing")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "compiling failed" warning: nothing was tried
        (ep,) = sc.run(
            controller="mpc", params={"solver": "ddp", "horizon": 3}, seed=0, sim={"t_max": 1.0}
        )
    assert ep.status in ("running", "timeout", "reached") and not (tmp_path / "cache").exists()


@pytest.mark.skipif(not ca.has_nlpsol("fatrop"), reason="CasADi without its fatrop plugin")
def test_the_fatrop_variant_solves_its_first_problem():
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mpc", params={"solver": "fatrop", "restarts": False}, seed=0)
    a = sim.agents[0]
    pose = sim.tracks[0].x.copy()
    obs = Observation(
        t=0.0,
        pose=pose,
        velocity=np.zeros(2),
        goal=a.goal.copy(),
        dt=sim.config.dt,
        proximity=a.sensors["proximity"].measure(sim.world, pose, 0.0),
    )
    a.controller.compute(obs)
    assert a.controller.info.success, a.controller.info.status


def test_the_point_kernels_give_the_expressions_values(tmp_path, monkeypatch):
    """The hand-written C of the chord points' terms (``ddp_kernels``) against the CasADi
    expressions they stand for: the terms, gradient, Hessian and least clearance at points
    around the discs — outside their influence, inside it, below the floor ρ_f and inside a
    disc."""
    if not HAS_CC:
        pytest.skip("no C compiler")
    from sidestep.controllers.mpc import ddp_kernels, ddp_passes

    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path))
    shape = dataclasses.replace(SHAPE, n_obstacles=8, substeps=3)
    par = _problem()[0]
    kc, kv = codegen.kernels(
        ca, ddp_kernels.source(shape, ddp_passes.n_par(ca, shape)), ddp_kernels.names(shape)
    )
    fc, fv = ddp_passes.point_functions(ca, shape)
    rng = np.random.default_rng(0)
    centres, radii = par[7:23].reshape(8, 2), par[23:31]
    floors = 0
    for i in range(400):
        j = rng.integers(8)
        p = centres[j] + rng.normal(0, 0.4, 2) * (0.05 if i % 4 == 0 else 1.0)
        rho = np.linalg.norm(centres - p, axis=1) - radii
        floors += bool(rho.min() < 0.005)
        for a, b in zip(fc(p, par), kc(p, par)):
            np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(
            np.array(kv(p, par)), np.array(fv(p, par)), rtol=1e-12, atol=1e-12
        )
    assert floors > 20  # the continuation below the floor was exercised
    with pytest.raises(ValueError, match="disc obstacles"):
        ddp_kernels.source(dataclasses.replace(shape, n_polygons=2), 0)


@pytest.mark.skipif(not HAS_CC, reason="no C compiler")
@pytest.mark.parametrize("horizon, step", [(6, 0.4), (20, 0.12)])
def test_the_compiled_solver_gives_the_interpreted_solution(tmp_path, monkeypatch, horizon, step):
    """The defaults where a compiler is found (the passes compiled, the chord points' terms in
    hand-written C) and the interpreted solver (CasADi's virtual machine on the expressions)
    give the same plans on closed-loop problems of forest seed 0: the same status and
    iterations, the plan to 1e-10."""
    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path))
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mpc", params={"horizon": 6}, seed=0)
    c = make("mpc", horizon=horizon, step=step, solver="ddp", jit=False, restarts=False)
    c.reset(sim.agents[0].goal, sim.agents[0].model)
    observations = []
    for i in range(40):
        tr = sim.tracks[0]
        if i % 5 == 0:
            prox = sim.agents[0].sensors["proximity"].measure(sim.world, tr.x, sim.t)
            observations.append(
                Observation(
                    t=sim.t,
                    pose=tr.x.copy(),
                    velocity=tr.vw.copy(),
                    goal=sim.agents[0].goal.copy(),
                    dt=sim.config.dt,
                    proximity=prox,
                )
            )
        sim.step()
    calls = _recorded_solves(c, observations)
    slots = max(
        {o.shape.n_obstacles for o, *_ in calls}, key=[o.shape.n_obstacles for o, *_ in calls].count
    )
    same = [cl for cl in calls if cl[0].shape.n_obstacles == slots]
    compiled = ddp.Ddp(dataclasses.replace(same[0][0].shape, jit=True))
    assert _compiled(compiled)
    for interp, u0, par, lo, hi in same:
        a = interp.solve(u0, par, lo, hi, 100, 1e-9)
        b = compiled.solve(u0, par, lo, hi, 100, 1e-9)
        assert a.ok and b.ok and a.status == b.status and a.iterations == b.iterations
        np.testing.assert_allclose(b.w, a.w, rtol=0, atol=1e-10)
        assert b.cost == pytest.approx(a.cost, rel=1e-12) and b.clearance == pytest.approx(
            a.clearance, abs=1e-12
        )
    assert len(same) >= 4
