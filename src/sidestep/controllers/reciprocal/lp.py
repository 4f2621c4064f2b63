"""The 2-D linear programs of ORCA (van den Berg, Guy, Lin & Manocha 2011, §5.2).

Each ORCA half-plane is a directed line: a point p and a unit direction d; the permitted side
is the left one, the velocities v with det(d, p − v) ≤ 0 (det(a, b) = a_x b_y − a_y b_x).
With the speed disc ‖v‖ ≤ R:

- :func:`solve` (the paper's program, eq. 9): the velocity of the disc and every half-plane
  closest to the preferred one, by the incremental randomised-order algorithm of de Berg et al.
  (Computational Geometry, §4.4) taken in the given order: each half-plane the current optimum
  violates moves the optimum onto its line (:func:`_on_line`, a 1-D program on that line);
- when the program is infeasible (:func:`_least_violation`, the paper's §5.3 fallback), the
  velocity that minimises the largest distance it violates a half-plane by, a 3-D program
  solved as a sequence of 2-D ones on the lines' bisectors, the first ``hard`` lines (static
  obstacles) kept as constraints throughout.

A program has as many lines as there are scan returns within reach, a few hundred where a
robot stands among obstacles: :func:`orca_program` and :func:`solve` run the compiled loops of
:mod:`._lp_jit` where numba is installed (the ``fast`` extra; ``backend``, as
:mod:`sidestep.core.kernels` chooses), and here otherwise, where a 1-D program on line i takes the
bounds of lines 0..i−1 at once as arrays beyond 32 of them. Both give the same velocities, bit
for bit.
"""

from __future__ import annotations

import numpy as np

from ...core import kernels

EPS = 1e-5
_JIT = "sidestep.controllers.reciprocal._lp_jit"
_LOOP = 32  # earlier lines up to which a 1-D program loops over them (arrays beyond)


def _det(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


def _on_line(
    P: np.ndarray, D: np.ndarray, i: int, R: float, opt: np.ndarray, direction: bool
) -> np.ndarray | None:
    """The optimum on line i subject to lines 0..i−1 and the disc, or None when none is left.
    ``direction``: optimise along the unit direction ``opt`` instead of toward the point."""
    px, py = P[i]
    dx, dy = D[i]
    dot = px * dx + py * dy
    disc = dot * dot + R * R - (px * px + py * py)
    if disc < 0.0:
        return None  # the line misses the speed disc
    s = np.sqrt(disc)
    t_lo, t_hi = -dot - s, -dot + s
    if i <= _LOOP:
        for j in range(i):
            den = _det(dx, dy, D[j, 0], D[j, 1])
            num = _det(D[j, 0], D[j, 1], px - P[j, 0], py - P[j, 1])
            if abs(den) <= EPS:  # parallel lines
                if num < 0.0:
                    return None
                continue
            t = num / den
            if den >= 0.0:
                t_hi = min(t_hi, t)
            else:
                t_lo = max(t_lo, t)
            if t_lo > t_hi:
                return None
    else:
        # the same bounds of every earlier line j at once: t = det(d_j, p_i − p_j) /
        # det(d_i, d_j), an upper bound where det(d_i, d_j) ≥ 0, a lower one otherwise; a
        # parallel line (|det| ≤ EPS) leaves nothing when p_i lies on its wrong side
        Dj, Pj = D[:i], P[:i]
        den = dx * Dj[:, 1] - dy * Dj[:, 0]
        num = Dj[:, 0] * (py - Pj[:, 1]) - Dj[:, 1] * (px - Pj[:, 0])
        parallel = np.abs(den) <= EPS
        if np.any(parallel & (num < 0.0)):
            return None
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        bound = ~parallel & ~np.isnan(t)  # a NaN bound binds nothing (as min/max of floats)
        upper, lower = t[bound & (den >= 0.0)], t[bound & (den < 0.0)]
        if len(upper):
            t_hi = min(t_hi, upper.min())
        if len(lower):
            t_lo = max(t_lo, lower.max())
        if t_lo > t_hi:
            return None
    if direction:
        t = t_hi if opt[0] * dx + opt[1] * dy > 0.0 else t_lo
    else:
        t = min(max(dx * (opt[0] - px) + dy * (opt[1] - py), t_lo), t_hi)
    return np.array([px + t * dx, py + t * dy])


def solve(
    P: np.ndarray,
    D: np.ndarray,
    R: float,
    opt: np.ndarray,
    direction: bool = False,
    backend: str | None = None,
) -> tuple[np.ndarray, int]:
    """(the velocity of the disc ‖v‖ ≤ R and the half-planes closest to ``opt``, the number of
    lines it satisfies before the first it cannot: ``len(P)`` when the program is feasible).
    ``backend``: ``"numba"`` (:mod:`._lp_jit`), ``"numpy"`` or ``"auto"``; None: as
    :mod:`sidestep.core.kernels` chooses."""
    jit = kernels.compiled(_JIT, backend)
    if jit is not None:
        return jit.solve_compiled(P, D, R, np.asarray(opt, dtype=float), direction)
    return _solve(P, D, R, opt, direction)


def _solve(
    P: np.ndarray, D: np.ndarray, R: float, opt: np.ndarray, direction: bool = False
) -> tuple[np.ndarray, int]:
    opt = np.asarray(opt, dtype=float)
    if direction:
        v = opt * R
    elif opt @ opt > R * R:
        v = opt / np.sqrt(opt @ opt) * R
    else:
        v = opt.copy()
    for i in range(len(P)):
        if _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1]) > 0.0:
            w = _on_line(P, D, i, R, opt, direction)
            if w is None:
                return v, i
            v = w
    return v, len(P)


def _least_violation(
    P: np.ndarray, D: np.ndarray, hard: int, begin: int, R: float, v: np.ndarray
) -> np.ndarray:
    """From line ``begin`` on, move v so that the largest violation of lines hard.. is least,
    lines 0..hard−1 kept as they are."""
    worst = 0.0
    for i in range(begin, len(P)):
        if _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1]) <= worst:
            continue
        pts, dirs = [P[:hard]], [D[:hard]]
        for j in range(hard, i):
            den = _det(D[i, 0], D[i, 1], D[j, 0], D[j, 1])
            if abs(den) <= EPS:
                if D[i] @ D[j] > 0.0:
                    continue  # the same direction: line j is no tighter than i
                point = 0.5 * (P[i] + P[j])
            else:
                point = P[i] + _det(D[j, 0], D[j, 1], *(P[i] - P[j])) / den * D[i]
            bis = D[j] - D[i]
            pts.append(point[None])
            dirs.append((bis / np.hypot(*bis))[None])
        Pi, Di = np.concatenate(pts), np.concatenate(dirs)
        w, k = _solve(Pi, Di, R, np.array([-D[i, 1], D[i, 0]]), direction=True)
        if k == len(Pi):  # else rounding: keep v
            v = w
        worst = _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1])
    return v


def orca_program(
    P: np.ndarray,
    D: np.ndarray,
    hard: int,
    R: float,
    v_pref: np.ndarray,
    backend: str | None = None,
) -> tuple[np.ndarray, bool]:
    """(the new velocity, whether every half-plane holds): the program of eq. 9, and where it
    is infeasible the least-violation fallback with the first ``hard`` lines kept.
    ``backend``: as :func:`solve`."""
    jit = kernels.compiled(_JIT, backend)
    if jit is not None:
        return jit.orca_program_compiled(P, D, hard, R, np.asarray(v_pref, dtype=float))
    v, k = _solve(P, D, R, v_pref)
    if k == len(P):
        return v, True
    return _least_violation(P, D, hard, k, R, v), False


__all__ = ["orca_program", "solve"]
