"""Exact, vectorised ray casting against a :class:`~sidestep.world.geometry.Geometry` of segments and
circles (the boundaries of the obstacles, inflated or not): nothing is sampled along a ray.

:func:`cast_scan` follows the angular-interval idea of fast lidar simulators: each primitive
subtends an interval of bearings seen from the sensor; only the beams inside it are intersected
exactly, vectorised over sensors x primitives, then over the candidate (sensor, primitive, beam)
triples, with no Python loop over beams or segments. The same method compiled
(:mod:`sidestep.world._raycast_jit`, numba) runs where numba is installed, with the same answers.
"""

from __future__ import annotations

import numpy as np

from ..core import kernels
from .geometry import _EPS, TWO_PI, Geometry, _point_segment_sqdist, wrap_angle

# below this many (sensor, beam, primitive) triples a dense broadcast beats the interval search
_DENSE_LIMIT = 4096


# ------------------------------------------------------------------------------ ray primitives
def ray_segment_distance(
    ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, seg: np.ndarray
) -> np.ndarray:
    """Distance along unit rays o + t·d to segments (elementwise); inf where they miss.

    Solves o + t·d = a + s·(b − a): t = (w × e)/(d × e), s = (w × d)/(d × e), w = a − o; the
    sign of d × e is folded into the numerators so that no division is needed for the tests.
    """
    ax, ay = seg[..., 0], seg[..., 1]
    ex, ey = seg[..., 2] - ax, seg[..., 3] - ay
    wx, wy = ax - ox, ay - oy
    denom = dx * ey - dy * ex
    sgn = np.where(denom < 0, -1.0, 1.0)
    ad = denom * sgn
    nt = (wx * ey - wy * ex) * sgn
    ns = (wx * dy - wy * dx) * sgn
    ok = (ad > _EPS) & (nt >= 0.0) & (ns >= 0.0) & (ns <= ad)
    return np.where(ok, nt / np.where(ok, ad, 1.0), np.inf)


def ray_circle_distance(
    ox: np.ndarray, oy: np.ndarray, dx: np.ndarray, dy: np.ndarray, circ: np.ndarray
) -> np.ndarray:
    """Distance along unit rays to the first crossing of circles; 0 from inside, inf on a miss."""
    fx, fy = ox - circ[..., 0], oy - circ[..., 1]
    b = fx * dx + fy * dy
    c = fx * fx + fy * fy - circ[..., 2] ** 2
    disc = b * b - c
    with np.errstate(invalid="ignore"):
        t = -b - np.sqrt(disc)
    hit = (disc >= 0.0) & (t >= 0.0)
    return np.where(c <= 0.0, 0.0, np.where(hit, t, np.inf))


def cast_rays(
    origins: np.ndarray,
    angles: np.ndarray,
    max_range: float,
    geom: Geometry,
    ray_agent: np.ndarray | None = None,
) -> np.ndarray:
    """Every ray against every primitive (an R x (M + C) broadcast).

    ``origins`` (R, 2), world-frame ``angles`` (R,); ``ray_agent`` (R,) skips each ray's own
    agent disc. Returns distances clipped to ``max_range``. Exact, and the fastest way for
    small problems; :func:`cast_scan` scales to large scans and worlds.
    """
    o = np.atleast_2d(np.asarray(origins, dtype=float))
    a = np.asarray(angles, dtype=float)
    o = np.broadcast_to(o, (len(a), 2))
    ox, oy = o[:, 0:1], o[:, 1:2]
    dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
    best = np.full(len(a), float(max_range))
    if len(geom.ray_segments):
        best = np.minimum(
            best, ray_segment_distance(ox, oy, dx, dy, geom.ray_segments[None]).min(1)
        )
    if len(geom.ray_circles):
        t = ray_circle_distance(ox, oy, dx, dy, geom.ray_circles[None])
        if ray_agent is not None:
            owner = geom.ray_circle_agent[None, :]
            t = np.where((owner >= 0) & (owner == np.asarray(ray_agent)[:, None]), np.inf, t)
        best = np.minimum(best, t.min(1))
    return best


def _cast_dense(
    o: np.ndarray,
    hd: np.ndarray,
    beams: np.ndarray,
    max_range: float,
    geom: Geometry,
    agent_ids: np.ndarray | None,
) -> np.ndarray:
    """Small scans: every beam against every primitive within reach of some sensor."""
    A, B = len(o), len(beams)
    out = np.full((A * B,), float(max_range))
    lo, hi = o.min(axis=0) - max_range, o.max(axis=0) + max_range
    c = geom.ray_circles
    if len(c):
        near = (
            (c[:, 0] + c[:, 2] >= lo[0])
            & (c[:, 0] - c[:, 2] <= hi[0])
            & (c[:, 1] + c[:, 2] >= lo[1])
            & (c[:, 1] - c[:, 2] <= hi[1])
        )
        c = c[near]
        c_agent = geom.ray_circle_agent[near]
    sg = geom.ray_segments
    if len(sg):
        sg = sg[
            (np.maximum(sg[:, 0], sg[:, 2]) >= lo[0])
            & (np.minimum(sg[:, 0], sg[:, 2]) <= hi[0])
            & (np.maximum(sg[:, 1], sg[:, 3]) >= lo[1])
            & (np.minimum(sg[:, 1], sg[:, 3]) <= hi[1])
        ]
    if not len(c) and not len(sg):
        return out.reshape(A, B)
    ang = (hd[:, None] + beams[None, :]).ravel()
    ox, oy = np.repeat(o[:, 0], B)[:, None], np.repeat(o[:, 1], B)[:, None]
    dx, dy = np.cos(ang)[:, None], np.sin(ang)[:, None]
    if len(sg):
        out = np.minimum(out, ray_segment_distance(ox, oy, dx, dy, sg[None]).min(axis=1))
    if len(c):
        t = ray_circle_distance(ox, oy, dx, dy, c[None])
        if agent_ids is not None and np.any(c_agent >= 0):
            ray_agent = np.repeat(np.asarray(agent_ids), B)
            t = np.where(
                (c_agent[None, :] >= 0) & (c_agent[None, :] == ray_agent[:, None]), np.inf, t
            )
        out = np.minimum(out, t.min(axis=1))
    return out.reshape(A, B)


def _near_pairs(
    o: np.ndarray, centres: np.ndarray, extent: np.ndarray, reach: float, index: object
) -> tuple[np.ndarray, np.ndarray]:
    """(sensor, primitive) pairs whose bounding disc (centre, extent) comes within ``reach``:
    a dense test, or a k-d tree query in large worlds."""
    if index is None:
        d2 = (centres[None, :, 0] - o[:, 0:1]) ** 2 + (centres[None, :, 1] - o[:, 1:2]) ** 2
        near, prim = np.nonzero(d2 <= (reach + extent[None, :]) ** 2)
        return near, prim
    lists = index.query_ball_point(o, reach + float(extent.max()))  # type: ignore[attr-defined]
    ai = np.repeat(np.arange(len(o)), [len(x) for x in lists])
    pi = (
        np.concatenate([np.asarray(x, dtype=np.int64) for x in lists])
        if len(ai)
        else np.zeros(0, np.int64)
    )
    return ai, pi


def _circle_spans(
    o: np.ndarray,
    hd: np.ndarray,
    max_range: float,
    geom: Geometry,
    agent_ids: np.ndarray | None,
    inside_rows: np.ndarray,
    pad: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The robot-frame bearing span [lo, lo + width] each circle within reach covers from each
    sensor: (lo, width, sensor, circle). A sensor inside a circle (not its own body) is marked
    in ``inside_rows``: all its beams read 0."""
    c = geom.ray_circles
    ai, ci = _near_pairs(o, c[:, :2], c[:, 2], max_range, geom.circle_index)
    vx, vy = c[ci, 0] - o[ai, 0], c[ci, 1] - o[ai, 1]
    dist = np.hypot(vx, vy)
    r = c[ci, 2]
    keep = dist - r <= max_range
    if agent_ids is not None:
        owner = geom.ray_circle_agent[ci]
        keep &= (owner < 0) | (owner != np.asarray(agent_ids)[ai])
    inside = keep & (dist <= r)
    if inside.any():
        inside_rows[ai[inside]] = True
        keep &= ~inside
    ai, ci, vx, vy, dist, r = ai[keep], ci[keep], vx[keep], vy[keep], dist[keep], r[keep]
    phi = np.arctan2(vy, vx) - hd[ai]
    alpha = np.arcsin(np.clip(r / dist, 0.0, 1.0))
    return phi - alpha - pad, 2 * alpha + 2 * pad, ai, ci


def _segment_spans(
    o: np.ndarray,
    hd: np.ndarray,
    max_range: float,
    geom: Geometry,
    pad: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The robot-frame bearing span [lo, lo + width] each segment within reach covers from
    each sensor: (lo, width, sensor, segment)."""
    s = geom.ray_segments
    mid, half = geom.segment_spans
    ai, si = _near_pairs(o, mid, half, max_range, geom.segment_index)
    near = _point_segment_sqdist(o[ai, 0], o[ai, 1], s[si]) <= max_range**2
    ai, si = ai[near], si[near]
    ax, ay = s[si, 0] - o[ai, 0], s[si, 1] - o[ai, 1]
    bx, by = s[si, 2] - o[ai, 0], s[si, 3] - o[ai, 1]
    pa, pb = np.arctan2(ay, ax) - hd[ai], np.arctan2(by, bx) - hd[ai]
    delta = wrap_angle(pb - pa)
    width = np.abs(delta) + 2 * pad
    # a segment through the sensor (or all but: the side it passes is lost in rounding, or an
    # end on it) may be hit at 0 by beams on either side: every beam is cast against it
    through = (ax * bx + ay * by <= 0) & (
        np.abs(ax * by - ay * bx) <= 1e-12 * np.sqrt((ax * ax + ay * ay) * (bx * bx + by * by))
    )
    width[through] = TWO_PI
    return np.where(delta >= 0, pa, pb) - pad, width, ai, si


def _cast_spans(
    out: np.ndarray,
    o: np.ndarray,
    hd: np.ndarray,
    beams: np.ndarray,
    geom: Geometry,
    lo: np.ndarray,
    width: np.ndarray,
    agent: np.ndarray,
    kind: np.ndarray,
    prim: np.ndarray,
) -> None:
    """Cast exactly the beams that fall in each span (bisection in the sorted beams, unrolled
    once round the circle) against its primitive (``kind`` 1: a circle, 0: a segment), keeping
    the nearest hit per beam in ``out`` (A·B,)."""
    B = len(beams)
    a0 = beams[0]
    ext = np.concatenate([beams, beams + TWO_PI])
    lo = a0 + np.mod(lo - a0, TWO_PI)
    i0 = np.searchsorted(ext, lo, side="left")
    i1 = np.searchsorted(ext, lo + width, side="right")
    counts = np.maximum(i1 - i0, 0)
    total = int(counts.sum())
    if not total:
        return
    starts = np.cumsum(counts) - counts
    rep = np.repeat(np.arange(len(counts)), counts)
    beam = (i0[rep] + np.arange(total) - starts[rep]) % B
    ag = agent[rep]
    ang = hd[ag] + beams[beam]
    dx, dy = np.cos(ang), np.sin(ang)
    ox, oy = o[ag, 0], o[ag, 1]
    kd, pr = kind[rep], prim[rep]
    t = np.full(total, np.inf)
    is_c = kd == 1
    if is_c.any():
        t[is_c] = ray_circle_distance(
            ox[is_c], oy[is_c], dx[is_c], dy[is_c], geom.ray_circles[pr[is_c]]
        )
    is_s = ~is_c
    if is_s.any():
        t[is_s] = ray_segment_distance(
            ox[is_s], oy[is_s], dx[is_s], dy[is_s], geom.ray_segments[pr[is_s]]
        )
    np.minimum.at(out, ag * B + beam, t)


def cast_scan(
    origins: np.ndarray,
    headings: np.ndarray,
    beam_angles: np.ndarray,
    max_range: float,
    geom: Geometry,
    agent_ids: np.ndarray | None = None,
    backend: str | None = None,
) -> np.ndarray:
    """Exact ranges of a scan taken from each of A poses: (A, B) array clipped to ``max_range``.

    ``beam_angles`` (B,) are robot-frame bearings of any spacing and order (the ranges come
    back in the order given). ``agent_ids`` (A,) tells which agent each sensor belongs to, so
    circles with the same ``ray_circle_agent`` (its own body) are skipped. ``backend``:
    ``"numba"`` (the compiled kernel of :mod:`sidestep.world._raycast_jit`, the ``fast`` extra),
    ``"numpy"``, or ``"auto"`` (numba where it imports, numpy otherwise); None reads the
    ``SIDESTEP_KERNELS`` environment variable (:mod:`sidestep.core.kernels`; default ``auto``).
    Both give the same ranges.
    """
    o = np.atleast_2d(np.asarray(origins, dtype=float))
    hd = np.atleast_1d(np.asarray(headings, dtype=float))
    plan = _beam_plan(beam_angles)
    A, B = len(o), len(plan.beams)
    if len(hd) != A or (agent_ids is not None and len(agent_ids) != A):
        n_ids = "" if agent_ids is None else f", {len(agent_ids)} agent ids"
        raise ValueError(f"cast_scan: {A} origins, {len(hd)} headings{n_ids}: one each per sensor")
    if B == 0 or A == 0:
        return np.full((A, B), float(max_range))
    compiled = kernels.compiled("sidestep.world._raycast_jit", backend)
    if compiled is not None:
        if plan.table is None:
            plan.table = compiled.beam_table(plan.beams)
        out = compiled.cast_scan_compiled(
            o,
            hd,
            plan.table,
            max_range,
            geom.ray_segments,
            geom.ray_circles,
            geom.ray_circle_agent,
            agent_ids,
        )
    else:
        out = _cast_numpy(o, hd, plan.beams, max_range, geom, agent_ids)
    return out if plan.inverse is None else out[:, plan.inverse]


class _BeamPlan:
    """A beam set as the casters take it: ascending and spanning less than 2π (each bearing
    reduced into [b₀, b₀ + 2π) and sorted when they are not so), the permutation that restores
    the order given (None: already so), and the compiled caster's table of it (made once)."""

    __slots__ = ("beams", "inverse", "table")

    def __init__(self, beams: np.ndarray) -> None:
        self.inverse: np.ndarray | None = None
        self.table: tuple[np.ndarray, ...] | None = None
        if len(beams) > 1 and not (np.all(np.diff(beams) >= 0) and beams[-1] - beams[0] < TWO_PI):
            if beams.max() - beams.min() >= TWO_PI:
                beams = beams[0] + np.mod(beams - beams[0], TWO_PI)
            order = np.argsort(beams, kind="stable")
            beams, self.inverse = beams[order], np.argsort(order)
        self.beams = np.array(beams, dtype=float)


# the plans of the beam arrays seen lately, by identity, each checked against a copy of the
# values it was made from (an array changed in place gets a new plan)
_PLANS: dict[int, tuple[np.ndarray, bytes, _BeamPlan]] = {}
_PLANS_KEPT = 32


def _beam_plan(beam_angles: np.ndarray) -> _BeamPlan:
    if not (
        isinstance(beam_angles, np.ndarray)
        and beam_angles.dtype == np.float64
        and beam_angles.ndim == 1
    ):
        return _BeamPlan(np.asarray(beam_angles, dtype=float).reshape(-1))
    raw = beam_angles.tobytes()
    hit = _PLANS.get(id(beam_angles))
    if hit is not None and hit[0] is beam_angles and hit[1] == raw:
        return hit[2]
    plan = _BeamPlan(beam_angles)
    if len(_PLANS) >= _PLANS_KEPT:
        del _PLANS[next(iter(_PLANS))]
    _PLANS[id(beam_angles)] = (beam_angles, raw, plan)  # holding the array keeps its id unique
    return plan


def _cast_numpy(
    o: np.ndarray,
    hd: np.ndarray,
    beams: np.ndarray,
    max_range: float,
    geom: Geometry,
    agent_ids: np.ndarray | None,
) -> np.ndarray:
    """The numpy caster: a dense broadcast for small scans, the interval search otherwise."""
    A, B = len(o), len(beams)
    out: np.ndarray = np.full(A * B, float(max_range))
    n_prim = len(geom.ray_segments) + len(geom.ray_circles)
    if A * B * n_prim <= _DENSE_LIMIT:
        return _cast_dense(o, hd, beams, max_range, geom, agent_ids)
    pad = 1e-9
    spans = []  # (lo, width, sensor, primitive, kind) of every primitive a sensor may see
    inside_rows = np.zeros(A, dtype=bool)
    if len(geom.ray_circles):
        lo, width, ai, ci = _circle_spans(o, hd, max_range, geom, agent_ids, inside_rows, pad)
        spans.append((lo, width, ai, ci, np.ones(len(ai), dtype=np.int8)))
    if len(geom.ray_segments):
        lo, width, ai, si = _segment_spans(o, hd, max_range, geom, pad)
        spans.append((lo, width, ai, si, np.zeros(len(ai), dtype=np.int8)))
    if spans:
        lo, width, agent, prim, kind = (np.concatenate(x) for x in zip(*spans))
        _cast_spans(out, o, hd, beams, geom, lo, width, agent, kind, prim)
    out = out.reshape(A, B)
    if inside_rows.any():
        out[inside_rows] = 0.0
    return out


# ------------------------------------------------------------------------------ closest points


__all__ = ["cast_rays", "cast_scan", "ray_circle_distance", "ray_segment_distance"]
