"""The compiled form of :func:`.arcs.arc_distance`'s pair loop (numba, the ``fast`` extra): the
same pairs, the same formulas in the same order, one pass in machine code instead of arrays of
every pair.

For a point p = (x, y) (robot frame) with a = (|p|² − r²)/2, the arcs that meet it are those
with |κ a − y| ≤ r, an interval of κ found by bisection in the sorted curvatures (widened by
10⁻⁹ relative, then each candidate put to the exact test, as :func:`.arcs.annulus_pairs`);
along each, with k = |κ| and y' = y·sgn κ,

    θ_p = atan2(k x, 1 − k y') mod 2π,   cos Δ = (1 − k y' + k² a) / √(k²|p|² − 2 k y' + 1),
    s(κ, p) = ((θ_p − Δ) mod 2π) / k           (s = x − √(r² − y²) on a straight line, |κ| < 10⁻⁴)

and the distance of arc i is the least s over its points (from ``cap``). Imported only by
:func:`.arcs.arc_distance` with the compiled backend (:mod:`sidestep.core.kernels`); cached on disk
(``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...world._raycast_jit import (  # the same sorted-array searches
    _bisect_left,
    _bisect_right,
)

TWO_PI = 2.0 * math.pi
STRAIGHT = 1e-4  # as :data:`.arcs.STRAIGHT`
PRUNE = 1e-3  # m below the bound |p| − r at which a pair is still computed (rounding of s)


@njit(cache=True, inline="always")
def _mod(a: float, b: float) -> float:  # pragma: no cover - compiled
    """a mod b with the sign of b, as numpy's ``mod`` computes it."""
    m = np.fmod(a, b)
    if m != 0.0:
        if (b < 0.0) != (m < 0.0):
            m += b
    else:
        m = math.copysign(0.0, b)
    return m


@njit(cache=True)
def arc_min(
    kappa: np.ndarray,
    order: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    a: np.ndarray,
    r: np.ndarray,
    rho2: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """out[i] = min(out[i], s(κ_i, p_j)) over the pairs (i, j) of the annulus test; ``order``
    sorts ``kappa`` (stable)."""
    ks = kappa[order]
    for j in range(x.shape[0]):
        aj, yj, rj, xj = a[j], y[j], r[j], x[j]
        lo_k, hi_k = (yj - rj) / aj, (yj + rj) / aj
        lo = _bisect_left(ks, lo_k - 1e-9 * (1.0 + abs(lo_k)))
        hi = _bisect_right(ks, hi_k + 1e-9 * (1.0 + abs(hi_k)))
        bound = math.sqrt(rho2[j]) - rj - PRUNE  # s ≥ |p| − r: no arc meets p sooner
        for q in range(lo, hi):
            i = order[q]
            if bound >= out[i]:
                continue  # p cannot lower this arc's distance
            k = kappa[i]
            if not abs(k * aj - yj) <= rj:
                continue
            if abs(k) < STRAIGHT:
                g = rj * rj - yj * yj
                s = xj - math.sqrt(g if g > 0.0 else 0.0)
                if not s >= 0.0:
                    s = math.inf
            else:
                kk = abs(k)
                yy = -yj if k < 0.0 else yj
                d2 = kk * kk * rho2[j] - 2.0 * kk * yy + 1.0
                denom = math.sqrt(d2 if d2 > 1e-300 else 1e-300)
                c = (1.0 - kk * yy + kk * kk * aj) / denom
                c = -1.0 if c < -1.0 else (1.0 if c > 1.0 else c)
                delta = math.acos(c)
                theta = _mod(math.atan2(kk * xj, 1.0 - kk * yy), TWO_PI)
                s = _mod(theta - delta, TWO_PI) / kk
            if s < out[i]:
                out[i] = s


__all__ = ["arc_min"]
