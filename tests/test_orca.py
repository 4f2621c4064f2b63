"""ORCA (van den Berg et al. 2011) and robots among robots: the reciprocal half-planes and the
linear program against the reference implementation (``pyrvo``, the RVO2 library's bindings),
and ``swap`` and ``crowd_crossing`` for the controllers that track moving obstacles."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest

import sidestep
from sidestep.controllers.reciprocal import orca_lines, orca_program, solve


def _configurations(n: int, seed: int = 1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        k = int(rng.integers(2, 8))
        yield (rng.uniform(-2, 2, (k, 2)), rng.uniform(-1, 1, (k, 2)), rng.uniform(-1.5, 1.5, (k, 2)))


def _ours(pos, vel, pref, r, v_max, tau, dt):
    out, feasible = [], []
    for i in range(len(pos)):
        o = np.arange(len(pos)) != i
        order = np.argsort(np.hypot(*(pos[o] - pos[i]).T), kind="stable")
        P, D = orca_lines(pos[i], vel[i], r, pos[o][order], vel[o][order], np.full(o.sum(), r), tau, dt, 0.5)
        v, ok = orca_program(P, D, 0, v_max, pref[i])
        out.append(v)
        feasible.append(ok)
    return np.array(out), np.array(feasible)


def test_orca_gives_the_reference_implementations_new_velocities() -> None:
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
        ours, ok = _ours(pos, vel, pref, r, v_max, tau, dt)
        err = np.abs(ours - ref).max(axis=1)
        assert np.all(err[ok] < 1e-4), err[ok].max()
        assert np.all(err[~ok] < 1e-2), err[~ok].max()
        n_feasible += int(ok.sum())
        n_fallback += int((~ok).sum())
    assert n_feasible > 500 and n_fallback > 50  # both branches were compared


def test_the_linear_program_finds_the_closest_permitted_velocity() -> None:
    # one half-plane v_x ≤ 0.5 (the line x = 0.5 upward: permitted side on its left)
    P, D = np.array([[0.5, 0.0]]), np.array([[0.0, 1.0]])
    v, k = solve(P, D, 1.0, np.array([1.0, 0.2]))
    assert k == 1 and np.allclose(v, [0.5, 0.2])
    # and v_x ≥ 0.7 as well: infeasible, the least violation is midway
    P2, D2 = np.array([[0.5, 0.0], [0.7, 0.0]]), np.array([[0.0, 1.0], [0.0, -1.0]])
    v, ok = orca_program(P2, D2, 0, 1.0, np.array([1.0, 0.0]))
    assert not ok and v[0] == pytest.approx(0.6)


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


@lru_cache(maxsize=None)
def _run(scenario: str, controller: str):
    return tuple(sidestep.load(scenario).run(controller, sim={"record_scans": False}))


@pytest.mark.parametrize("scenario", ["swap", "crowd_crossing"])
@pytest.mark.parametrize("controller", TRACKERS)
def test_robots_that_track_moving_obstacles_reach_among_robots(controller: str, scenario: str) -> None:
    for ep in _run(scenario, controller):
        assert ep.status == "reached", f"{ep.agent}: {ep.reason}"
        assert ep.metrics()["min_clearance"] > 0


def test_orca_is_registered_with_its_parameters() -> None:
    from sidestep.controllers import describe, names

    assert "orca" in names()
    fields = {f.name for f in describe("orca")}
    assert {"time_horizon", "responsibility", "max_neighbours", "keep_right"} <= fields
    with pytest.raises(sidestep.errors.ParameterError, match="time_horizont"):
        sidestep.make("orca", time_horizont=2.0)
