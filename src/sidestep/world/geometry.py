"""Planar geometry, one module per idea, gathered here:

- :mod:`.shapes` — :class:`Circle`, :class:`Polygon`, :func:`rectangle`, the polygon checks;
- :mod:`.primitives` — :class:`Geometry`, the shapes (inflated by their margins) flattened into
  arrays of segments and circles for vectorised queries;
- :mod:`.clearance` — signed distances, closest points and clearances (with a compiled twin);
- here — angles (:func:`wrap_angle`).

Ray casting against a :class:`Geometry` is :mod:`.raycast`.
"""

from __future__ import annotations

import math

import numpy as np

from .clearance import (
    _inside_polygons,  # noqa: F401 - planning.paths imports it from here
    _point_segment_sqdist,  # noqa: F401 - planning.paths and raycast import it from here
    clearance,
    closest_points,
    disc_clearance,
    point_segment_distance,
    segment_segment_distance,
)
from .primitives import EMPTY, Geometry
from .shapes import Circle, Polygon, Shape, polygon_problem, rectangle, signed_area

TWO_PI = 2.0 * np.pi
_EPS = 1e-12


def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap angles to (-pi, pi]."""
    if isinstance(a, (float, int)) or (isinstance(a, np.generic) and a.ndim == 0):
        return math.pi - ((math.pi - float(a)) % TWO_PI)
    w = np.pi - np.mod(np.pi - np.asarray(a, dtype=float), TWO_PI)
    return float(w) if np.ndim(w) == 0 else w


__all__ = [
    "EMPTY",
    "TWO_PI",
    "Circle",
    "Geometry",
    "Polygon",
    "Shape",
    "clearance",
    "closest_points",
    "disc_clearance",
    "point_segment_distance",
    "polygon_problem",
    "rectangle",
    "segment_segment_distance",
    "signed_area",
    "wrap_angle",
]
