"""The figures of a run from its arrays (path length, the shortest disc path) and the plain-text
table they are shown in; :meth:`sidestep.sim.episode.Episode.metrics` gathers them per episode."""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from ..world.obstacles import World

_SHORTEST: weakref.WeakKeyDictionary[World, dict[tuple[float, ...], float]] = (
    weakref.WeakKeyDictionary()
)


def path_length(x: np.ndarray) -> float:
    """Length (m) of the polyline through the positions x[:, :2]."""
    return float(np.sum(np.hypot(*np.diff(x[:, :2], axis=0).T))) if len(x) > 1 else 0.0


def shortest_path_length(world: World, start: np.ndarray, goal: np.ndarray, radius: float) -> float:
    """Length (m) of the shortest collision-free path of a disc of ``radius`` m among the static
    inflated obstacles (:func:`sidestep.planning.shortest_path`); inf when there is none.
    Computed once per (world, start, goal, radius) and cached for as long as the world lives."""
    from ..planning import shortest_path
    from ..world.obstacles import World

    key = (
        *np.round(np.asarray(start, dtype=float)[:2], 9),
        *np.round(np.asarray(goal, dtype=float)[:2], 9),
        round(float(radius), 9),
    )
    cache = _SHORTEST.setdefault(world, {})
    if key not in cache:
        static = world if not world.moving else World(world.static, world.bounds)
        cache[key] = shortest_path(static, key[:2], key[2:4], radius)[1]
    return cache[key]


NUMERIC = (
    "time_to_goal",
    "path_length",
    "min_clearance",
    "control_effort",
    "smoothness",
    "compute_ms_median",
    "compute_ms_p95",
)


def format_table(rows: list[dict[str, Any]], columns: list[str] | None = None) -> str:
    """A plain-text table of dict rows (floats to 3 decimals)."""
    if not rows:
        return "(no rows)"
    cols = columns or list(rows[0])

    def fmt(v: Any) -> str:
        if isinstance(v, (bool, np.bool_)):
            return "yes" if v else "no"
        if isinstance(v, (float, np.floating)):
            return "-" if np.isnan(v) else f"{v:.3f}"
        return str(v)

    cells = [[fmt(r.get(c, "")) for c in cols] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(cols)]
    line = "  ".join(c.ljust(w) for c, w in zip(cols, widths))
    sep = "  ".join("-" * w for w in widths)
    body = ["  ".join(v.ljust(w) for v, w in zip(row, widths)) for row in cells]
    return "\n".join([line, sep, *body])
