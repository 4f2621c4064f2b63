"""Circle fits to scan clusters: the algebraic (Kåsa) least-squares circle of every cluster.

    x² + y² + D x + E y + F = 0,   centre c = −(D, E)/2,   radius ρ = √(|c|² − F),

solved for all clusters at once from their summed normal equations, in coordinates centred per
cluster for a well-conditioned 3 × 3 system.

A cluster that no one circle fits may be two discs seen as one run of hits (two cylinders
overlapping or touching in the scan): :func:`split_pairs` cuts such a run in two at the hit that
leaves the least squared residual, the two-piece case of the optimal segmentation of a curve by
exhaustive search over its break points (Bellman, "On the approximation of curves by line
segments using dynamic programming", CACM 1961; here the pieces are circles), and keeps the cut
where both pieces fit a circle within the tolerance.
"""

from __future__ import annotations

import numpy as np


def fit_circles(
    points: np.ndarray, label: np.ndarray, min_points: int = 4, tol: float = 0.01
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kåsa circles of every cluster: centres (M, 2), radii (M,) and a ``valid`` mask (M,):
    false where a cluster has fewer than ``min_points`` hits, its points are collinear, or
    they lie farther than ``tol`` (m, RMS) from the circle (a corner, a wall's bend)."""
    m = int(label.max()) + 1 if len(label) else 0
    if not m:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=bool)
    centre, radius, ok, rms = _kasa(points, label, m, min_points)
    return centre, radius, ok & (rms <= tol)


def _kasa(
    points: np.ndarray, label: np.ndarray, m: int, min_points: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Centres, radii, the solvable mask and the RMS geometric residual of the m clusters."""
    x, y = points[:, 0], points[:, 1]
    n = np.bincount(label, minlength=m).astype(float)
    # centre the coordinates per cluster for a well-conditioned 3 × 3 system
    mx, my = np.bincount(label, x, m) / n, np.bincount(label, y, m) / n
    u, w = x - mx[label], y - my[label]
    z = u * u + w * w

    def s(a: np.ndarray) -> np.ndarray:
        return np.bincount(label, a, m)

    a = np.stack(
        [
            np.stack([s(u * u), s(u * w), s(u)], -1),
            np.stack([s(u * w), s(w * w), s(w)], -1),
            np.stack([s(u), s(w), n], -1),
        ],
        -2,
    )
    b = -np.stack([s(u * z), s(w * z), s(z)], -1)
    det = np.linalg.det(a)
    ok = (n >= min_points) & (np.abs(det) > 1e-12 * np.maximum(n, 1.0) ** 3)
    sol = np.full((m, 3), np.nan)
    if ok.any():
        sol[ok] = np.linalg.solve(a[ok], b[ok][..., None])[..., 0]
    cu, cw = -0.5 * sol[:, 0], -0.5 * sol[:, 1]
    r2 = cu * cu + cw * cw - sol[:, 2]
    with np.errstate(invalid="ignore"):
        radius = np.sqrt(np.where(r2 > 0, r2, np.nan))
    centre = np.stack([cu + mx, cw + my], -1)
    ok &= np.isfinite(radius)
    with np.errstate(invalid="ignore"):
        off = np.hypot(u - cu[label], w - cw[label]) - radius[label]
        rms = np.sqrt(np.bincount(label, off * off, m) / n)
    return centre, radius, ok, rms


def split_pairs(
    points: np.ndarray,
    label: np.ndarray,
    bad: np.ndarray,
    max_radius: float,
    min_points: int = 4,
    tol: float = 0.01,
) -> np.ndarray:
    """Labels (N,) with each cluster of ``bad`` (M,) that is two discs cut in two: the hits of
    cluster c in scan order (``label`` runs of ``points`` (N, 2)) are split at the k that
    minimises the summed squared residual of the two pieces' circles (k = ``min_points`` …
    n − ``min_points``; every ⌈n/32⌉-th first, then every k around the best), and the cut is
    kept where both circles fit within ``tol`` (m, RMS) with radii at most ``max_radius``: the
    later piece takes a new label M, M + 1, …. Only runs of at least 2 ``min_points`` hits
    whose ends lie within 4 ``max_radius`` of each other (two discs' span) are tried."""
    out = np.asarray(label).copy()
    m = int(out.max()) + 1 if len(out) else 0
    for c in np.flatnonzero(bad):
        at = np.flatnonzero(label == c)
        n = len(at)
        if n < 2 * min_points:
            continue
        p = points[at]
        if np.hypot(*(p[-1] - p[0])) > 4 * max_radius:
            continue
        stride = max(1, -(-n // 32))
        ks = np.arange(min_points, n - min_points + 1, stride)
        best = _best_cut(p, ks, min_points, max_radius, tol)
        if best is not None and stride > 1:
            k0 = int(ks[best[0]])
            near = np.arange(max(min_points, k0 - stride), min(n - min_points, k0 + stride) + 1)
            best = _best_cut(p, near, min_points, max_radius, tol)
            ks = near
        if best is not None and best[1]:
            out[at[int(ks[best[0]]) :]] = m
            m += 1
    return out


def _best_cut(
    p: np.ndarray, ks: np.ndarray, min_points: int, max_radius: float, tol: float
) -> tuple[int, bool] | None:
    """Of the cuts ``ks`` of the run ``p`` (n, 2) in two: the index of the one of least summed
    squared residual, and whether both of its pieces fit (None without a solvable cut)."""
    n, c = len(p), len(ks)
    lab = (np.arange(n)[None] >= ks[:, None]).astype(int) + 2 * np.arange(c)[:, None]
    _, radius, ok, rms = _kasa(np.tile(p, (c, 1)), lab.ravel(), 2 * c, min_points)
    count = np.stack([ks, n - ks], 1).ravel()
    with np.errstate(invalid="ignore"):
        sse = (rms * rms * count).reshape(c, 2).sum(axis=1)
    sse = np.where(ok.reshape(c, 2).all(axis=1) & np.isfinite(sse), sse, np.inf)
    i = int(np.argmin(sse))
    if not np.isfinite(sse[i]):
        return None
    fits = (rms.reshape(c, 2)[i] <= tol).all() & (radius.reshape(c, 2)[i] <= max_radius).all()
    return i, bool(fits)


__all__ = ["fit_circles", "split_pairs"]
