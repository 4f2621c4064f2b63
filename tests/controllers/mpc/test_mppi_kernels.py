"""MPPI's compiled rollouts and cost-field gather (``controllers/mpc/_mppi_jit.py``) against
the numpy path they replace: the same positions and cell sums to float32 rounding, the same
saturated samples, the step's compiled passes (sampling, rollouts, scoring, the update's
average) the numpy path's, the same on one thread and on every core, and the same closed-loop
outcome."""

from __future__ import annotations

import numpy as np
import pytest

import sidestep
from sidestep.controllers import make
from sidestep.controllers.mpc.mppi_costs import EffortCost
from sidestep.core import kernels

pytest.importorskip("numba")
from sidestep.controllers.mpc import _mppi_jit


def _with(monkeypatch, backend: str):
    monkeypatch.setattr(kernels, "_env_backend", lambda: backend)


def _controller_after_steps(monkeypatch, backend: str, steps: int = 8, **params):
    _with(monkeypatch, backend)
    sim = sidestep.load("forest").simulator(
        controller="mppi", params={"samples": 300, "time_steps": 30, **params}, seed=3
    )
    for _ in range(steps):
        sim.step()
    return sim, sim.agents[0].controller.inner


def test_the_samples_are_the_numpy_ones(monkeypatch):
    lo, hi = np.array([0.0, -2.0]), np.array([1.0, 2.0])
    out = {}
    for backend in ("numpy", "numba"):
        _, c = _controller_after_steps(monkeypatch, backend)
        c.rng = np.random.default_rng(11)
        c.u_nom = U_NOM.copy()
        out[backend] = c.perturbed(300, 30, lo, hi)
    a, b = out["numpy"], out["numba"]
    assert a.shape == b.shape == (2, 300, 30)
    np.testing.assert_array_equal(a, b)  # the same draws, the same arithmetic
    # the bounds hold and bind: samples at both ends of each range
    for c_ in range(2):
        assert b[c_].min() == lo[c_] and b[c_].max() == hi[c_]


def test_the_rollouts_and_scores_are_the_numpy_ones(monkeypatch):
    rng = np.random.default_rng(5)
    u = np.stack([rng.uniform(0, 1, (400, 30)), rng.uniform(-2, 2, (400, 30))])
    res = {}
    for backend in ("numpy", "numba"):
        _, c = _controller_after_steps(monkeypatch, backend)
        pose = np.array([-3.1, 0.2, 0.3])
        x, y, th = c._positions(pose, u[0], u[1])
        S, terms = c._scores(x, y, u, u - c.u_nom.T[:, None, :])
        res[backend] = (x, y, th, S, terms)
    (xa, ya, tha, Sa, ta), (xb, yb, thb, Sb, tb) = res["numpy"], res["numba"]
    assert xb.dtype == np.float32
    for p, q in ((xa, xb), (ya, yb), (tha, thb)):
        np.testing.assert_allclose(p, q, rtol=0, atol=1e-5)
    assert set(ta) == set(tb) and {"state", "terminal"} <= set(tb)
    # a point may fall in the neighbouring cell after a last-bit difference: nearly all agree
    assert np.mean(np.isclose(Sa, Sb, rtol=1e-6)) > 0.98
    # the rollouts really are scored: the lowest and highest costs are far apart
    assert Sb.max() > 2 * Sb.min()


def test_the_compiled_controller_crosses_the_forest_like_numpy(monkeypatch):
    out = {}
    for backend in ("numpy", "numba"):
        _with(monkeypatch, backend)
        ep = sidestep.load("forest").run(
            controller="mppi", params={"samples": 300, "time_steps": 30}, seed=1
        )[0]
        out[backend] = ep
    assert out["numpy"].status == out["numba"].status == "reached"
    m_a, m_b = out["numpy"].metrics(), out["numba"].metrics()
    assert abs(m_a["time_to_goal"] - m_b["time_to_goal"]) < 0.1 * m_a["time_to_goal"]


def test_make_with_compiled_kernels_keeps_the_bounds(monkeypatch):
    _with(monkeypatch, "numba")
    c = make("mppi", samples=50, time_steps=10)
    c.reset(np.array([1.0, 0.0]))
    u = c.perturbed(50, 10, np.array([0.0, -2.0]), np.array([1.0, 2.0]))
    assert np.all((u[0] >= 0) & (u[0] <= 1)) and np.all(np.abs(u[1]) <= 2)


LO, HI = np.array([0.0, -2.0]), np.array([1.0, 2.0])
POSE = np.array([-3.1, 0.2, 0.3])


U_NOM = np.stack([np.linspace(0.2, 0.95, 30), np.linspace(-1.9, 1.9, 30)], axis=1)


def _sampled(c, method: str = "sampled"):
    """One step's samples from a fixed generator and nominal sequence, with the ancillary
    sequences: copies of (u, eps, S)."""
    c.rng = np.random.default_rng(11)
    c.u_nom = U_NOM.copy()
    anc = c.ancillary(POSE, LO, HI)
    return tuple(a.copy() for a in getattr(c, method)(POSE, LO, HI, anc))


THREE_WAYS = (("numpy", "sampled"), ("numba", "_sampled_numpy"), ("numba", "sampled"))


def _sampled_three_ways(monkeypatch, prepare=lambda c: None) -> dict:
    """One step's samples (:func:`_sampled`) on the numpy backend, by the numba backend's numpy
    path and by its compiled pass, each controller first set up by ``prepare``."""
    out = {}
    for backend, method in THREE_WAYS:
        _, c = _controller_after_steps(monkeypatch, backend)
        prepare(c)
        out[backend, method] = _sampled(c, method)
    return out


class EffortAgain(EffortCost):
    """A user's term (not one the compiled pass knows): scored on the rollouts afterwards."""

    name = "effort_again"
    weight = 0.5


@pytest.mark.parametrize("user_term", [False, True])
def test_the_compiled_step_samples_and_scores_as_numpy(monkeypatch, user_term):
    out = _sampled_three_ways(
        monkeypatch, lambda c: c.critics.append(EffortAgain()) if user_term else None
    )
    K = 300
    ref = out["numpy", "sampled"]
    u, eps, S = out["numba", "sampled"]
    assert u.shape[1] > K  # the ancillary sequences are among them
    for other in (ref, out["numba", "_sampled_numpy"]):
        np.testing.assert_array_equal(u, other[0])  # the same draws, clipped alike
        np.testing.assert_array_equal(eps, other[1])
        # a rollout may round its last bit otherwise and fall in the neighbouring cell
        assert np.mean(np.isclose(S, other[2], rtol=1e-9, atol=0)) > 0.98
    assert S.max() > 2 * S.min()  # the samples really are told apart
    np.testing.assert_array_equal(u[:, K:], np.clip(u[:, K:], LO[:, None, None], HI[:, None, None]))
    if user_term:  # the user's term is in S: half the effort more than without it
        _, c = _controller_after_steps(monkeypatch, "numba")
        S0 = _sampled(c)[2]
        np.testing.assert_allclose(S - S0, 0.5 * np.einsum("ckt,ckt->k", u, u), rtol=1e-9)


def test_the_update_averages_the_noise_as_numpy(monkeypatch):
    _, c = _controller_after_steps(monkeypatch, "numba")
    _, eps, S = _sampled(c)
    w = np.exp(-(S - S.min()) / c.params.temperature)
    w /= w.sum()
    np.testing.assert_allclose(c.weighted_noise(w, eps), np.einsum("k,ckt->tc", w, eps), 1e-12)


def test_threads_do_not_change_the_result(monkeypatch):
    if _mppi_jit.POOL < 2:
        pytest.skip("numba has one thread here")
    res = {}
    for threads in (1, 0, 0):
        _, c = _controller_after_steps(monkeypatch, "numba", threads=threads)
        u, eps, S = _sampled(c)
        w = np.exp(-(S - S.min()) / c.params.temperature)
        res.setdefault(threads, []).append((u, eps, S, c.weighted_noise(w / w.sum(), eps)))
    one, (every, again) = res[1][0], res[0]
    for a, b, c_ in zip(one, every, again):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(b, c_)
    # and closed loop: the same run, bit for bit, on one thread and on every core
    runs = []
    for threads in (1, 0):
        _with(monkeypatch, "numba")
        params = {"samples": 300, "time_steps": 30, "threads": threads}
        ep = sidestep.load("forest").run(controller="mppi", params=params, seed=1)[0]
        runs.append(ep)
    assert runs[0].status == "reached"
    np.testing.assert_array_equal(runs[0].x, runs[1].x)


@pytest.mark.parametrize("odd_first", [False, True])
def test_the_uniforms_are_the_generators_own(monkeypatch, odd_first):
    _with(monkeypatch, "numba")
    c = make("mppi", samples=50, time_steps=10)
    c.reset(np.array([1.0, 0.0]))
    c.rng, ref = np.random.default_rng(4), np.random.default_rng(4)
    if odd_first:  # a 32-bit half left over in the generator: numpy's own draw is taken
        c.rng.random(1, dtype=np.float32)
        ref.random(1, dtype=np.float32)
    out = np.empty((2, 1001), dtype=np.float32)
    c._uniforms(out)
    np.testing.assert_array_equal(out, ref.random((2, 1001), dtype=np.float32))
    assert out.min() >= 0.0 and out.max() < 1.0 and out.std() > 0.25
    # the generator is left where numpy's draw leaves it
    np.testing.assert_array_equal(c.rng.random(7), ref.random(7))


def test_the_rate_limited_samples_are_the_numpy_ones(monkeypatch):
    # the robot's own limits, 2 m/s² and 4 rad/s², at a 0.1 s period and 0.05 s rollout steps
    rate = np.array([[0.2, 0.4], [0.1, 0.2]])
    u_prev = np.array([0.35, -0.6])

    def limited(c):
        c.rate, c.u_prev = rate, u_prev

    out = _sampled_three_ways(monkeypatch, limited)
    u, eps, S = out["numba", "sampled"]
    for other in (out["numpy", "sampled"], out["numba", "_sampled_numpy"]):
        np.testing.assert_array_equal(u, other[0])  # rate-limited alike, to the last bit
        np.testing.assert_array_equal(eps, other[1])
        assert np.mean(np.isclose(S, other[2], rtol=1e-9, atol=0)) > 0.98
    # every sequence, the ancillary ones too, changes by at most a·Δt a step, and the limit
    # binds: the unlimited samples jump further (σ 0.2 m/s, 0.4 rad/s; ū spans its bounds)
    first = np.abs(u[:, :, 0] - u_prev[:, None])
    later = np.abs(np.diff(u, axis=2))
    for ch in range(2):
        assert first[ch].max() <= rate[0, ch] + 1e-12
        assert later[ch].max() <= rate[1, ch] + 1e-12
        assert later[ch].max() > 0.99 * rate[1, ch]
        assert u[ch].min() >= LO[ch] and u[ch].max() <= HI[ch]
    # the noise is the one applied: ū + ε is the limited input
    np.testing.assert_allclose(u - eps, np.broadcast_to(U_NOM.T[:, None, :], u.shape), atol=1e-12)
    # without the limit the same draws jump several times further in a step
    _, c = _controller_after_steps(monkeypatch, "numba")
    free = _sampled(c)[0]
    assert np.abs(np.diff(free, axis=2)).max() > 3 * rate[1].max()
