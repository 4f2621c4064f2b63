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
    min_radius: float = 0.0,
) -> np.ndarray:
    """Labels (N,) with each cluster of ``bad`` (M,) that is two discs cut in two: the hits of
    cluster c in scan order (``label`` runs of ``points`` (N, 2)) are split at the k that
    minimises the summed squared residual of the two pieces' circles (k = ``min_points`` …
    n − ``min_points``; every ⌈n/16⌉-th first, then every k around the best), and the cut is
    kept where both circles fit within ``tol`` (m, RMS) with radii between ``min_radius`` and
    ``max_radius`` (cylinders of a known size, not the corners of a block's outline): the
    later piece takes a new label M, M + 1, …. Only runs of at least 2 ``min_points`` hits
    whose ends lie within 4 ``max_radius`` of each other (two discs' span) are tried, all of
    them in one batch of fits per stage."""
    label = np.asarray(label)
    out = label.copy()
    m = int(out.max()) + 1 if len(out) else 0
    count = np.bincount(label, minlength=m) if m else np.zeros(0, dtype=int)
    order = np.argsort(label, kind="stable")
    start = np.concatenate([[0], np.cumsum(count)[:-1]]) if m else count
    runs = []
    for c in np.flatnonzero(bad):
        n = int(count[c])
        at = order[start[c] : start[c] + n]
        if n >= 2 * min_points and np.hypot(*(points[at[-1]] - points[at[0]])) <= 4 * max_radius:
            runs.append(at)
    if not runs:
        return out
    stride = [max(1, -(-len(at) // 16)) for at in runs]
    ks = [np.arange(min_points, len(at) - min_points + 1, s) for at, s in zip(runs, stride)]
    best = _best_cuts(points, runs, ks, min_points, (min_radius, max_radius), tol)
    again = [i for i, (k, _) in enumerate(best) if k is not None and stride[i] > 1]
    if again:
        near = []
        for i in again:
            k0, s, n = best[i][0], stride[i], len(runs[i])
            assert k0 is not None
            near.append(np.arange(max(min_points, k0 - s), min(n - min_points, k0 + s) + 1))
        for i, cut in zip(
            again,
            _best_cuts(
                points, [runs[i] for i in again], near, min_points, (min_radius, max_radius), tol
            ),
        ):
            best[i] = cut
    for at, (k, fits) in zip(runs, best):
        if k is not None and fits:
            out[at[k:]] = m
            m += 1
    return out


def _best_cuts(
    points: np.ndarray,
    runs: list[np.ndarray],
    ks: list[np.ndarray],
    min_points: int,
    radii: tuple[float, float],
    tol: float,
) -> list[tuple[int | None, bool]]:
    """For each run (hit indices in scan order) and its candidate cuts: the cut of least summed
    squared residual of the two pieces' circles among those whose radii lie in ``radii`` (lo,
    hi), and whether both fit within ``tol`` (None: no such cut), every candidate of every run
    fitted in one call."""
    idx, lab, counts, first = [], [], [], 0
    for at, k in zip(runs, ks):
        n, c = len(at), len(k)
        idx.append(np.tile(at, c))
        piece = (np.arange(n)[None] >= k[:, None]).astype(int)
        lab.append((piece + 2 * (first + np.arange(c))[:, None]).ravel())
        counts.append(np.stack([k, n - k], 1))
        first += c
    _, radius, ok, rms = _kasa(
        points[np.concatenate(idx)], np.concatenate(lab), 2 * first, min_points
    )
    count = np.concatenate(counts).ravel()
    with np.errstate(invalid="ignore"):
        sse = (rms * rms * count).reshape(first, 2).sum(axis=1)
    with np.errstate(invalid="ignore"):
        sized = (radius >= radii[0]) & (radius <= radii[1])
    sse = np.where((ok & sized).reshape(first, 2).all(axis=1) & np.isfinite(sse), sse, np.inf)
    fits = np.asarray(rms <= tol).reshape(first, 2).min(axis=1)
    out: list[tuple[int | None, bool]] = []
    first = 0
    for k in ks:
        part = sse[first : first + len(k)]
        i = int(np.argmin(part)) if len(k) else 0
        if len(k) and np.isfinite(part[i]):
            out.append((int(k[i]), bool(fits[first + i])))
        else:
            out.append((None, False))
        first += len(k)
    return out


__all__ = ["fit_circles", "split_pairs"]
