"""MPPI's occupancy memory and the cost fields read from it (:class:`~.mppi.MPPI`): the scans
folded into the shared rolling costmap (:mod:`sidestep.planning.costmap`), the distance to the
nearest remembered return (a Euclidean distance transform), the cost-to-go D to the goal by
Dijkstra over an inflated costmap on the coarser planning grid (the part of Navigation2's
planner), and the per-cell state costs tabulated from them (:func:`.mppi_costs.tabulate`), with
the lookups of points in those grids."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ...perception import with_hits
from ...planning.costmap import Costmap, CostmapConfig
from .mppi_costs import tabulate

if TYPE_CHECKING:
    from ...perception import KalmanTracker, MovingObstacles, ObstacleTracker
    from ...robot.dynamics import RobotModel
    from ..base import Observation
    from .mppi_costs import MPPICost, StateCost
    from .mppi_params import MPPIParams


@dataclass(frozen=True, eq=False)
class CostFields:
    """The tabulated state costs a rollout step reads (:meth:`Memory.cost_fields`): ``stage``
    c(x) and ``terminal`` c_T(x), flattened float32 (None: no such term), on ``shape`` = (nx, ny)
    cells of ``resolution`` m from ``origin`` (m); the point (x, y) reads the flat cell
    i·ny + j, i = clip(⌊(x − x_0)/res⌋, 0, nx − 1), j alike along y."""

    stage: np.ndarray | None
    terminal: np.ndarray | None
    origin: np.ndarray
    shape: tuple[int, int]
    resolution: float


class Memory:
    """The memory, cost-to-go and cost fields of :class:`~.mppi.MPPI` (a part of it: it reads
    the controller's parameters, goal, robot, moving-obstacle tracker and weighed terms, and
    keeps the grids that :meth:`~.mppi.MPPI.reset` starts)."""

    if TYPE_CHECKING:
        params: MPPIParams
        goal: np.ndarray
        robot: RobotModel
        costmap: Costmap
        tracker: ObstacleTracker | KalmanTracker | None
        moving: MovingObstacles
        _t: float
        _grid: np.ndarray
        _origin: np.ndarray
        _dist: np.ndarray | None
        _ctg: np.ndarray | None
        _D: np.ndarray
        _stage_field: np.ndarray | None
        _terminal_field: np.ndarray | None
        _dirty: bool
        _replans: int
        _refreshed_at: float

        def _terms(
            self,
        ) -> tuple[list[tuple[StateCost, float]], list[tuple[MPPICost, float]]]: ...

    def costmap_config(self) -> CostmapConfig:
        """The shared costmap's layers this controller reads (:mod:`sidestep.planning.costmap`):
        each return's own cell on ``resolution`` cells over the start–goal box grown by
        ``extent`` (fixed), cleared along the beams when tracking moving obstacles."""
        p = self.params
        return CostmapConfig(
            p.resolution, "fixed", p.extent, clearing=p.track_moving, protect=2 * p.resolution
        )

    def remember(self, obs: Observation) -> None:
        """Fold the scan into the costmap (built once per step, :meth:`Costmap.update`): when
        tracking moving obstacles, the cells the scan sees through are cleared and the moving
        discs' returns left out (:mod:`.mppi_moving`)."""
        exclude = None
        if self.tracker is not None:
            assert obs.scan is not None, "compute checks for the scan"
            if self.params.perception != "ground_truth":
                self.moving = self.tracker.update(obs.scan, obs.pose, obs.t)
            else:
                if obs.obstacles is None:
                    raise ValueError(
                        "mppi: perception=ground_truth needs the moving obstacles' true "
                        "states in the observation (the simulator's obstacles)"
                    )
                self.moving = with_hits(obs.obstacles, obs.scan.points(obs.pose), 0.1)
            exclude = self.moving.moving_hits
        cm = self.costmap.update(obs, exclude)
        grid = cm.live()
        self._grid = grid.occupied.T  # indexed (x, y)
        self._origin = np.array(grid.origin)
        self._dirty |= cm.changed

    def _refresh(self, replan: bool) -> None:
        """Distance to the remembered hits (an EDT of the occupancy memory), on the coarser
        grid the cost-to-go, and from both the per-cell cost fields the rollouts sample."""
        p = self.params
        self._dist = self.costmap.distance().T  # indexed (x, y), as the grid
        if p.goal_cost == "navigation" and (replan or self._ctg is None):
            self._ctg = self._cost_to_go()
            self._replans += 1
            self._refreshed_at = self._t
        self._fields()
        self._dirty = False

    def _goal_field(self) -> np.ndarray:
        """D at every cell of the obstacle-distance grid: the cost-to-go of the coarse cell that
        holds it, or the Euclidean distance from the cell's centre."""
        p = self.params
        if p.goal_cost == "navigation":
            f = max(int(round(p.plan_resolution / p.resolution)), 1)
            ctg = self._ctg
            assert ctg is not None, "_refresh makes the cost-to-go first"
            i = np.minimum(np.arange(self._grid.shape[0]) // f, ctg.shape[0] - 1)
            j = np.minimum(np.arange(self._grid.shape[1]) // f, ctg.shape[1] - 1)
            return ctg[np.ix_(i, j)]
        cx = self._origin[0] + (np.arange(self._grid.shape[0]) + 0.5) * p.resolution
        cy = self._origin[1] + (np.arange(self._grid.shape[1]) + 0.5) * p.resolution
        return np.hypot(cx[:, None] - self.goal[0], cy[None, :] - self.goal[1])

    def _fields(self) -> None:
        """The state cost of a rollout step and of its end, per cell (flattened, float32), from
        the state terms (:func:`.mppi_costs.tabulate`), by default

            c(x) = w_g D(x)/T + w_o U_rep(ρ(x)) + w_c 1{ρ < c}(1 + (c − ρ)/δ),
            c_T(x) = w_T D(x),

        so that scoring K rollouts of T steps is one gather of K·T cells."""
        D = self._D = self._goal_field()
        rho = self._distances() - self.robot.radius
        self._stage_field, self._terminal_field = tabulate(self._terms()[0], D, rho, self.params)

    def cost_fields(self) -> CostFields:
        """The cost fields this step's rollouts were scored on (the arrays themselves)."""
        nx, ny = self._grid.shape
        return CostFields(
            self._stage_field,
            self._terminal_field,
            self._origin.copy(),
            (int(nx), int(ny)),
            float(self.params.resolution),
        )

    def _cost_to_go(self) -> np.ndarray:
        """Cost-to-go D (m) to the goal on the planning grid (``plan_resolution``; unknown space
        counts as free): Dijkstra on the 8-connected grid, a step between neighbours a and b
        costing its length times ½(c(a) + c(b)), with

            c = 1 + w_inf · max(0, 1 − ρ'/ρ_inf)  where the disc clears every remembered
                                                return by ρ' = ρ − c_l > 0 (c_l: ``clearance``,
                                                ρ_inf: ``inflation_radius``, w_inf:
                                                ``inflation_weight``),
            c = ``lethal_cost``                  where it would come within c_l of one (ρ' ≤ 0
                                                at some fine cell of the cell),

        as a costmap's inflation layer has it: the cheapest way keeps to the middle of a gap
        rather than grazing its sides, which the rollouts would then pay for in U_rep.

        The lethal cells are dear but not cut out: a robot that finds itself among them (a gap
        that the coarse grid closes but the disc fits through, or returns remembered round it) is
        led out along the cheapest way to the goal instead of sliding down a straight-line
        fallback, and D stays finite and sloped everywhere."""
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import dijkstra

        p = self.params
        f = max(int(round(p.plan_resolution / p.resolution)), 1)
        dist = self._distances()
        nx, ny = -(-dist.shape[0] // f), -(-dist.shape[1] // f)
        block = np.full((nx * f, ny * f), np.inf)
        block[: dist.shape[0], : dist.shape[1]] = dist
        d = block.reshape(nx, f, ny, f).min(axis=(1, 3))  # the least clearance in each cell
        res = p.resolution * f
        rho = d - self.robot.radius - p.clearance  # the grown disc's least clearance in the cell
        cost = 1.0 + p.inflation_weight * np.clip(1.0 - rho / p.inflation_radius, 0.0, 1.0)
        cost = np.where(rho > 0, cost, p.lethal_cost).ravel()
        ids = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, wts = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = ids[max(0, -dx) : nx - max(0, dx), max(0, -dy) : ny - max(0, dy)].ravel()
            b = ids[
                max(0, dx) : nx + min(0, dx) or None, max(0, dy) : ny + min(0, dy) or None
            ].ravel()
            rows.append(a)
            cols.append(b)
            wts.append(res * np.hypot(dx, dy) * 0.5 * (cost[a] + cost[b]))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
        g = coo_matrix((w, (r, c)), shape=(nx * ny, nx * ny)).tocsr()
        gi = np.clip(np.floor((self.goal - self._origin) / res).astype(int), 0, [nx - 1, ny - 1])
        return dijkstra(g, directed=False, indices=int(ids[gi[0], gi[1]])).reshape(nx, ny)

    def _lookup(self, grid: np.ndarray, res: float, xy: np.ndarray) -> np.ndarray:
        idx = np.floor((xy - self._origin) / res).astype(np.intp)
        i = np.minimum(np.maximum(idx[..., 0], 0), grid.shape[0] - 1)  # np.clip, without its
        j = np.minimum(np.maximum(idx[..., 1], 0), grid.shape[1] - 1)  # overhead on few points
        return grid[i, j]

    def _cells(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Flat index of the obstacle-distance cell holding each point (clipped to the grid)."""
        nx, ny = self._grid.shape
        inv = 1.0 / self.params.resolution
        fx = (x - self._origin[0]) * inv
        fy = (y - self._origin[1]) * inv
        np.clip(fx, 0, nx - 1, out=fx)  # truncation of a non-negative value is its floor
        np.clip(fy, 0, ny - 1, out=fy)
        return fx.astype(np.int32) * np.int32(ny) + fy.astype(np.int32)

    def _clearance(self, xy: np.ndarray) -> np.ndarray:
        """ρ: distance (m) from the robot's boundary to the nearest remembered return."""
        return self._lookup(self._distances(), self.params.resolution, xy) - self.robot.radius

    def _distances(self) -> np.ndarray:
        """The distance (m) to the nearest remembered hit per cell, which :meth:`_refresh` makes."""
        assert self._dist is not None, "_refresh computes the distances first"
        return self._dist


__all__ = ["CostFields", "Memory"]
