"""The whole-step screen of the swept collision check (:mod:`.collision`): which pairs of a
step's swept discs might meet and so need the bisection in time.

Disc against world: every obstacle edge and circle is a primitive (a circle: a degenerate
segment with a radius), and the robot's chord over the step, taken relative to the primitive's
own displacement, is tested against it with a reach of r + ρ plus the most the exact paths can
stray from their chords (the arc's deviation v·|ω|·dt²/8, a waypoint loop's s·dt/2; unbounded
for an obstacle that jumps near the step, which is never cleared here). Disc against disc: the
chord of one agent relative to the other's, against the other's start, with both arcs'
deviations. Each test is cheap first (the distance from the chord's midpoint less half its
length), exact (segment-segment) for the pairs it keeps.
"""

from __future__ import annotations

import numpy as np

from ..world.geometry import Geometry, point_segment_distance, segment_segment_distance


def flatten(geom: Geometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every edge and circle as a segment (K, 4) (a circle: its centre twice) with a radius
    (K,) and an owner (K,)."""
    c = geom.circles
    seg = np.vstack([geom.segments, np.column_stack([c[:, :2], c[:, :2]])])
    rho = np.concatenate([np.zeros(len(geom.segments)), c[:, 2]])
    owner = np.concatenate([geom.seg_owner, geom.circle_owner]).astype(np.int64)
    return seg, rho, owner


def screen(
    a: np.ndarray, b: np.ndarray, seg: np.ndarray, reach: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (row, column) of the chords [a, b] that come closer than ``reach`` to
    ``seg`` (all broadcast to the shape of ``reach``): a cheap test from the chord's
    midpoint first (dist(mid) − half its length), the exact distance for those it keeps."""
    mid, half = 0.5 * (a + b), 0.5 * np.hypot(*np.moveaxis(b - a, -1, 0))
    ai, pj = np.nonzero(point_segment_distance(mid, seg) - half < reach)
    if not len(ai):
        return ai, pj
    shape = reach.shape
    a_, b_ = np.broadcast_to(a, shape + (2,))[ai, pj], np.broadcast_to(b, shape + (2,))[ai, pj]
    s_ = np.broadcast_to(seg, shape + (4,))[ai, pj]
    keep = segment_segment_distance(a_, b_, s_) < reach[ai, pj]
    return ai[keep], pj[keep]


def obstacle_pairs(
    ia: np.ndarray,
    p0: np.ndarray,
    p1: np.ndarray,
    acc: np.ndarray,
    radius: np.ndarray,
    prims: tuple[np.ndarray, np.ndarray, np.ndarray],
    shift: np.ndarray | None,
    dt: float,
    obstacles: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
) -> list[dict[str, np.ndarray]]:
    """The (agent, obstacle primitive) pairs the whole-step screen cannot clear, for the agents
    ``ia`` moving from ``p0`` to ``p1`` (arc accelerations ``acc``, radii ``radius``).
    ``prims``: the primitives at the start of the step (:func:`flatten`); ``shift``: each one's
    displacement over the step (None: nothing moves); ``obstacles``: per obstacle its kind
    (0 static, 1 constant velocity, 2 waypoint loop), loop speed, jump τ (inf: none) and whether
    it is left unscreened (a jump near the step)."""
    seg, rho, owner = prims
    kind, speed, jump_at, unscreened = obstacles
    if not len(seg):
        return []
    b = p1[ia, None, :]
    if shift is not None:  # each primitive's displacement over the step
        b = b - shift[None, :, :]
    dev = acc[ia, None] * dt**2 / 8 + speed[owner][None, :] * dt / 2
    dev = np.where(unscreened[owner][None, :], np.inf, dev)
    contact = radius[ia, None] + rho[None, :]
    ai, pj = screen(p0[ia, None, :], b, seg[None, :, :], contact + dev)
    if not len(ai):
        return []
    o = owner[pj]
    return [
        {
            "agent": ia[ai],
            "seg": seg[pj],
            "contact": contact[ai, pj],
            "kind": kind[o],
            "other": o,
            "acc": acc[ia[ai]],
            "speed": speed[o],
            "jump": jump_at[o],
        }
    ]


def agent_pairs(
    ia: np.ndarray,
    p0: np.ndarray,
    p1: np.ndarray,
    acc: np.ndarray,
    radius: np.ndarray,
    dt: float,
) -> list[dict[str, np.ndarray]]:
    """The (agent, other agent) pairs the whole-step screen cannot clear (relative motion)."""
    b = p1[ia, None, :] - (p1 - p0)[None, :, :]
    pts = np.hstack([p0, p0])
    contact = radius[ia, None] + radius[None, :]
    reach = contact + (acc[ia, None] + acc[None, :]) * dt**2 / 8
    reach[np.arange(len(ia)), ia] = -np.inf  # not against itself
    ai, k = screen(p0[ia, None, :], b, pts[None, :, :], reach)
    if not len(ai):
        return []
    return [
        {
            "agent": ia[ai],
            "seg": pts[k],
            "contact": contact[ai, k],
            "kind": np.full(len(k), 3),
            "other": k,
            "acc": acc[ia[ai]] + acc[k],
            "speed": np.zeros(len(k)),
            "jump": np.full(len(k), np.inf),
        }
    ]


__all__ = ["agent_pairs", "flatten", "obstacle_pairs", "screen"]
