"""ORCA (van den Berg et al. 2011) and robots among robots: the reciprocal half-planes and the
linear program against the reference implementation (``pyrvo``, the RVO2 library's bindings),
and ``swap`` and ``crowd_crossing`` for the controllers that track moving obstacles."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from _numerics import assert_ulp_close

import sidestep
from sidestep.controllers.reciprocal import orca_lines, orca_program, solve
from sidestep.core.kernels import numba_available


def _configurations(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        k = int(rng.integers(2, 8))
        yield (
            rng.uniform(-2, 2, (k, 2)),
            rng.uniform(-1, 1, (k, 2)),
            rng.uniform(-1.5, 1.5, (k, 2)),
        )


def _ours(pos, vel, pref, r, v_max, tau, dt, backend=None):
    out, feasible = [], []
    for i in range(len(pos)):
        o = np.arange(len(pos)) != i
        order = np.argsort(np.hypot(*(pos[o] - pos[i]).T), kind="stable")
        P, D = orca_lines(
            pos[i], vel[i], r, pos[o][order], vel[o][order], np.full(o.sum(), r), tau, dt, 0.5
        )
        v, ok = orca_program(P, D, 0, v_max, pref[i], backend=backend)
        out.append(v)
        feasible.append(ok)
    return np.array(out), np.array(feasible)


BACKENDS = [
    "numpy",
    pytest.param(
        "numba",
        marks=pytest.mark.skipif(
            not numba_available(), reason="numba is not installed (the fast extra)"
        ),
    ),
]


@pytest.mark.parametrize("backend", BACKENDS)
def test_orca_gives_the_reference_implementations_new_velocities(backend: str) -> None:
    """Same agents, velocities and preferred velocities as RVO2 (``pyrvo``): the same new
    velocities. RVO2 computes in single precision: feasible programs agree to 1e-4 m/s; the
    least-violation fallback, a cascade of projections, to 1e-2 m/s."""
    pyrvo = pytest.importorskip("pyrvo")
    r, v_max, tau, dt = 0.3, 1.2, 2.0, 0.1
    n_feasible = n_fallback = 0
    for pos, vel, pref in _configurations(200):
        sim = pyrvo.RVOSimulator(dt, 100.0, 20, tau, 1.0, r, v_max, pyrvo.Vector2(0.0, 0.0))
        for i in range(len(pos)):
            sim.add_agent(tuple(pos[i]))
            sim.set_agent_velocity(i, tuple(vel[i]))
            sim.set_agent_pref_velocity(i, tuple(pref[i]))
        sim.do_step()
        ref = np.array([sim.get_agent_velocity(i).to_tuple() for i in range(len(pos))])
        ours, ok = _ours(pos, vel, pref, r, v_max, tau, dt, backend)
        err = np.abs(ours - ref).max(axis=1)
        assert np.all(err[ok] < 1e-4), err[ok].max()
        assert np.all(err[~ok] < 1e-2), err[~ok].max()
        n_feasible += int(ok.sum())
        n_fallback += int((~ok).sum())
    assert n_feasible > 500 and n_fallback > 50  # both branches were compared


@pytest.mark.parametrize("backend", BACKENDS)
def test_the_linear_program_finds_the_closest_permitted_velocity(backend: str) -> None:
    # one half-plane v_x ≤ 0.5 (the line x = 0.5 upward: permitted side on its left)
    P, D = np.array([[0.5, 0.0]]), np.array([[0.0, 1.0]])
    v, k = solve(P, D, 1.0, np.array([1.0, 0.2]), backend=backend)
    assert k == 1 and np.allclose(v, [0.5, 0.2])
    # and v_x ≥ 0.7 as well: infeasible, the least violation is midway
    P2, D2 = np.array([[0.5, 0.0], [0.7, 0.0]]), np.array([[0.0, 1.0], [0.0, -1.0]])
    v, ok = orca_program(P2, D2, 0, 1.0, np.array([1.0, 0.0]), backend=backend)
    assert not ok and v[0] == pytest.approx(0.6)
    # no lines: the preferred velocity, saturated by the disc
    v, ok = orca_program(
        np.zeros((0, 2)), np.zeros((0, 2)), 0, 1.0, np.array([3.0, 4.0]), backend=backend
    )
    assert ok and np.allclose(v, [0.6, 0.8])


def _scan_programs(n: int, seed: int = 2):
    """Programs as a robot among scan returns has them: up to a few hundred static lines (hard),
    then a few neighbours'; most are infeasible, so both the program and its fallback run."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        m = int(rng.integers(1, 300))
        v = rng.uniform(-1, 1, 2)
        pts = rng.uniform(-1.5, 1.5, (m, 2)) * rng.uniform(0.3, 1.5)
        P, D = orca_lines(np.zeros(2), v, 0.37, pts, np.zeros((m, 2)), np.zeros(m), 1.0, 0.1, 1.0)
        k = int(rng.integers(0, 5))
        Pm, Dm = orca_lines(
            np.zeros(2),
            v,
            0.37,
            rng.uniform(-3, 3, (k, 2)),
            rng.uniform(-1, 1, (k, 2)),
            np.full(k, 0.3),
            2.0,
            0.1,
            0.5,
        )
        a = rng.uniform(-np.pi, np.pi)
        yield np.concatenate([P, Pm]), np.concatenate([D, Dm]), m, np.array([np.cos(a), np.sin(a)])


@pytest.mark.skipif(not numba_available(), reason="numba is not installed (the fast extra)")
def test_the_compiled_programs_give_the_numpy_velocities_within_rounding() -> None:
    n_infeasible = n_long = 0
    for P, D, hard, pref in _scan_programs(300):
        v_np, ok_np = orca_program(P, D, hard, 1.0, pref, backend="numpy")
        v_nb, ok_nb = orca_program(P, D, hard, 1.0, pref, backend="numba")
        assert ok_np == ok_nb
        assert_ulp_close(v_nb, v_np, scale=1.0)  # of the speed bound, 1 m/s
        w_np, k_np = solve(P, D, 1.0, pref, direction=True, backend="numpy")
        w_nb, k_nb = solve(P, D, 1.0, pref, direction=True, backend="numba")
        assert k_np == k_nb
        assert_ulp_close(w_nb, w_np, scale=1.0)
        n_infeasible += not ok_np
        n_long += len(P) > 64
    assert n_infeasible > 100 and n_long > 100  # the fallback and the array path both ran


def test_two_robots_head_on_pass_each_other_with_half_the_avoidance_each() -> None:
    pos = np.array([[-1.0, 0.0], [1.0, 0.0]])
    vel = np.array([[1.0, 0.0], [-1.0, 0.0]])
    pref = vel + [[0.0, 0.01], [0.0, -0.01]]  # point-symmetric, as the configuration is
    new, ok = _ours(pos, vel, pref, 0.3, 1.0, 2.0, 0.1)
    assert ok.all()
    assert np.allclose(new[0], -new[1], atol=1e-9)  # reciprocal: symmetric changes
    assert abs(new[0, 1]) > 0.05  # each sidesteps


# ---------------------------------------------------------------------------- robots among robots
TRACKERS = ("dwa", "cvm", "mppi", "orca")


@cache
def _run(scenario: str, controller: str):
    return tuple(sidestep.load(scenario).run(controller, sim={"record_scans": False}))


@pytest.mark.parametrize("scenario", ["swap", "crowd_crossing"])
@pytest.mark.parametrize("controller", TRACKERS)
def test_robots_that_track_moving_obstacles_reach_among_robots(
    controller: str, scenario: str
) -> None:
    for ep in _run(scenario, controller):
        assert ep.status == "reached", f"{ep.agent}: {ep.reason}"
        assert ep.metrics()["min_clearance"] > 0


def test_orca_is_registered_with_its_parameters() -> None:
    from sidestep.controllers import describe, names

    assert "orca" in names()
    fields = {f.name for f in describe("orca")}
    assert {"time_horizon", "responsibility", "max_neighbours", "keep_right"} <= fields
    with pytest.raises(sidestep.core.errors.ParameterError, match="time_horizont"):
        sidestep.make("orca", time_horizont=2.0)
