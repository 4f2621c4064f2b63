"""One rolling costmap of what the robot has sensed, built once per control step from the
Observation alone (the scan, the pose, and the prior map when given) and read by every
controller that keeps a grid: the layered costmap of Navigation2's costmap_2d (Lu, Hershberger
& Smart 2014, "Layered costmaps for context-sensitive navigation"), where one costmap is
updated per cycle and every planner and controller plugin reads it.

One :meth:`Costmap.update` applies, in order:

- **the window** (``CostmapConfig.window``): the grid covers the box of the robot and the goal
  grown by ``margin``. ``fixed``: made once at the first step, nx = ⌈(x_hi − x_lo)/res⌉ + 1
  cells along x (and alike along y), never moved. ``extend``: after new returns are marked,
  grown by whole cells (the lattice kept) so that the robot and the goal stay ``margin`` inside.
  ``regrid``: whenever the robot comes within its sensor's reach + 1 m of the border, the grid
  grows by whole cells over the box ∪ the robot's surroundings grown by that reach (+ a quarter
  of it more, at least 1 m, so that it grows seldom), its lattice and every marked cell kept,
  and the prior map is rasterised on it again (the rolling window of Brock & Khatib's global
  dynamic window).
- **the static layer** (``prior``, with the ``regrid`` window): ``Observation.map`` — an
  :class:`OccupancyGrid`'s occupied cells by their centres, or a World's obstacles grown by their
  margins as configuration space: the cells whose centre lies within ``prior_reach`` of one.
- **free-space clearing** (``clearing``): a marked cell that a beam of the current scan passes
  through, at least two cells short of its return, is free again, unless its centre lies within
  ``protect`` of a current return (:func:`free_cells`; costmap_2d's obstacle layer clears along
  each ray alike). Where the observation's plant declares noise on the pose estimate
  (``PlantModel.noisy``) and ``noisy_clearing`` is set, the current scan replaces the memory wherever it sees: a marked
  cell is free again once a beam passes its far corner, unless a current return lies within
  one cell (``resolution``) of its centre. Each scan is the world displaced by its own pose
  error, rigidly (about the robot the beams are exact to the range noise), so the cells that
  scans marked from other errors are a smear of the surfaces ~σ_xy + σ_θ·r deep (2 cm + 1° at
  3 m: 7 cm) that two-cell margins never clear: it closes gaps that the current scan shows
  open.
- **marking** (the obstacle layer): every return of the scan, but those the reader excludes
  (the returns of tracked moving obstacles), marks the cells whose centre lies within ``reach``
  (m) of it — with ``reach`` > 0, the exact configuration space of a disc of that radius
  (costmap_2d's inflation to the inscribed radius, lethal), :func:`cells_within`; with ``reach`` 0,
  the one cell that holds the return.

Readers take what else they need from the marked grid: :meth:`Costmap.distance`, the Euclidean
distance transform (m) from every cell centre to the nearest marked cell (what an inflation layer's
cost decays with, computed once per grid), and :func:`inflation_cost`, costmap_2d's inflated cost
on a clearance.

Grids are copied on write: each update that changes a cell makes a new :class:`OccupancyGrid`, so
a reader holding the last step's grid (``previous``) or a navigation function made on it keeps it
as it was; ``fresh`` holds the (row, col) cells marked by this update.

**Once per step.** :meth:`update` remembers the observation it was built from — its time ``t``
and its ``scan`` object — and a second call with the same observation returns the costmap as it
is, without building again (``builds`` counts the builds). Readers that share one costmap (a
controller and a wrapper round it, two controllers of one robot) hold the same instance:
``controller.shared_costmap = costmap`` before ``reset``; by default each controller makes its
own in ``reset`` from its parameters. Nothing here reads a simulator: on a real robot the same
update runs on the Observation a ROS node builds.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.spatial import cKDTree

from ..world.obstacles import World
from .grids import OccupancyGrid, cells_within


@dataclass(frozen=True)
class CostmapConfig:
    """What one costmap computes; readers with equal configs can share one instance."""

    resolution: float = 0.05  # cell size (m)
    window: Literal["fixed", "extend", "regrid"] = "fixed"
    margin: float = 3.0  # the window covers the robot–goal box grown by this (m)
    reach: float = 0.0  # a return marks the cells whose centre lies within this (m); 0: its cell
    clearing: bool = False  # free-space clearing along the current scan's beams
    protect: float = 0.1  # cells within this (m) of a current return are never cleared
    noisy_clearing: bool = False  # under a declared pose noise the current scan replaces the memory
    prior: bool = False  # the static layer: Observation.map (``regrid`` window)
    prior_reach: float = 0.0  # a prior World's obstacles mark the cells within this (m)


class Costmap:
    """The rolling layered costmap of one robot (see the module's text); :meth:`update` once per
    control step, then ``grid`` (the marked cells), ``previous`` (the grid before this step's
    update), ``fresh`` (cells this update marked), ``regridded`` (the window moved to a new
    lattice this step), ``changed`` (some cell changed)."""

    def __init__(self, config: CostmapConfig | None = None, goal: Any = None) -> None:
        self.config = config or CostmapConfig()
        self.builds = 0
        self.reset(goal)

    def reset(self, goal: Any = None) -> None:
        """Forget every marked cell; the window is made at the next update round ``goal``."""
        self.goal = None if goal is None else np.asarray(goal, dtype=float)[:2]
        self.grid: OccupancyGrid | None = None
        self.previous: OccupancyGrid | None = None
        self.fresh = np.zeros((0, 2), dtype=int)
        self.regridded = False
        self.changed = False
        self._key: tuple[float, Any] | None = None
        self._dist: np.ndarray | None = None
        self._dist_of: OccupancyGrid | None = None

    @classmethod
    def for_reader(cls, config: CostmapConfig, goal: Any, shared: Costmap | None = None) -> Costmap:
        """The costmap a controller reads: ``shared`` (reset round ``goal``) when one was given,
        which must compute what this reader needs (an equal config), else a new one."""
        if shared is None:
            return cls(config, goal)
        if shared.config != config:
            raise ValueError(
                f"the shared costmap computes {shared.config}, this controller needs {config}"
            )
        shared.reset(goal)
        return shared

    # ------------------------------------------------------------------------- the step
    def update(self, obs: Any, exclude: np.ndarray | None = None) -> Costmap:
        """Fold the observation (``t``, ``pose``, ``goal``, ``scan``, ``map``) into the layers,
        once per observation: a second call with the same ``t`` and ``scan`` returns at once.
        ``exclude`` (N,) flags scan returns (``scan.points``' order) not to mark — the first
        reader's of the step holds."""
        if self._key is not None and self._key[0] == obs.t and self._key[1] is obs.scan:
            return self
        self._key = (obs.t, obs.scan)
        self.builds += 1
        if self.goal is None:
            self.goal = np.asarray(obs.goal, dtype=float)[:2]
        c = self.config
        pose = np.asarray(obs.pose, dtype=float)
        scan = obs.scan
        self.regridded = self.changed = False
        self.fresh = np.zeros((0, 2), dtype=int)
        if self.grid is None and c.window != "regrid":
            self.grid = self._first_window(pose)
        if c.window == "regrid":
            edge = 1.0 + (scan.max_range if scan is not None else 0.0)
            if self.grid is None or self._near_border(pose, edge):
                self.grid = self._regrid(pose, obs.map if c.prior else None, edge)
                self.regridded = self.changed = True
        self.previous = self.grid
        if scan is None:
            return self
        occ = None
        if c.clearing:
            g = self.live()
            plant = getattr(obs, "plant", None)
            trust = c.noisy_clearing and plant is not None and plant.noisy
            protect, beyond = (g.resolution, 0.0) if trust else (c.protect, None)
            i, j = free_cells(
                scan, pose, np.array(g.origin), g.resolution, g.occupied.T, protect, beyond
            )
            if len(i):
                occ = g.occupied.copy()
                occ[j, i] = False
        hits = scan.points(pose)
        if exclude is not None and len(exclude):
            hits = hits[~np.asarray(exclude, dtype=bool)]
        rr, cc = self._marks(hits)
        now = self.live().occupied if occ is None else occ
        new = ~now[rr, cc]
        if new.any():
            if occ is None:
                occ = now.copy()
            occ[rr[new], cc[new]] = True
            self.fresh = np.stack([rr[new], cc[new]], axis=-1)
        if occ is not None:
            g = self.live()
            self.grid = OccupancyGrid(occ, g.resolution, g.origin)
            self.changed = True
            if c.window == "extend" and len(self.fresh):
                self.grid = self._extend(self.grid, pose)
        return self

    def distance(self) -> np.ndarray:
        """Euclidean distance (m) from every cell centre of ``grid`` to the nearest marked cell
        (scipy's exact distance transform, ×res), computed once per grid."""
        from scipy import ndimage

        grid = self.live()
        if self._dist is None or self._dist_of is not grid:
            self._dist = ndimage.distance_transform_edt(~grid.occupied) * grid.resolution
            self._dist_of = grid
        return self._dist

    def live(self) -> OccupancyGrid:
        """``grid``, which the first :meth:`update` makes."""
        assert self.grid is not None, "the costmap has no grid before its first update"
        return self.grid

    # ---------------------------------------------------------------------- the layers
    def _marks(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(rows, cols) of the cells the returns ``pts`` (N, 2) mark, inside the grid."""
        g = self.live()
        if self.config.reach > 0:
            return cells_within(g, pts, self.config.reach)
        rc = g.cell(pts)
        rc = rc[g.inside(rc)]
        return rc[:, 0], rc[:, 1]

    def _box(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m, goal = self.config.margin, self.goal
        assert goal is not None, "update sets the goal"
        return np.minimum(pose[:2], goal) - m, np.maximum(pose[:2], goal) + m

    def _first_window(self, pose: np.ndarray) -> OccupancyGrid:
        res = self.config.resolution
        lo, hi = self._box(pose)
        if self.config.window == "fixed":
            nx, ny = np.ceil((hi - lo) / res).astype(int) + 1
            return OccupancyGrid(np.zeros((ny, nx), dtype=bool), res, (lo[0], lo[1]))
        return self._extend(OccupancyGrid.empty((lo[0], lo[1], hi[0], hi[1]), res), pose)

    def _extend(self, grid: OccupancyGrid, pose: np.ndarray) -> OccupancyGrid:
        """``grid`` grown by whole free cells so that the robot and the goal lie ``margin`` m
        inside it (the lattice kept: the old cells keep their centres)."""
        return grid.grown(np.array([pose[:2], self.goal]), self.config.margin)

    def _bounds(self) -> np.ndarray:
        g = self.live()
        lo = np.array(g.origin)
        return np.concatenate([lo, lo + np.array(g.shape[::-1]) * g.resolution])

    def _near_border(self, pose: np.ndarray, edge: float) -> bool:
        b = self._bounds()
        return bool(np.any(pose[:2] - edge < b[:2]) or np.any(pose[:2] + edge > b[2:]))

    def _regrid(self, pose: np.ndarray, prior: Any, edge: float) -> OccupancyGrid:
        """A grid over the robot–goal box, the robot's surroundings grown by ``edge`` and a
        further quarter of it, at least a metre (so it is seldom regrown: each growth costs its
        readers work over the whole grid), and the old grid,
        with the prior map's cells and every cell marked so far. A later grid is the old one
        grown by whole cells (:meth:`OccupancyGrid.grown`: its lattice kept, every cell where it
        was), so what was computed on the old cells (a navigation function) carries over."""
        c = self.config
        more = max(1.0, 0.25 * edge)
        lo_box, hi_box = self._box(pose)
        lo = np.minimum(lo_box, pose[:2] - edge - more)
        hi = np.maximum(hi_box, pose[:2] + edge + more)
        if self.grid is not None:
            grid = self.grid.grown(np.array([lo, hi]), 0.0)
            if grid is self.grid:
                return grid
            lo = np.array(grid.origin)
            hi = lo + np.array(grid.shape[::-1]) * c.resolution
        else:
            grid = OccupancyGrid.empty((lo[0], lo[1], hi[0], hi[1]), c.resolution)
        if isinstance(prior, World):
            prior = OccupancyGrid.from_world(
                prior, c.resolution, (lo[0], lo[1], hi[0], hi[1]), inflate=c.prior_reach
            )
        if isinstance(prior, OccupancyGrid) and prior.occupied.any():
            rc = grid.cell(prior.center(np.argwhere(prior.occupied)))
            ok = grid.inside(rc)
            grid.occupied[rc[ok, 0], rc[ok, 1]] = True  # a new array, not yet shared
        return grid


def inflation_cost(
    clearance: np.ndarray, radius: float, weight: float, lethal: float
) -> np.ndarray:
    """costmap_2d's inflation read as a cost per metre travelled: 1 + w·max(0, 1 − ρ/ρ_inf)
    where the clearance ρ > 0 (falling linearly to the free cost 1 at ρ_inf = ``radius``), and
    ``lethal`` where ρ ≤ 0 (the robot would touch a marked cell)."""
    cost = 1.0 + weight * np.clip(1.0 - clearance / radius, 0.0, 1.0)
    return np.where(clearance > 0, cost, lethal)


def free_cells(
    scan: Any,
    pose: np.ndarray,
    origin: np.ndarray,
    res: float,
    occupied: np.ndarray,
    protect: float,
    beyond: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Indices (i, j) of the remembered cells (``occupied``, a boolean grid indexed (x, y) of cell
    size ``res`` from ``origin``) that a beam of ``scan`` passes through at least ``beyond`` (m;
    None: two cells, 2·``res``) short of its return, and whose centre lies farther than
    ``protect`` (m) from every current return.

    Tested cell by cell, not beam by beam: a square cell seen from the sensor at p subtends the
    angular interval [β + δ_min, β + δ_max] of its corners (β: the bearing of its centre c, δ the
    corners' bearings relative to β); a beam of direction α passes through the cell iff α lies
    in that interval,
    and it does so short of its return by b = ``beyond`` iff its range r_α exceeds the distance
    to the cell's farthest corner plus b. So a cell is free again iff

        max{ r_α : α ∈ [β + δ_min, β + δ_max] } > ‖c − p‖ + res/√2 + b,

    a running maximum over the (sorted) beams in the interval: the work grows with the remembered
    cells, not with the beams' length (a 30 m lidar's beams cross thousands of cells each)."""
    i, j = np.nonzero(occupied)
    if not len(i) or not len(scan.ranges):
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    cx = origin[0] + (i + 0.5) * res - pose[0]
    cy = origin[1] + (j + 0.5) * res - pose[1]
    dist = np.hypot(cx, cy)
    if beyond is None:
        far = dist + res * (0.5 * np.sqrt(2.0) + 2.0)
    else:
        far = dist + res * 0.5 * np.sqrt(2.0) + beyond
    beta = np.arctan2(cy, cx) - pose[2]
    beta = (beta + np.pi) % (2 * np.pi) - np.pi
    # the corners' bearings relative to the centre's: the interval [β + δ_min, β + δ_max]
    half = 0.5 * res
    delta = np.stack(
        [np.arctan2(cy + sy * half, cx + sx * half) for sx in (-1, 1) for sy in (-1, 1)]
    ) - np.arctan2(cy, cx)
    delta = (delta + np.pi) % (2 * np.pi) - np.pi
    ok = dist > res * np.sqrt(2.0)  # a cell under the sensor is not crossed by a beam
    # the beams sorted by angle, and copied one turn either way so that an interval across ±π
    # is one contiguous run
    order = np.argsort(scan.angles)
    a = scan.angles[order]
    r = np.where(scan.hit, scan.ranges, scan.max_range)[order]
    a3 = np.concatenate([a - 2 * np.pi, a, a + 2 * np.pi])
    r3 = np.concatenate([r, r, r])
    lo = np.searchsorted(a3, beta + delta.min(axis=0), side="left")
    hi = np.searchsorted(a3, beta + delta.max(axis=0), side="right")
    ok &= hi > lo
    if not ok.any():
        return np.zeros(0, dtype=int), np.zeros(0, dtype=int)
    i, j, lo, hi, far = i[ok], j[ok], lo[ok], hi[ok], far[ok]
    # the largest range of each run [lo, hi): a sparse table of maxima over the beams
    table = [r3]
    while (1 << len(table)) <= len(r3):
        prev, w = table[-1], 1 << (len(table) - 1)
        table.append(np.maximum(prev[:-w], prev[w:]))
    k = np.floor(np.log2(hi - lo)).astype(int)
    best = np.empty(len(lo))
    for level in np.unique(k):
        m = k == level
        t = table[level]
        best[m] = np.maximum(t[lo[m]], t[hi[m] - (1 << level)])
    cleared = best > far
    i, j = i[cleared], j[cleared]
    hits = scan.points(pose)
    if len(hits) and len(i):
        # the nearest return of each cleared cell's centre within ``protect`` (a k-d tree)
        centres = np.c_[origin[0] + (i + 0.5) * res, origin[1] + (j + 0.5) * res]
        d, _ = cKDTree(hits).query(centres, k=1, distance_upper_bound=protect)
        keep = ~(d <= protect)
        i, j = i[keep], j[keep]
    return i, j


__all__ = ["Costmap", "CostmapConfig", "free_cells", "inflation_cost"]
