"""The compiled form of ORCA's linear programs (:mod:`.lp`; numba, the ``fast`` extra): the same
algorithms, the same operations in the same order, looped in machine code.

- the program of eq. 9 (van den Berg et al. 2011, §5.2): the velocity of the disc ‖v‖ ≤ R and
  every half-plane det(d_i, p_i − v) ≤ 0 closest to the preferred one, by the incremental
  algorithm of de Berg et al. (§4.4) in the given order: a half-plane the optimum violates moves
  it onto its line, the 1-D program t ∈ [t_lo, t_hi] on p_i + t d_i with

      t_lo, t_hi = −p_i·d_i ∓ √((p_i·d_i)² + R² − |p_i|²)                  (the disc)
      t = det(d_j, p_i − p_j) / det(d_i, d_j)  an upper bound where det(d_i, d_j) ≥ 0,
                                               a lower bound otherwise (lines j < i);

- the least-violation fallback (§5.3) where it is infeasible: for each line i still violated by
  more than the worst so far, the 2-D program on the bisectors of line i with every line j of
  hard ≤ j < i, the first ``hard`` lines kept, optimising along the normal of line i.

A program has a few hundred lines where a robot stands among scan returns, and the numpy path
(:mod:`.lp`) pays an interpreted step per line pair; here it is a machine-code loop. Imported
only by :func:`.lp.orca_program` with the compiled backend (:mod:`sidestep.core.kernels`); cached on
disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EPS = 1e-5  # |det(d_i, d_j)| at or below which two lines are parallel (as :mod:`.lp`)


@njit(cache=True, inline="always")
def _det(ax: float, ay: float, bx: float, by: float) -> float:  # pragma: no cover - compiled
    return ax * by - ay * bx


@njit(cache=True)
def _on_line(
    P: np.ndarray,
    D: np.ndarray,
    i: int,
    R: float,
    ox: float,
    oy: float,
    direction: bool,
    out: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """The optimum on line i subject to lines 0..i−1 and the disc, written to ``out``; False
    where none is left. ``direction``: optimise along (ox, oy) instead of toward it."""
    px, py = P[i, 0], P[i, 1]
    dx, dy = D[i, 0], D[i, 1]
    dot = px * dx + py * dy
    disc = dot * dot + R * R - (px * px + py * py)
    if disc < 0.0:
        return False
    s = math.sqrt(disc)
    t_lo, t_hi = -dot - s, -dot + s
    for j in range(i):
        den = _det(dx, dy, D[j, 0], D[j, 1])
        num = _det(D[j, 0], D[j, 1], px - P[j, 0], py - P[j, 1])
        if abs(den) <= EPS:
            if num < 0.0:
                return False
            continue
        t = num / den
        if den >= 0.0:
            if t < t_hi:
                t_hi = t
        elif t > t_lo:
            t_lo = t
        if t_lo > t_hi:
            return False
    if direction:
        t = t_hi if ox * dx + oy * dy > 0.0 else t_lo
    else:
        t = dx * (ox - px) + dy * (oy - py)
        if t_lo > t:
            t = t_lo
        if t_hi < t:
            t = t_hi
    out[0] = px + t * dx
    out[1] = py + t * dy
    return True


@njit(cache=True)
def _solve(
    P: np.ndarray, D: np.ndarray, R: float, ox: float, oy: float, direction: bool, v: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The program of eq. 9 into ``v``; the number of lines satisfied before the first that
    cannot be (``len(P)`` when feasible)."""
    if direction:
        v[0], v[1] = ox * R, oy * R
    else:
        n2 = ox * ox + oy * oy
        if n2 > R * R:
            n = math.sqrt(n2)
            v[0], v[1] = ox / n * R, oy / n * R
        else:
            v[0], v[1] = ox, oy
    w = np.empty(2)
    for i in range(P.shape[0]):
        if _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1]) > 0.0:
            if not _on_line(P, D, i, R, ox, oy, direction, w):
                return i
            v[0], v[1] = w[0], w[1]
    return P.shape[0]


@njit(cache=True)
def _least_violation(
    P: np.ndarray, D: np.ndarray, hard: int, begin: int, R: float, v: np.ndarray
) -> None:  # pragma: no cover - compiled
    """From line ``begin`` on, move v (in place) so that the largest violation of lines
    hard.. is least, lines 0..hard−1 kept as they are."""
    worst = 0.0
    n = P.shape[0]
    Pi = np.empty((n, 2))
    Di = np.empty((n, 2))
    Pi[:hard] = P[:hard]
    Di[:hard] = D[:hard]
    w = np.empty(2)
    for i in range(begin, n):
        if _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1]) <= worst:
            continue
        m = hard
        for j in range(hard, i):
            den = _det(D[i, 0], D[i, 1], D[j, 0], D[j, 1])
            if abs(den) <= EPS:
                if D[i, 0] * D[j, 0] + D[i, 1] * D[j, 1] > 0.0:
                    continue  # the same direction: line j is no tighter than i
                Pi[m, 0] = 0.5 * (P[i, 0] + P[j, 0])
                Pi[m, 1] = 0.5 * (P[i, 1] + P[j, 1])
            else:
                f = _det(D[j, 0], D[j, 1], P[i, 0] - P[j, 0], P[i, 1] - P[j, 1]) / den
                Pi[m, 0] = P[i, 0] + f * D[i, 0]
                Pi[m, 1] = P[i, 1] + f * D[i, 1]
            bx, by = D[j, 0] - D[i, 0], D[j, 1] - D[i, 1]
            h = math.hypot(bx, by)
            Di[m, 0], Di[m, 1] = bx / h, by / h
            m += 1
        k = _solve(Pi[:m], Di[:m], R, -D[i, 1], D[i, 0], True, w)
        if k == m:  # else rounding: keep v
            v[0], v[1] = w[0], w[1]
        worst = _det(D[i, 0], D[i, 1], P[i, 0] - v[0], P[i, 1] - v[1])


@njit(cache=True)
def _program(
    P: np.ndarray, D: np.ndarray, hard: int, R: float, ox: float, oy: float, v: np.ndarray
) -> bool:  # pragma: no cover - compiled
    k = _solve(P, D, R, ox, oy, False, v)
    if k == P.shape[0]:
        return True
    _least_violation(P, D, hard, k, R, v)
    return False


def solve_compiled(
    P: np.ndarray, D: np.ndarray, R: float, opt: np.ndarray, direction: bool
) -> tuple[np.ndarray, int]:
    """:func:`.lp.solve`, compiled."""
    v = np.empty(2)
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 2)
    D = np.ascontiguousarray(D, dtype=float).reshape(-1, 2)
    k = _solve(P, D, float(R), float(opt[0]), float(opt[1]), bool(direction), v)
    return v, int(k)


def orca_program_compiled(
    P: np.ndarray, D: np.ndarray, hard: int, R: float, v_pref: np.ndarray
) -> tuple[np.ndarray, bool]:
    """:func:`.lp.orca_program`, compiled."""
    v = np.empty(2)
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 2)
    D = np.ascontiguousarray(D, dtype=float).reshape(-1, 2)
    ok = _program(P, D, int(hard), float(R), float(v_pref[0]), float(v_pref[1]), v)
    return v, bool(ok)


__all__ = ["orca_program_compiled", "solve_compiled"]
