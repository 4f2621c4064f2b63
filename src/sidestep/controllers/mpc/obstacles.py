"""The obstacles of the potential-field MPC: discs at obstacle points (the known circles, the
closest points of a proximity sensor, or every range return) and the known polygons, closest
first, laid into the problem's fixed number of slots (unused slots far away)."""

from __future__ import annotations

import numpy as np

from ...core import kernels
from ...world.geometry import Circle
from ..base import Observation


def _segment_distance(q: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Distance from point q to every segment e (K, 4)."""
    a, b = e[:, :2], e[:, 2:]
    ab = b - a
    t = np.clip(
        np.einsum("ij,ij->i", q - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-12), 0, 1
    )
    return np.linalg.norm(q - a - t[:, None] * ab, axis=1)


def disc_obstacles(
    obs: Observation, source: str, disc_radius: float, max_obstacles: int
) -> tuple[np.ndarray, np.ndarray]:
    """Disc obstacles from ``source`` ("map", "proximity" or "scan"): centres q_j (J, 2, world
    frame) and radii (m), closest first, at most ``max_obstacles`` (the robot's radius not
    included)."""
    if source == "map":
        if obs.map is None:
            raise ValueError("obstacles='map' needs the known world (Observation.map)")
        q, r = [], []
        for o in obs.map.obstacles:
            shp = o.at(obs.t)
            if isinstance(shp, Circle):
                q.append(shp.center)
                r.append(shp.radius + o.margin)
        q_arr, r_arr = np.array(q, dtype=float).reshape(-1, 2), np.array(r, dtype=float)
    elif source == "proximity":
        if obs.proximity is None:
            raise ValueError("obstacles='proximity' needs a ProximitySensor reading")
        q_arr = np.asarray(obs.proximity.points, dtype=float).reshape(-1, 2)
        r_arr = np.full(len(q_arr), disc_radius)
    else:
        if obs.scan is None:
            raise ValueError("obstacles='scan' needs a RangeFinder scan")
        q_arr = obs.scan.points(obs.pose)
        r_arr = np.full(len(q_arr), disc_radius)
    rho = np.hypot(q_arr[:, 0] - obs.pose[0], q_arr[:, 1] - obs.pose[1]) - r_arr
    order = np.argsort(rho)[:max_obstacles]
    return q_arr[order], r_arr[order]


def polygon_obstacles(
    obs: Observation, source: str, max_polygons: int, max_edges: int
) -> tuple[np.ndarray, np.ndarray]:
    """Polygon obstacles of the known map (``source`` "map"; none otherwise): edges (P, E, 4) as
    (a_x, a_y, b_x, b_y) and margins (P,), the closest ``max_polygons`` polygons and of each its
    closest ``max_edges`` edges."""
    E = max_edges
    if source != "map" or obs.map is None:
        return np.zeros((0, E, 4)), np.zeros(0)
    polys, margins, dists = [], [], []
    for o in obs.map.obstacles:
        shp = o.at(obs.t)
        if isinstance(shp, Circle):
            continue
        v = np.asarray(shp.vertices, dtype=float)
        e = np.hstack([v, np.roll(v, -1, axis=0)])
        d = _segment_distance(obs.pose[:2], e)
        keep = np.argsort(d)[:E]
        e = e[np.sort(keep)]
        e = np.vstack(
            [e, np.repeat(e[:1], E - len(e), axis=0)]
        )  # pad: repeats do not change the min
        polys.append(e)
        margins.append(o.margin)
        dists.append(float(d.min()))
    order = np.argsort(dists)[:max_polygons]
    if not polys:
        return np.zeros((0, E, 4)), np.zeros(0)
    return np.array(polys)[order], np.array(margins)[order]


def slots(
    pose: np.ndarray,
    radius: float,
    q: np.ndarray,
    r_disc: np.ndarray,
    segs: np.ndarray,
    margins: np.ndarray,
    M: int,
    P: int,
    E: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The obstacles in the problem's slots: M disc centres (M, 2) and radii (the robot's
    ``radius`` + the disc's), P·E polygon edges (P·E, 4) and P offsets (the robot's radius + the
    margin); the unused slots lie far from ``pose``, where they add nothing."""
    far = pose[:2] + 1e4
    q_slots = np.empty((M, 2))
    q_slots[:] = far
    r_slots = np.full(M, radius)
    q_slots[: len(q)] = q[:M]
    r_slots[: len(q)] += r_disc[:M]
    seg_slots = np.empty((P * E, 4))
    seg_slots[:, :2] = far
    seg_slots[:, 2:] = far + 1.0
    seg_slots[: segs.size // 4] = segs.reshape(-1, 4)
    rp_slots = np.full(P, radius)
    rp_slots[: len(margins)] += margins
    return q_slots, r_slots, seg_slots, rp_slots


class PointMemory:
    """Obstacle points seen over the last ``memory`` s, one per ``resolution`` m cell (the
    latest sighting kept), in the world frame.

    A proximity sensor gives one point per obstacle, its closest: of a concave obstacle the
    robot inside it sees one wall at a time, and a plan held against that one point runs
    through the walls it saw a moment before. Remembered, the points seen along the way stand
    for the whole boundary; forgetting after ``memory`` s keeps moving obstacles from leaving
    long trails."""

    def __init__(self, memory: float, resolution: float = 0.05, backend: str | None = None) -> None:
        self.memory, self.resolution, self.backend = (
            memory,
            resolution,
            backend,
        )  # backend: :mod:`sidestep.core.kernels`
        self.points = np.zeros((0, 2))
        self.radii = np.zeros(0)
        self.times = np.zeros(0)

    def update(self, q: np.ndarray, r: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Add the points ``q`` (J, 2) with radii ``r`` seen at ``t``; every remembered point
        and radius (a non-finite point of this reading is handed on, not remembered)."""
        ok = np.isfinite(q).all(axis=1) & np.isfinite(r)
        clean = bool(ok.all())
        if not clean:  # handed on as they are: the solve fails and the robot stops
            bad_q, bad_r = q[~ok], r[~ok]
            q, r = q[ok], r[ok]
        if self.memory <= 0:
            return (q, r) if clean else (np.vstack([q, bad_q]), np.concatenate([r, bad_r]))
        jit = kernels.compiled("sidestep.controllers.mpc._plans_jit", self.backend)
        if jit is not None:
            self.points, self.radii, self.times = jit.remember(
                self.points,
                self.radii,
                self.times,
                np.ascontiguousarray(q, dtype=float),
                np.ascontiguousarray(r, dtype=float),
                float(t),
                float(self.memory),
                float(self.resolution),
            )
        else:
            keep = self.times >= t - self.memory
            P = np.vstack([self.points[keep], q])
            R = np.concatenate([self.radii[keep], r])
            T = np.concatenate([self.times[keep], np.full(len(q), float(t))])
            cell = np.floor(P / self.resolution).astype(np.int64)
            # the latest per cell: sorted by cell (stable, so by time within a cell), the last
            # of each run of equal cells
            order = np.lexsort((cell[:, 1], cell[:, 0]))
            c = cell[order]
            last = np.ones(len(order), dtype=bool)
            last[:-1] = np.any(c[1:] != c[:-1], axis=1)
            idx = np.sort(order[last])
            self.points, self.radii, self.times = P[idx], R[idx], T[idx]
        if clean:
            return self.points, self.radii
        return np.vstack([self.points, bad_q]), np.concatenate([self.radii, bad_r])


def sectors(
    pose: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    radius: float,
    M: int,
    backend: str | None = None,
) -> np.ndarray:
    """Indices of at most ``M`` of the discs (q, r), closest first: the closest in each of M
    equal sectors of direction around the robot, then the closest of the rest — every side of
    the robot is represented before a near wall takes every slot (ties in clearance by index).
    ``backend``: :mod:`sidestep.core.kernels` (the selection compiled, :mod:`._plans_jit`, where numba
    is installed)."""
    if len(q) <= M or not np.isfinite(q).all():
        rho = np.linalg.norm(q - pose[:2], axis=1) - r - radius
        return np.argsort(rho)[:M]
    jit = kernels.compiled("sidestep.controllers.mpc._plans_jit", backend)
    if jit is not None:
        return jit.sectors(
            np.asarray(pose, dtype=float),
            np.ascontiguousarray(q, dtype=float),
            np.ascontiguousarray(r, dtype=float),
            float(radius),
            int(M),
        )
    d = q - pose[:2]
    rho = np.hypot(d[:, 0], d[:, 1]) - r - radius
    sector = np.floor((np.arctan2(d[:, 1], d[:, 0]) + np.pi) / (2 * np.pi) * M).astype(np.int64) % M
    order = np.lexsort((rho, sector))
    s_sorted = sector[order]
    head = np.ones(len(order), dtype=bool)
    head[1:] = s_sorted[1:] != s_sorted[:-1]
    first = order[head]
    by_rho = np.argsort(rho, kind="stable")
    taken = np.zeros(len(q), dtype=bool)
    taken[first] = True
    rest = by_rho[~taken[by_rho]]  # the others, closest first
    chosen = np.concatenate([first, rest])[:M]
    return chosen[np.argsort(rho[chosen], kind="stable")]


__all__ = ["PointMemory", "disc_obstacles", "polygon_obstacles", "sectors", "slots"]
