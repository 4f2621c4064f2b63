"""The discs' predictions against hand-worked positions: on a constant turn rate and velocity a
disc runs round its circle, with a turn rate of 0 on its straight line, with an acceleration on
its parabola; the reach of a bounded acceleration; the compiled margin of turning discs is
numpy's."""

from __future__ import annotations

import numpy as np
import pytest

from sidestep.controllers.mpc.space_time_discs import Discs, disc_margins, reach
from sidestep.controllers.mpc.space_time_search import SearchSettings
from sidestep.core.kernels import numba_available


def test_a_turning_disc_is_predicted_on_its_circle():
    # at (2, 0) moving (0, 1) m/s and turning at 0.5 rad/s: the circle of radius |u|/ω = 2 m
    # about the origin, angle ω t: (√3, 1) at t = π/3 s, (0, 2) at π, (−2, 0) at 2π, (0, −2)
    # at 3π
    d = Discs(np.array([[2.0, 0.0]]), np.array([[0.0, 1.0]]), np.array([0.5]), np.array([0.5]))
    t = np.array([0.0, np.pi / 3, np.pi, 2 * np.pi, 3 * np.pi])
    want = [[2.0, 0.0], [np.sqrt(3.0), 1.0], [0.0, 2.0], [-2.0, 0.0], [0.0, -2.0]]
    np.testing.assert_allclose(d.at(t)[:, 0], want, atol=1e-12)
    # clockwise (ω = −0.5): the circle about (4, 0), a quarter turn at π s: (4, 2)
    cw = Discs(d.centre, d.velocity, d.radius, np.array([-0.5]))
    np.testing.assert_allclose(cw.at(np.array([np.pi]))[0, 0], [4.0, 2.0], atol=1e-12)


def test_a_disc_that_does_not_turn_is_predicted_on_its_straight_line():
    u = np.array([[0.5, -1.0]])
    for turn in (None, np.array([0.0]), np.array([1e-12])):
        d = Discs(np.array([[1.0, 2.0]]), u, np.array([0.5]), turn)
        np.testing.assert_allclose(d.at(np.array([0.0, 2.0]))[:, 0], [[1.0, 2.0], [2.0, 0.0]])


def test_an_accelerating_disc_is_predicted_on_its_parabola_then_straight_on():
    # from the origin at (1, 0) m/s accelerating at (0, 2) m/s² held for 1 s: (0.5, 0.25) at
    # 0.5 s; at 2 s x = 2, y = ½·2·1² + 2·1·(2 − 1) = 3 (2 m/s upward from 1 s)
    d = Discs(
        np.zeros((1, 2)), np.array([[1.0, 0.0]]), np.array([0.5]), None, np.array([[0, 2.0]]), 1.0
    )
    np.testing.assert_allclose(d.at(np.array([0.5, 2.0]))[:, 0], [[0.5, 0.25], [2.0, 3.0]])


def test_the_reach_of_a_bounded_acceleration_grows_with_the_square_of_the_look_ahead():
    # 0.5 + 0.27 + 0.1 + 0 + ½·2·t²: 0.87, 1.87, 4.87 at 0, 1, 2 s
    d = Discs(np.zeros((1, 2)), np.array([[3.0, 4.0]]), np.array([0.5]))
    R = reach(d, np.array([0.0, 1.0, 2.0]), 0.27, 0.1, 0.0, accel=2.0)
    np.testing.assert_allclose(R[:, 0], [0.87, 1.87, 4.87])


@pytest.mark.skipif(not numba_available(), reason="numba is not installed")
def test_the_compiled_margin_of_turning_discs_is_numpys(monkeypatch):
    rng = np.random.default_rng(5)
    mx, my = rng.normal(size=(2, 20, 9, 4)) * 3
    d = Discs(
        rng.normal(size=(6, 2)) * 3, rng.normal(size=(6, 2)), np.full(6, 0.5), rng.normal(size=6)
    )
    t = np.arange(4) * 0.05 + 0.4
    cfg = SearchSettings(accel=0.5)
    fast = disc_margins(mx, my, t, d, 0.27, cfg)
    monkeypatch.setenv("SIDESTEP_KERNELS", "numpy")
    slow = disc_margins(mx, my, t, d, 0.27, cfg)
    np.testing.assert_allclose(fast, slow, atol=1e-12)
