"""Random disc forests: the discs of a ``random_discs`` entry, drawn by rejection sampling."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..world.geometry import Circle
from ..world.obstacles import Obstacle
from .schema import RandomDiscsSpec


def discs_problem(rd: RandomDiscsSpec) -> tuple[str, str] | None:
    """(key, message) of a ``random_discs`` entry that cannot be placed, or None (the count,
    radii and seed are bounded by the schema)."""
    x0, y0, x1, y1 = rd.region
    if not (x0 < x1 and y0 < y1) or not np.isfinite([x1 - x0, y1 - y0]).all():
        return "region", (
            "must be [xmin, ymin, xmax, ymax] with xmin < xmax and ymin < ymax, "
            f"got {list(rd.region)}"
        )
    return None


def random_discs(
    rd: RandomDiscsSpec, rng: np.random.Generator, keep: list, margin: float
) -> list[Obstacle]:
    """Up to ``rd.count`` discs by rejection sampling from at most ``max(100 * count, 200000)``
    candidates; each candidate (x, y, radius) is kept if it clears every ``keep`` disc and every
    disc kept before it. Candidates are drawn and screened in batches, with the result of drawing
    them one by one."""
    from scipy.spatial import cKDTree

    x0, y0, x1, y1 = rd.region
    lo, hi = sorted(rd.radius)
    low, high = np.array([x0, y0, lo]), np.array([x1, y1, hi])
    kp = np.array([p for p, _ in keep], dtype=float).reshape(-1, 2)
    kr = np.array([rad for _, rad in keep], dtype=float)
    reach = (2 * hi + rd.min_gap) * (1 + 1e-6)  # no two discs farther apart than this conflict
    got = np.empty((0, 3))  # the kept discs: x, y, radius
    budget = max(100 * rd.count, 200_000)
    while len(got) < rd.count and budget > 0:
        n = min(budget, 1024)
        budget -= n
        c = low + (high - low) * rng.random(
            (n, 3)
        )  # what rng.uniform draws, candidate by candidate
        c = c[
            ~(
                np.hypot(c[:, None, 0] - kp[:, 0], c[:, None, 1] - kp[:, 1])
                < c[:, None, 2] + kr + margin + rd.clearance
            ).any(axis=1)
        ]
        if len(got) and len(c):
            i, j = _near(cKDTree(c[:, :2]), cKDTree(got[:, :2]), reach)
            hit = (
                np.hypot(c[i, 0] - got[j, 0], c[i, 1] - got[j, 1])
                < c[i, 2] + got[j, 2] + rd.min_gap
            )
            c = np.delete(c, i[hit], axis=0)
        # the survivors clear the discs kept before; now each other, in order
        clash = np.zeros((len(c), len(c)), dtype=bool)
        if len(c) > 1:
            i, j = _near(cKDTree(c[:, :2]), cKDTree(c[:, :2]), reach)
            i, j = i[j < i], j[j < i]
            clash[i, j] = (
                np.hypot(c[i, 0] - c[j, 0], c[i, 1] - c[j, 1]) < c[i, 2] + c[j, 2] + rd.min_gap
            )
        kept = np.zeros(len(c), dtype=bool)
        room = rd.count - len(got)
        for k in range(len(c)):
            if room == 0:
                break
            if not (clash[k, :k] & kept[:k]).any():
                kept[k] = True
                room -= 1
        got = np.vstack([got, c[kept]])
    return [Obstacle(Circle((float(x), float(y)), float(r)), margin) for x, y, r in got]


def _near(a: Any, b: Any, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (into ``a``, into ``b``) of the points of two KD-trees within ``reach``."""
    pairs = a.sparse_distance_matrix(b, reach, output_type="ndarray")
    return pairs["i"].astype(np.intp), pairs["j"].astype(np.intp)


_random_discs = random_discs  # the name it had

__all__ = ["discs_problem", "random_discs"]
