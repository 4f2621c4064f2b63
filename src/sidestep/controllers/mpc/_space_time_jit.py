"""The compiled form of the space-time search's margin to the predicted discs
(:mod:`.space_time_search`; numba, the ``fast`` extra): the same arithmetic as the numpy path,
one pass over points and discs instead of a (points × discs) temporary.

- :func:`disc_margins`: δ_m(p, t) = min_j (|p − (c_j + u_j t)| − R_j(t)), with
  R_j(t) = R_j⁰ + g_j t (eq. (1) of :mod:`.space_time_search`: R_j⁰ = ρ_j + r + m_0,
  g_j = α |u_j|), for points p (N, A, S) at the bins' times t (S,).

Imported only by the compiled backend (:mod:`sidestep.core.kernels`); cached on disk.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def disc_margins(
    mx: np.ndarray,
    my: np.ndarray,
    t: np.ndarray,
    centre: np.ndarray,
    velocity: np.ndarray,
    r0: np.ndarray,
    g: np.ndarray,
    out: np.ndarray,
) -> None:
    """``out`` (N, A, S) ← δ_m at the points ``mx``, ``my`` (N, A, S) at the times ``t`` (S,)
    against the discs (``centre``, ``velocity`` (M, 2), ``r0``, ``g`` (M,))."""
    N, A, S = mx.shape
    M = len(r0)
    for s in range(S):
        ts = t[s]
        for n in range(N):
            for a in range(A):
                x, y = mx[n, a, s], my[n, a, s]
                best = np.inf
                for j in range(M):
                    dx = x - (centre[j, 0] + velocity[j, 0] * ts)
                    dy = y - (centre[j, 1] + velocity[j, 1] * ts)
                    d = np.sqrt(dx * dx + dy * dy) - (r0[j] + g[j] * ts)
                    if d < best:
                        best = d
                out[n, a, s] = best
