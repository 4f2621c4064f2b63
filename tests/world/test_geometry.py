from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from sidestep.world.geometry import (
    Circle,
    Geometry,
    Polygon,
    clearance,
    closest_points,
    point_segment_distance,
    polygon_problem,
    rectangle,
    segment_segment_distance,
    wrap_angle,
)
from sidestep.world.raycast import cast_rays, cast_scan


def test_wrap_angle_range():
    a = np.linspace(-10, 10, 1001)
    w = wrap_angle(a)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))
    assert wrap_angle(-np.pi) == pytest.approx(np.pi)


def test_ray_hits_square_face_and_circle_analytically():
    g = Geometry.build([rectangle((0, 0), (2, 2)), Circle((5, 0), 1.0)])
    beams = np.array([-np.pi, -np.pi / 2, 0.0, np.pi / 2])
    r = cast_scan([[-3, 0]], [0.0], beams, 10.0, g)[0]
    assert r[2] == pytest.approx(2.0)  # to the square's face at x = -1
    assert r[0] == pytest.approx(10.0) and r[1] == pytest.approx(10.0)
    r = cast_scan([[3, 0]], [0.0], np.array([0.0, np.pi]), 10.0, g)[0]
    assert r == pytest.approx([1.0, 2.0])  # circle at x = 4, square at x = 1
    # a tangent-ish ray at height 0.6 meets the circle at x = 5 - sqrt(1 - 0.36)
    r = cast_scan([[3, 0.6]], [0.0], np.array([0.0]), 10.0, g)[0]
    assert r[0] == pytest.approx(2.0 - 0.8)


def test_inflated_polygon_is_rounded_exactly():
    g = Geometry.build([rectangle((0, 0), (2, 2))], margins=[0.5])
    r = cast_scan([[-3, 0], [-3, 1.4]], [0.0, 0.0], np.array([0.0]), 10.0, g)[:, 0]
    # face offset by 0.5; at y = 1.4 the ray meets the corner arc of centre (-1, 1), radius 0.5
    assert r[0] == pytest.approx(1.5)
    assert r[1] == pytest.approx(2.0 - np.sqrt(0.25 - 0.16))
    assert clearance([[-3, 0]], g)[0] == pytest.approx(1.5)


def test_inside_gives_zero_range_and_negative_clearance():
    g = Geometry.build([rectangle((0, 0), (2, 2)), Circle((5, 0), 1.0)])
    # inside a disc every beam reads 0; inside a polygon the beams meet its boundary
    assert np.all(cast_scan([[5, 0]], [0.0], np.linspace(-3, 3, 7), 5.0, g) == 0.0)
    assert cast_scan([[0, 0]], [0.0], np.array([0.0]), 5.0, g)[0, 0] == pytest.approx(1.0)
    c = clearance([[0, 0], [0.5, 0], [5, 0]], g)
    assert c == pytest.approx([-1.0, -0.5, -1.0])


def test_own_body_is_not_seen():
    g = Geometry.build([Circle((0, 0), 0.2), Circle((2, 0), 0.2)], 0.0, circle_agent=[0, 1])
    r = cast_scan([[0, 0]], [0.0], np.array([0.0, np.pi]), 5.0, g, agent_ids=np.array([0]))[0]
    assert r == pytest.approx([1.8, 5.0])


def test_max_range_and_misses():
    g = Geometry.build([Circle((20, 0), 1.0)])
    r = cast_scan([[0, 0]], [0.0], np.array([0.0, 1.0]), 5.0, g)[0]
    assert np.all(r == 5.0)


def test_polygon_validation():
    assert polygon_problem(np.array([[0, 0], [1, 0], [1, 1], [0, 1]])) is None
    assert "self-intersecting" in polygon_problem(np.array([[0, 0], [1, 1], [1, 0], [0, 1]]))
    assert polygon_problem(np.array([[0, 0], [1, 0]])) is not None


# ------------------------------------------------------------------ property tests vs shapely
@st.composite
def star_polygon(draw):
    """A random simple (star-shaped, often non-convex) polygon around a random centre."""
    n = draw(st.integers(3, 9))
    cx = draw(st.floats(-3, 3))
    cy = draw(st.floats(-3, 3))
    angles = np.sort(
        np.array(draw(st.lists(st.floats(0, 2 * np.pi), min_size=n, max_size=n, unique=True)))
    )
    if np.min(np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]]))) < 0.05:
        angles = np.linspace(0, 2 * np.pi, n, endpoint=False)
    radii = np.array(draw(st.lists(st.floats(0.3, 2.0), min_size=n, max_size=n)))
    return np.stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)], axis=1)


@settings(max_examples=60, deadline=None)
@given(poly=star_polygon(), ox=st.floats(-8, 8), oy=st.floats(-8, 8), heading=st.floats(-4, 4))
def test_scan_matches_shapely_on_random_polygons(poly, ox, oy, heading):
    shp = shapely.Polygon(poly)
    # a valid polygon and a sensor outside it (not on its boundary)
    assume(shp.is_valid)
    assume(not shp.contains(shapely.Point(ox, oy)) and shp.distance(shapely.Point(ox, oy)) >= 1e-6)
    g = Geometry.build([Polygon(poly)])
    beams = np.linspace(-np.pi, np.pi, 36, endpoint=False)
    r = cast_scan([[ox, oy]], [heading], beams, 20.0, g)[0]
    for b, rb in zip(beams, r):
        a = heading + b
        # a ray grazing a vertex is a tie that either answer may take: skip it
        rel = poly - [ox, oy]
        along = rel @ [np.cos(a), np.sin(a)]
        across = np.abs(rel @ [-np.sin(a), np.cos(a)])
        if np.any((across < 1e-7) & (along > 0)):
            continue
        ray = shapely.LineString([(ox, oy), (ox + 20 * np.cos(a), oy + 20 * np.sin(a))])
        inter = ray.intersection(shp.boundary)
        expected = 20.0 if inter.is_empty else shapely.Point(ox, oy).distance(inter)
        assert rb == pytest.approx(expected, abs=1e-7)


@settings(max_examples=40, deadline=None)
@given(poly=star_polygon(), margin=st.floats(0.0, 0.5), px=st.floats(-6, 6), py=st.floats(-6, 6))
def test_clearance_matches_shapely_buffer(poly, margin, px, py):
    shp = shapely.Polygon(poly)
    assume(shp.is_valid)
    g = Geometry.build([Polygon(poly)], margins=[margin])
    c = clearance([[px, py]], g)[0]
    p = shapely.Point(px, py)
    if shp.contains(p):
        assert c < 0
        assert c == pytest.approx(-shp.exterior.distance(p) - margin, abs=1e-9)
    else:
        assert c == pytest.approx(shp.distance(p) - margin, abs=1e-9)
    d, cp = closest_points([[px, py]], g)
    assert d[0, 0] == pytest.approx(c, abs=1e-9)
    if margin == 0 and not shp.contains(p):
        assert shp.boundary.distance(shapely.Point(cp[0, 0])) < 1e-9


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000))
def test_fast_scan_equals_brute_force(seed):
    rng = np.random.default_rng(seed)
    shapes = [Circle(tuple(rng.uniform(-5, 5, 2)), float(rng.uniform(0.1, 0.8))) for _ in range(8)]
    shapes += [
        rectangle(rng.uniform(-5, 5, 2), rng.uniform(0.2, 2, 2), float(rng.uniform(0, 3)))
        for _ in range(5)
    ]
    g = Geometry.build(shapes, margins=rng.uniform(0, 0.3, len(shapes)))
    origins = rng.uniform(-6, 6, (4, 2))
    headings = rng.uniform(-np.pi, np.pi, 4)
    beams = np.linspace(-2.0, 2.0, 45)
    fast = cast_scan(origins, headings, beams, 6.0, g)
    for i in range(4):
        ref = cast_rays(np.repeat(origins[i][None], len(beams), 0), headings[i] + beams, 6.0, g)
        assert fast[i] == pytest.approx(ref, abs=1e-9)


def test_inflated_ray_distance_matches_shapely_buffer():
    poly = np.array([[0, 0], [2, 0], [2, 2], [1, 0.8], [0, 2]])  # non-convex
    g = Geometry.build([Polygon(poly)], margins=[0.3])
    buf = shapely.Polygon(poly).buffer(0.3, quad_segs=256)
    o = np.array([1.0, -2.0])
    beams = np.linspace(0.3, 2.8, 30)
    r = cast_scan([o], [0.0], beams, 10.0, g)[0]
    for b, rb in zip(beams, r):
        ray = shapely.LineString([o, o + 10 * np.array([np.cos(b), np.sin(b)])])
        inter = ray.intersection(buf.boundary)
        exp = 10.0 if inter.is_empty else shapely.Point(o).distance(inter)
        assert rb == pytest.approx(exp, abs=2e-5)


coord = st.floats(-3, 3, allow_nan=False)


def _shapely_segment(a, b):
    # shapely has no distance for a segment of (near-)zero length: take its point
    return shapely.Point(a) if np.hypot(*(b - a)) < 1e-12 else shapely.LineString([a, b])


@settings(max_examples=200, deadline=None)
@given(
    pts=st.lists(coord, min_size=8, max_size=8),
    degenerate=st.sampled_from(["none", "first", "second"]),
)
def test_segment_segment_distance_matches_shapely(pts, degenerate):
    p, q, a, b = np.array(pts).reshape(4, 2)
    if degenerate == "first":
        q = p.copy()
    elif degenerate == "second":
        b = a.copy()
    expected = _shapely_segment(p, q).distance(_shapely_segment(a, b))
    got = segment_segment_distance(p, q, np.r_[a, b])
    assert got == pytest.approx(expected, abs=1e-9)
    # symmetric, and broadcast over a batch as it is over one pair
    assert segment_segment_distance(a, b, np.r_[p, q]) == pytest.approx(expected, abs=1e-9)
    batch = segment_segment_distance(
        np.stack([p, a]), np.stack([q, b]), np.stack([np.r_[a, b], np.r_[p, q]])
    )
    assert batch == pytest.approx([expected, expected], abs=1e-9)
    assert point_segment_distance(p, np.r_[a, b]) == pytest.approx(
        shapely.Point(p).distance(_shapely_segment(a, b)), abs=1e-9
    )
