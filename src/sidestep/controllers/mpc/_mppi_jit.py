"""The compiled form of MPPI's sampling, rollouts and scoring (numba, the ``fast`` extra;
:mod:`.mppi_sampling`, :mod:`.mppi_scoring`): the same arithmetic in the same order and
precision as the numpy path, a pass over the K·T elements instead of a temporary array per
operation.

- :func:`positions`: θ_t = θ_0 + Σ_{s≤t} ω_s h, p_t = p_0 + Σ_{s≤t} v_s h (cos θ_{s−1}, sin θ_{s−1})
  (explicit Euler), float32, accumulated in the same order as numpy's cumulative sums;
- :func:`field_sums`: Σ_t c(x_t) and c_T(x_T) read from the flat cost fields at the cell of
  each point (clipped to the grid), summed in float64;
- :func:`uniforms`: the float32 uniforms of numpy's ``Generator.random`` from PCG64's 64-bit
  outputs;
- a step's two passes over the samples, :func:`sampled_inputs` (u = clip(ū + ε), rate-limited
  where the acceleration limits are held, ε, the headings, the rollout terms) and
  :func:`rolled_scores` (the positions from numpy's sine and cosine of the headings, the
  cost-field sums, S), and the update's Σ_k w^k ε^k
  (:func:`weighted_noise`): parallel over the samples (``prange``; :func:`set_threads`), each
  iteration writing its own sample's outputs only, so that no sum depends on the threads.

The numpy path and this one agree to float32 rounding (numba's scalar sine and cosine in
:func:`positions` may round the last bit otherwise than numpy's vectorised ones;
``tests/controllers/mpc/test_mppi_kernels.py``). Imported only by the compiled backend
(:mod:`sidestep.core.kernels`); cached on disk.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numba import njit, prange


@njit(cache=True)
def positions(
    pose: np.ndarray,
    v: np.ndarray,
    w: np.ndarray,
    dt: float,
    x: np.ndarray,
    y: np.ndarray,
    th: np.ndarray,
) -> None:
    """``x``, ``y``, ``th`` (K, T) float32 ← the unicycle under speeds ``v`` and turn rates
    ``w`` (K, T) from ``pose``, steps of ``dt``."""
    K, T = v.shape
    h = np.float32(dt)
    x0, y0, th0 = np.float32(pose[0]), np.float32(pose[1]), np.float32(pose[2])
    for k in range(K):
        sth = np.float32(0.0)
        sx = np.float32(0.0)
        sy = np.float32(0.0)
        for t in range(T):
            wdt = np.float32(w[k, t]) * h
            sth += wdt
            tk = sth + th0
            heading = tk - wdt
            step = np.float32(v[k, t]) * h
            sx += step * np.cos(heading)
            sy += step * np.sin(heading)
            x[k, t] = sx + x0
            y[k, t] = sy + y0
            th[k, t] = tk


@njit(cache=True)
def _cell(px: float, py: float, ox: float, oy: float, inv: float, nx: int, ny: int) -> int:
    fx = min(max((px - ox) * inv, 0.0), nx - 1.0)
    fy = min(max((py - oy) * inv, 0.0), ny - 1.0)
    return int(fx) * ny + int(fy)


@njit(cache=True)
def field_sums(
    x: np.ndarray,
    y: np.ndarray,
    ox: float,
    oy: float,
    inv: float,
    nx: int,
    ny: int,
    stage: np.ndarray,
    terminal: np.ndarray,
    s_out: np.ndarray,
    t_out: np.ndarray,
) -> None:
    """``s_out`` (K,) ← Σ_t stage[cell(x_t)] and ``t_out`` (K,) ← terminal[cell(x_T)]; an empty
    field leaves its output as it is."""
    K, T = x.shape
    for k in range(K):
        if stage.size:
            acc = 0.0
            for t in range(T):
                acc += np.float64(stage[_cell(x[k, t], y[k, t], ox, oy, inv, nx, ny)])
            s_out[k] = acc
        if terminal.size:
            c = _cell(x[k, T - 1], y[k, T - 1], ox, oy, inv, nx, ny)
            t_out[k] = np.float64(terminal[c])


@njit(cache=True)
def uniforms(raw: np.ndarray, out: np.ndarray) -> None:
    """``out`` (2n,) float32 ← the uniforms on [0, 1) numpy's ``Generator.random(…,
    dtype=float32)`` makes of PCG64's n 64-bit outputs ``raw``: each output gives two 32-bit
    draws, its low half first (PCG64's ``next32``), and each draw its upper 24 bits times
    2⁻²⁴; the same numbers bit for bit, from half the generator's calls."""
    scale = np.float32(1.0 / 16777216.0)
    low, shift = np.uint64(0xFFFFFFFF), np.uint64(8)
    for i in range(raw.size):
        r = raw[i]
        out[2 * i] = np.float32((r & low) >> shift) * scale
        out[2 * i + 1] = np.float32(r >> np.uint64(40)) * scale


POOL = int(vars(numba.config)["NUMBA_NUM_THREADS"])  # the threads numba's pool has

# the rollout terms :func:`sampled_inputs` sums (the rows of its ``parts``)
EFFORT, SMOOTH, CONTROL = 0, 1, 2


@njit(cache=True)
def _inputs_of(
    k: int,
    u_nom: np.ndarray,
    noise: np.ndarray,
    anc: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    h: np.float32,
    t0: np.float32,
    u_prev: np.ndarray,
    ctrl: np.ndarray,
    rate: np.ndarray,
    u: np.ndarray,
    eps: np.ndarray,
    heading: np.ndarray,
    step: np.ndarray,
    parts: np.ndarray,
) -> None:
    """Sample k of :func:`sampled_inputs`."""
    K, T = noise.shape[1], noise.shape[2]
    sth = np.float32(0.0)
    effort = 0.0
    smooth = 0.0
    control = 0.0
    pv, pw = u_prev[0], u_prev[1]
    for t in range(T):
        if k < K:
            v = u_nom[t, 0] + np.float64(noise[0, k, t])
            w = u_nom[t, 1] + np.float64(noise[1, k, t])
        else:
            v = anc[0, k - K, t]
            w = anc[1, k - K, t]
        v = min(max(v, lo[0]), hi[0])
        w = min(max(w, lo[1]), hi[1])
        r = 0 if t == 0 else 1
        if rate[r, 0] < np.inf:  # u_t = clip(u_{t−1} + clip(u_t − u_{t−1}, ±r_t))
            v = min(max(pv + min(max(v - pv, -rate[r, 0]), rate[r, 0]), lo[0]), hi[0])
        if rate[r, 1] < np.inf:
            w = min(max(pw + min(max(w - pw, -rate[r, 1]), rate[r, 1]), lo[1]), hi[1])
        ev = v - u_nom[t, 0]
        ew = w - u_nom[t, 1]
        u[0, k, t] = v
        u[1, k, t] = w
        eps[0, k, t] = ev
        eps[1, k, t] = ew
        effort += v * v + w * w
        smooth += (v - pv) * (v - pv) + (w - pw) * (w - pw)
        pv, pw = v, w
        control += ev * ctrl[0, t] + ew * ctrl[1, t]
        wdt = np.float32(w) * h
        sth += wdt
        heading[k, t] = (sth + t0) - wdt
        step[k, t] = np.float32(v) * h
    parts[EFFORT, k] = effort
    parts[SMOOTH, k] = smooth
    parts[CONTROL, k] = control


@njit(cache=True, parallel=True)
def sampled_inputs(
    u_nom: np.ndarray,
    noise: np.ndarray,
    anc: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    dt: float,
    th0: float,
    u_prev: np.ndarray,
    ctrl: np.ndarray,
    rate: np.ndarray,
    u: np.ndarray,
    eps: np.ndarray,
    heading: np.ndarray,
    step: np.ndarray,
    parts: np.ndarray,
) -> None:
    """The first pass of a step, one sample per iteration, the samples split over the threads
    (``prange``; each writes its own sample only, so the result does not depend on how they
    are split): for the K Gaussian samples u_t = clip(ū_t + ε_t) (``noise`` (2, K, T)
    float32, ``u_nom`` (T, 2)), for the A ancillary ones u_t = clip(``anc``), within [``lo``,
    ``hi``], rate-limited from u_{−1} = ``u_prev`` where ``rate`` (2, 2) is finite:
    u_t ← clip(u_{t−1} + clip(u_t − u_{t−1}, ±r_t)), r_0 = ``rate[0]``, r_t = ``rate[1]`` after
    it (:meth:`.mppi_sampling.Sampling.rate_limit`'s arithmetic); ``u`` and ``eps`` = u − ū
    (2, K + A, T) float64; the unicycle's heading at the
    start of each step θ_{t−1} = θ_0 + Σ_{s<t} ω_s h and its step v_t h (``heading``, ``step``
    (K + A, T) float32, summed as :func:`positions`); and ``parts`` (3, K + A) float64 ←
    Σ_t ‖u_t‖² (:data:`EFFORT`), Σ_t ‖u_t − u_{t−1}‖² with u_{−1} = ``u_prev``
    (:data:`SMOOTH`), Σ_t ε_t · ``ctrl``_t (:data:`CONTROL`, ``ctrl`` (2, T) = γ Σ⁻¹ū)."""
    h, t0 = np.float32(dt), np.float32(th0)
    for k in prange(noise.shape[1] + anc.shape[1]):
        _inputs_of(
            k, u_nom, noise, anc, lo, hi, h, t0, u_prev, ctrl, rate, u, eps, heading, step, parts
        )


@njit(cache=True)
def sampled_inputs_serial(
    u_nom: np.ndarray,
    noise: np.ndarray,
    anc: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    dt: float,
    th0: float,
    u_prev: np.ndarray,
    ctrl: np.ndarray,
    rate: np.ndarray,
    u: np.ndarray,
    eps: np.ndarray,
    heading: np.ndarray,
    step: np.ndarray,
    parts: np.ndarray,
) -> None:
    """:func:`sampled_inputs` on the calling thread alone."""
    h, t0 = np.float32(dt), np.float32(th0)
    for k in range(noise.shape[1] + anc.shape[1]):
        _inputs_of(
            k, u_nom, noise, anc, lo, hi, h, t0, u_prev, ctrl, rate, u, eps, heading, step, parts
        )


@njit(cache=True)
def _scores_of(
    k: int,
    step: np.ndarray,
    cos: np.ndarray,
    sin: np.ndarray,
    xs: np.float32,
    ys: np.float32,
    ox: float,
    oy: float,
    inv: float,
    nx: int,
    ny: int,
    stage: np.ndarray,
    terminal: np.ndarray,
    order: np.ndarray,
    weights: np.ndarray,
    parts: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    S: np.ndarray,
) -> None:
    """Sample k of :func:`rolled_scores`."""
    T = step.shape[1]
    sx = np.float32(0.0)
    sy = np.float32(0.0)
    acc = 0.0
    for t in range(T):
        sx += step[k, t] * cos[k, t]
        sy += step[k, t] * sin[k, t]
        px = sx + xs
        py = sy + ys
        x[k, t] = px
        y[k, t] = py
        if stage.size:
            acc += np.float64(stage[_cell(px, py, ox, oy, inv, nx, ny)])
    if terminal.size:
        acc += np.float64(terminal[_cell(x[k, T - 1], y[k, T - 1], ox, oy, inv, nx, ny)])
    for i in range(order.size):
        acc += weights[i] * parts[order[i], k]
    S[k] = acc


@njit(cache=True, parallel=True)
def rolled_scores(
    step: np.ndarray,
    cos: np.ndarray,
    sin: np.ndarray,
    x0: float,
    y0: float,
    ox: float,
    oy: float,
    inv: float,
    nx: int,
    ny: int,
    stage: np.ndarray,
    terminal: np.ndarray,
    order: np.ndarray,
    weights: np.ndarray,
    parts: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    S: np.ndarray,
) -> None:
    """The second pass, a sample per iteration as :func:`sampled_inputs`: the positions
    p_t = p_0 + Σ_{s≤t} v_s h (cos θ_{s−1}, sin θ_{s−1}) (``x``, ``y`` (K, T) float32 from
    ``step`` and the ``cos`` and ``sin`` of the headings, summed as :func:`positions`), and
    ``S`` (K,) ← Σ_t stage[cell(x_t)] + terminal[cell(x_T)] (an empty field: no term) plus
    the rows ``order`` of ``parts`` times ``weights``, added in that order, as
    :meth:`.mppi_scoring.Scoring._scores` adds its terms."""
    xs, ys = np.float32(x0), np.float32(y0)
    for k in prange(step.shape[0]):
        _scores_of(
            k, step, cos, sin, xs, ys, ox, oy, inv, nx, ny,
            stage, terminal, order, weights, parts, x, y, S,
        )  # fmt: skip


@njit(cache=True)
def rolled_scores_serial(
    step: np.ndarray,
    cos: np.ndarray,
    sin: np.ndarray,
    x0: float,
    y0: float,
    ox: float,
    oy: float,
    inv: float,
    nx: int,
    ny: int,
    stage: np.ndarray,
    terminal: np.ndarray,
    order: np.ndarray,
    weights: np.ndarray,
    parts: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    S: np.ndarray,
) -> None:
    """:func:`rolled_scores` on the calling thread alone."""
    xs, ys = np.float32(x0), np.float32(y0)
    for k in range(step.shape[0]):
        _scores_of(
            k, step, cos, sin, xs, ys, ox, oy, inv, nx, ny,
            stage, terminal, order, weights, parts, x, y, S,
        )  # fmt: skip


@njit(cache=True)
def _average_of(c: int, w: np.ndarray, eps: np.ndarray, out: np.ndarray) -> None:
    """Channel c of :func:`weighted_noise`."""
    K, T = eps.shape[1], eps.shape[2]
    acc = np.zeros(T)
    for k in range(K):
        wk = w[k]
        for t in range(T):
            acc[t] += wk * eps[c, k, t]
    for t in range(T):
        out[t, c] = acc[t]


@njit(cache=True, parallel=True)
def weighted_noise(w: np.ndarray, eps: np.ndarray, out: np.ndarray) -> None:
    """``out`` (T, 2) ← Σ_k w_k ε^k_t, the path-integral update's average of the noise
    ``eps`` (2, K, T) under the weights ``w`` (K,): a channel per thread, the samples summed
    in their order (the same sum whatever the number of threads)."""
    for c in prange(2):
        _average_of(c, w, eps, out)


@njit(cache=True)
def weighted_noise_serial(w: np.ndarray, eps: np.ndarray, out: np.ndarray) -> None:
    """:func:`weighted_noise` on the calling thread alone."""
    for c in range(2):
        _average_of(c, w, eps, out)


def passes(threads: int) -> tuple[Any, Any, Any]:
    """:func:`sampled_inputs`, :func:`rolled_scores` and :func:`weighted_noise` for ``threads``
    threads (0: numba's pool): on one, their serial twins, which launch no parallel region
    (none of numba's threading layers is then involved; the workqueue one cannot take launches
    from two threads at once), the same arithmetic."""
    if threads == 1 or POOL == 1:
        return sampled_inputs_serial, rolled_scores_serial, weighted_noise_serial
    return sampled_inputs, rolled_scores, weighted_noise


def set_threads(n: int) -> int:
    """Let the parallel passes called from this thread run on ``n`` threads (0: numba's
    whole pool, ``NUMBA_NUM_THREADS``, by default the cores; capped at it): the number it
    was before. One thread runs the serial passes (:func:`passes`): numba's pool is left
    alone (not even started)."""
    if n == 1 or POOL == 1:
        return 1
    before = int(numba.get_num_threads())
    numba.set_num_threads(POOL if n == 0 else min(n, POOL))
    return before
