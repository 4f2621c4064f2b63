"""Circle fits to scan clusters: the algebraic (Kåsa) least-squares circle of every cluster.

    x² + y² + D x + E y + F = 0,   centre c = −(D, E)/2,   radius ρ = √(|c|² − F),

solved for all clusters at once from their summed normal equations, in coordinates centred per
cluster for a well-conditioned 3 × 3 system.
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
    return centre, radius, ok & (rms <= tol)


__all__ = ["fit_circles"]
