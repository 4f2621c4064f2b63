"""The space-time search's prediction and margins against hand-worked values, its compiled
margin against numpy's, and its plans: it waits or swerves for a disc crossing the straight
line, drives straight to a goal in the clear, and, boxed in by closing discs, the evasive
fallback escapes where the least-cost plan is struck."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.controllers.mpc.space_time_search import (
    Discs,
    Fields,
    SearchSettings,
    disc_margins,
    expand,
    reach,
    search,
)
from sidestep.core.kernels import numba_available
from sidestep.planning.motions import Primitives, sample_controls


def _disc(c, u, r=0.5) -> Discs:
    return Discs(np.array([c], float), np.array([u], float), np.array([r]))


def test_discs_are_predicted_at_constant_velocity():
    d = _disc((1.0, 2.0), (0.5, -1.0))
    np.testing.assert_allclose(d.at(np.array([0.0, 2.0]))[:, 0], [[1.0, 2.0], [2.0, 0.0]])


def test_the_reach_grows_with_the_look_ahead_by_the_fraction_of_the_speed():
    # a disc of 0.5 m at 3-4-5 speed (5 m/s): R(t) = 0.5 + 0.27 + 0.1 + 0.2 * 5 * t
    d = _disc((0.0, 0.0), (3.0, 4.0))
    R = reach(d, np.array([0.0, 1.0, 2.5]), 0.27, 0.1, 0.2)
    np.testing.assert_allclose(R[:, 0], [0.87, 1.87, 3.37])


def test_the_margin_is_the_distance_to_the_grown_disc():
    # at t = 1 the disc is at (2, 0), its reach 0.5 + 0.25 + 0 + 0.1 * 2 * 1 = 0.95
    d = _disc((0.0, 0.0), (2.0, 0.0))
    cfg = SearchSettings(margin=0.0, growth=0.1)
    mx, my = np.array([2.0, 5.0]).reshape(2, 1, 1), np.zeros((2, 1, 1))
    out = disc_margins(mx, my, np.array([1.0]), d, 0.25, cfg)
    np.testing.assert_allclose(out.ravel(), [-0.95, 2.05])


@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_the_compiled_margin_is_numpys(monkeypatch):
    rng = np.random.default_rng(3)
    mx, my = rng.normal(size=(2, 20, 9, 4)) * 3
    d = Discs(rng.normal(size=(6, 2)) * 3, rng.normal(size=(6, 2)), np.full(6, 0.5))
    t = np.arange(4) * 0.05 + 0.4
    fast = disc_margins(mx, my, t, d, 0.27, SearchSettings())
    monkeypatch.setenv("SIDESTEP_KERNELS", "numpy")
    slow = disc_margins(mx, my, t, d, 0.27, SearchSettings())
    np.testing.assert_allclose(fast, slow, atol=1e-12)


def _fields(goal, walls=()) -> Fields:
    """A grid of 0.05 m cells over [−5, 15] × [−10, 10]: the distance to the static points
    ``walls`` (10 m without), the Euclidean cost-to-go to ``goal``."""
    res = 0.05
    xs = -5.0 + (np.arange(400) + 0.5) * res
    ys = -10.0 + (np.arange(400) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    dist = np.full(gx.shape, 10.0)
    for wx, wy in walls:
        dist = np.minimum(dist, np.hypot(gx - wx, gy - wy))
    D = np.hypot(gx - goal[0], gy - goal[1])
    return Fields(dist, D, np.array([-5.0, -10.0]), res)


def _plan(discs: Discs, goal=(8.0, 0.0)):
    return search(
        np.zeros(3), np.array(goal), 0.5, 2.0, 2.0, 0.27, discs, _fields(goal), SearchSettings()
    )


@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_the_compiled_expansion_is_numpys(monkeypatch):
    rng = np.random.default_rng(5)
    prim = Primitives.build(0.3, 16, 2.0, (0.0, 0.5, 1.0), 0.2, 4)
    px, py = rng.uniform(-1, 3, size=(2, 30))
    k = rng.integers(0, 16, size=30)
    discs = Discs(rng.uniform(-1, 3, size=(5, 2)), rng.normal(size=(5, 2)), np.full(5, 0.5))
    walls = rng.uniform(-1, 3, size=(20, 2))
    args = (px, py, k, prim, 0.4 + (np.arange(4) + 0.5) * 0.05, discs, _fields((2.5, 1.0), walls))
    fast = expand(*args, np.array([2.5, 1.0]), 0.5, 0.27, SearchSettings())
    monkeypatch.setenv("SIDESTEP_KERNELS", "numpy")
    slow = expand(*args, np.array([2.5, 1.0]), 0.5, 0.27, SearchSettings())
    for name in ("ok", "arrive"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    for name in ("penalty", "lasting", "qx", "qy"):
        np.testing.assert_allclose(getattr(fast, name), getattr(slow, name), atol=1e-9)
    assert slow.ok.any() and not slow.ok.all()


def test_in_the_clear_the_plan_drives_straight_at_full_speed():
    plan = _plan(Discs(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)))
    np.testing.assert_allclose(plan.controls[:, 1], 0.0)
    np.testing.assert_allclose(plan.controls[:, 0], 2.0)
    assert plan.survived == len(plan.controls) == 15 and not plan.arrives


def test_the_plan_arrives_where_the_goal_is_within_the_horizon():
    plan = _plan(Discs(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)), goal=(3.0, 0.0))
    assert plan.arrives
    assert np.hypot(*(plan.path[-1, :2] - [3.0, 0.0])) <= 0.5 + 1e-9


def test_a_disc_crossing_the_straight_line_is_let_pass_or_swerved_round():
    # the disc crosses x = 4 downwards at 2 m/s, at y = 0 when the straight run gets there
    disc = _disc((4.0, 4.0), (0.0, -2.0))
    straight = np.c_[np.arange(1, 16) * 0.4, np.zeros(15)]  # the straight run's ends, 0.2 s apart
    gap = np.hypot(*(straight - disc.at(np.arange(1, 16) * 0.2)[:, 0]).T)
    assert gap.min() < 0.5 + 0.27  # driving straight collides
    plan = _plan(disc)
    assert plan.survived == len(plan.controls)
    ts = np.arange(len(plan.path)) * 0.2
    clear = np.hypot(*(plan.path[:, :2] - disc.at(ts)[:, 0]).T)
    assert clear.min() > 0.5 + 0.27
    assert not np.allclose(plan.controls, [2.0, 0.0])  # it slowed down or turned


def test_nothing_off_the_memorys_grid_is_free():
    # a grid over [−1, 3] × [−2, 2] only, the goal beyond it: the plan stays on the grid
    res = 0.05
    f = Fields(np.full((80, 80), 10.0), np.zeros((80, 80)), np.array([-1.0, -2.0]), res)
    plan = search(
        np.zeros(3),
        np.array([8.0, 0.0]),
        0.5,
        2.0,
        2.0,
        0.27,
        Discs(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0)),
        f,
        SearchSettings(),
    )
    assert plan.path[:, 0].max() < 3.0
    assert np.all(np.abs(plan.path[:, 1]) < 2.0)


def _first_contact(controls: np.ndarray, discs: Discs, horizon: float = 3.0) -> float:
    """When the robot (0.27 m) following ``controls`` from the origin, then waiting where they
    end, first touches a disc (inf: not within ``horizon``)."""
    n = int(round(horizon / 0.2))
    ctrl = np.vstack([controls, np.zeros((max(0, n - len(controls)), 2))])[:n]
    t, p = sample_controls(np.zeros(3), ctrl, 0.2, 0.02, horizon)
    gap = np.hypot(*(p[:, None] - discs.at(t)).transpose(2, 0, 1)) - discs.radius - 0.27
    hit = np.nonzero(gap.min(axis=1) < 0)[0]
    return float(t[hit[0]]) if len(hit) else np.inf


def test_boxed_in_by_three_closing_discs_the_evasive_plan_escapes():
    # discs ahead, ahead-left and ahead-right close in on the robot at 1 m/s; with a beam of
    # 30 the goal-directed nodes crowd out the ones that flee, and the least-cost plan is
    # struck within the horizon, the evasive one (away from the goal) is not
    c = np.array([[2.5, 0.0], [1.8, 1.8], [1.8, -1.8]])
    discs = Discs(c, -c / np.hypot(*c.T)[:, None], np.full(3, 0.5))
    goal = np.array([8.0, 0.0])

    def plan(evade: bool):
        cfg = SearchSettings(beam=30, evade=evade)
        return search(np.zeros(3), goal, 0.5, 2.0, 2.0, 0.27, discs, _fields(goal), cfg)

    plain, evasive = plan(False), plan(True)
    assert plain.survived < 15 and _first_contact(plain.controls, discs) < 1.5
    assert evasive.survived == 15 and _first_contact(evasive.controls, discs) == np.inf
