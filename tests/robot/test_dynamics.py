from __future__ import annotations

import numpy as np
import pytest

from sidestep.robot.dynamics import (
    Bicycle,
    DifferentialDrive,
    SingleIntegrator,
    Unicycle,
    unicycle_step,
)


def test_unicycle_matches_closed_form_arc():
    x0 = np.array([1.0, -2.0, 0.3])
    v, w, T = 0.8, 0.5, 3.0
    uni = Unicycle(max_speed=2, max_omega=2)
    x = x0.copy()
    for _ in range(300):
        x = uni.step(x, np.array([v, w]), T / 300)
    th = x0[2] + w * T
    exp = [
        x0[0] + v / w * (np.sin(th) - np.sin(x0[2])),
        x0[1] - v / w * (np.cos(th) - np.cos(x0[2])),
    ]
    assert x[:2] == pytest.approx(exp, abs=1e-12)
    # one exact step over T gives the same point: no integration error
    assert uni.step(x0, np.array([v, w]), T)[:2] == pytest.approx(exp, abs=1e-12)


def test_unicycle_straight_line_and_small_omega_limit():
    x0 = np.array([0.0, 0.0, np.pi / 4])
    x = unicycle_step(x0, 1.0, 0.0, 2.0)
    assert x[:2] == pytest.approx([np.sqrt(2), np.sqrt(2)])
    a = unicycle_step(x0, 1.0, 1e-12, 2.0)
    b = unicycle_step(x0, 1.0, 1e-6, 2.0)
    assert a[:2] == pytest.approx(b[:2], abs=1e-5)


def test_unicycle_deriv_is_the_limit_of_step():
    uni = Unicycle()
    x, u = np.array([0.2, 0.1, 1.0]), np.array([0.7, -0.4])
    h = 1e-6
    assert (uni.step(x, u, h) - x) / h == pytest.approx(uni.deriv(x, u), abs=1e-5)


def test_broadcasting_rolls_out_many_states():
    uni = Unicycle()
    X = np.zeros((5, 3))
    U = np.stack([np.linspace(0, 1, 5), np.linspace(-1, 1, 5)], axis=1)
    Y = uni.step(X, U, 0.5)
    for i in range(5):
        assert Y[i] == pytest.approx(uni.step(X[i], U[i], 0.5))


def test_saturation():
    uni = Unicycle(max_speed=1.0, min_speed=0.0, max_omega=2.0)
    assert uni.clip(np.array([3.0, -5.0])) == pytest.approx([1.0, -2.0])
    si = SingleIntegrator(max_speed=1.0)
    assert np.linalg.norm(si.clip(np.array([3.0, 4.0]))) == pytest.approx(1.0)
    dd = DifferentialDrive(max_wheel_speed=10)
    assert dd.clip(np.array([20.0, -20.0])) == pytest.approx([10, -10])
    bi = Bicycle(max_steer=0.5)
    assert bi.clip(np.array([0.5, 1.0]))[1] == pytest.approx(0.5)


def test_differential_drive_is_the_unicycle_of_its_wheels():
    dd = DifferentialDrive(wheel_radius=0.1, wheel_base=0.4, max_wheel_speed=30)
    u = dd.from_unicycle(np.zeros(3), 0.5, 1.0)
    v, w = dd.to_unicycle(np.zeros(3), u)
    assert (v, w) == pytest.approx((0.5, 1.0))
    x0 = np.array([0.0, 0.0, 0.1])
    assert dd.step(x0, u, 1.0) == pytest.approx(
        Unicycle(max_omega=5).step(x0, np.array([0.5, 1.0]), 1.0)
    )


def test_bicycle_turning_radius():
    bi = Bicycle(wheelbase=0.5, max_steer=0.5, max_speed=1.0)
    R = bi.min_turning_radius
    assert pytest.approx(0.5 / np.tan(0.5)) == R
    # a full circle at full steering returns to the start, with radius R
    x = np.zeros(3)
    T = 2 * np.pi * R / 1.0
    pts = [x]
    for _ in range(400):
        x = bi.step(x, np.array([1.0, 0.5]), T / 400)
        pts.append(x)
    pts = np.array(pts)
    assert pts[-1][:2] == pytest.approx([0, 0], abs=1e-9)
    assert np.hypot(pts[:, 0], pts[:, 1] - R) == pytest.approx(np.full(len(pts), R))
    # it cannot turn tighter than R whatever ω is asked for
    u = bi.from_unicycle(np.zeros(3), 1.0, 100.0)
    assert bi.to_unicycle(np.zeros(3), u)[1] == pytest.approx(1.0 / R)


def test_single_integrator_heading_follows_motion():
    si = SingleIntegrator(max_speed=2)
    x = si.step(np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0]), 1.0)
    assert x == pytest.approx([0.0, 1.0, np.pi / 2])
    x2 = si.step(x, np.zeros(2), 1.0)
    assert x2 == pytest.approx(x)
