"""Shapes: circles and simple polygons (convex or not, stored counter-clockwise), rectangles as
polygons, and the polygon checks a scenario file's obstacles go through."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Circle:
    """A disc of centre ``center`` (m) and radius ``radius`` (m)."""

    center: tuple[float, float]
    radius: float

    def translated(self, dxy: np.ndarray) -> Circle:
        return Circle((self.center[0] + float(dxy[0]), self.center[1] + float(dxy[1])), self.radius)


@dataclass(frozen=True, eq=False)
class Polygon:
    """A simple polygon; ``vertices`` is an (n, 2) array, stored counter-clockwise."""

    vertices: np.ndarray

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices, dtype=float).reshape(-1, 2)
        if len(v) > 1 and np.allclose(v[0], v[-1]):
            v = v[:-1]
        if signed_area(v) < 0:
            v = v[::-1]
        v = np.ascontiguousarray(v)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    def translated(self, dxy: np.ndarray) -> Polygon:
        return Polygon(self.vertices + np.asarray(dxy, dtype=float))

    @property
    def edges(self) -> np.ndarray:
        """(n, 4) array of edges (ax, ay, bx, by)."""
        return np.hstack([self.vertices, np.roll(self.vertices, -1, axis=0)])


Shape = Circle | Polygon


def rectangle(center: Sequence[float], size: Sequence[float], angle: float = 0.0) -> Polygon:
    """A rectangle of ``size`` (width along x, height along y) rotated by ``angle`` rad."""
    w, h = float(size[0]) / 2.0, float(size[1]) / 2.0
    corners = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    c, s = np.cos(angle), np.sin(angle)
    return Polygon(corners @ np.array([[c, s], [-s, c]]) + np.asarray(center, dtype=float))


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area: positive for counter-clockwise vertices."""
    x, y = vertices[:, 0], vertices[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def polygon_problem(vertices: np.ndarray) -> str | None:
    """Why ``vertices`` is not a simple polygon, or None when it is (checked with shapely)."""
    import shapely

    v = np.asarray(vertices, dtype=float)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        return "a polygon needs at least 3 vertices given as [x, y] pairs"
    if not np.all(np.isfinite(v)):
        return "polygon vertices must be finite numbers"
    if not shapely.LinearRing(v).is_simple:
        return "polygon is self-intersecting"
    if abs(signed_area(v)) < 1e-12:
        return "polygon has zero area"
    return None


__all__ = ["Circle", "Polygon", "Shape", "polygon_problem", "rectangle", "signed_area"]
