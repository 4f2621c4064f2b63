"""MPPI's occupancy memory and the cost fields read from it (:class:`~.mppi.MPPI`): the scans
folded into the shared rolling costmap (:mod:`sidestep.planning.costmap`), the distance to the
nearest remembered return (a Euclidean distance transform), the cost-to-go D to the goal by
Dijkstra over an inflated costmap on the coarser planning grid (the part of Navigation2's
planner), and the per-cell state costs tabulated from them (:func:`.mppi_costs.tabulate`), with
the lookups of points in those grids."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from ...core.kernels import compiled
from ...perception import with_hits
from ...planning.costmap import Costmap, CostmapConfig
from .mppi_costs import tabulate

if TYPE_CHECKING:
    from ...perception import KalmanTracker, MovingObstacles, ObstacleTracker
    from ...robot.dynamics import RobotModel
    from ..base import Observation
    from ..observation import PlantModel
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


class GridGraph:
    """The 8-connected graph of an (nx, ny) grid of ``res`` m cells in both directions, as a
    compressed sparse row matrix whose structure is built once: a step from a to b weighs
    |b − a| · ½(c(a) + c(b)), and :meth:`graph` fills only the weights from the cell costs c.
    The same graph :func:`scipy.sparse.csgraph.dijkstra` would symmetrise from the edges each
    way once (``directed=False``), without rebuilding and symmetrising it at every call."""

    def __init__(self, nx: int, ny: int, res: float) -> None:
        self.shape, self.res = (nx, ny), res
        ids = np.arange(nx * ny).reshape(nx, ny)
        src, dst, scale = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = ids[max(0, -dx) : nx - max(0, dx), max(0, -dy) : ny - max(0, dy)].ravel()
            b = ids[
                max(0, dx) : nx + min(0, dx) or None, max(0, dy) : ny + min(0, dy) or None
            ].ravel()
            k = np.full(len(a), res * np.hypot(dx, dy) * 0.5)
            src += [a, b]
            dst += [b, a]
            scale += [k, k]
        a, b, k = np.concatenate(src), np.concatenate(dst), np.concatenate(scale)
        order = np.lexsort((b, a))  # by row, then column: the CSR layout
        self._a, self._b, self._scale = a[order], b[order], k[order]
        self._indices = self._b.astype(np.int32)
        self._indptr = np.searchsorted(self._a, np.arange(nx * ny + 1)).astype(np.int32)

    def graph(self, cost: np.ndarray) -> Any:
        """The graph weighted by the cell costs ``cost`` (nx·ny,), flat in row-major order."""
        from scipy.sparse import csr_matrix

        w = self._scale * (cost[self._a] + cost[self._b])
        n = self.shape[0] * self.shape[1]
        return csr_matrix((w, self._indices, self._indptr), shape=(n, n))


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
        _lattice: GridGraph | None
        _route_slack: float

        def _terms(
            self,
        ) -> tuple[list[tuple[StateCost, float]], list[tuple[MPPICost, float]]]: ...

    def costmap_config(self) -> CostmapConfig:
        """The shared costmap's layers this controller reads (:mod:`sidestep.planning.costmap`):
        each return's own cell on ``resolution`` cells over the start–goal box grown by
        ``extent`` (fixed), cleared along the beams when tracking moving obstacles (wherever the
        current scan sees, under a declared pose noise: ``noisy_clearing``)."""
        p = self.params
        return CostmapConfig(
            p.resolution,
            "fixed",
            p.extent,
            clearing=p.track_moving,
            protect=2 * p.resolution,
            noisy_clearing=p.noisy_clearing,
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

        Under a plant that declares pose noise σ_xy, ρ' = ρ − c_l + s, s = min(k·σ_xy, c_l)
        (k: ``route_slack``, :meth:`route_slack`): each scan is placed at its own pose estimate,
        the memory's returns are displaced into a gap by about σ_xy a side, and a planning cell
        holds the least clearance of its fine cells, so a gap the disc clears by a few
        centimetres would be closed at the full clearance. The rollouts' collision term keeps
        the full c_l; the ideal loop declares no noise and s = 0.

        The lethal cells are dear but not cut out: a robot that finds itself among them (a gap
        that the coarse grid closes but the disc fits through, or returns remembered round it) is
        led out along the cheapest way to the goal instead of sliding down a straight-line
        fallback, and D stays finite and sloped everywhere."""
        from scipy.sparse.csgraph import dijkstra

        p = self.params
        f = max(int(round(p.plan_resolution / p.resolution)), 1)
        dist = self._distances()
        nx, ny = -(-dist.shape[0] // f), -(-dist.shape[1] // f)
        block = np.full((nx * f, ny * f), np.inf)
        block[: dist.shape[0], : dist.shape[1]] = dist
        d = block[::f, ::f].copy()  # the least clearance in each cell, over its f × f cells
        for di in range(f):
            for dj in range(f):
                np.minimum(d, block[di::f, dj::f], out=d)
        res = p.resolution * f
        rho = d - self.robot.radius - p.clearance  # the grown disc's least clearance in the cell
        if self._route_slack > 0:  # under a declared pose noise (route_slack)
            rho = rho + self._route_slack
        cost = 1.0 + p.inflation_weight * np.clip(1.0 - rho / p.inflation_radius, 0.0, 1.0)
        cost = np.where(rho > 0, cost, p.lethal_cost).ravel()
        gi = np.clip(np.floor((self.goal - self._origin) / res).astype(int), 0, [nx - 1, ny - 1])
        goal = int(gi[0] * ny + gi[1])
        jit = compiled("sidestep.controllers.mpc._mppi_memory_jit")
        if jit is not None:
            half = np.array([res * np.hypot(1, 0) * 0.5, res * np.hypot(1, 1) * 0.5])
            return jit.cost_to_go(cost.reshape(nx, ny), goal, half)
        lattice = self._lattice
        if lattice is None or lattice.shape != (nx, ny) or lattice.res != res:
            lattice = self._lattice = GridGraph(nx, ny, res)
        return dijkstra(lattice.graph(cost), directed=True, indices=goal).reshape(nx, ny)

    def route_slack(self, plant: PlantModel | None) -> float:
        """s = min(k·σ_xy, c_l) (m; k: ``route_slack``, σ_xy: the pose noise the plant declares,
        c_l: ``clearance``), by which the cost-to-go's lethal test is eased; 0 where no plant
        or no pose noise is declared (the ideal loop)."""
        if plant is None or not plant.noisy:
            return 0.0
        return min(self.params.route_slack * plant.pose_noise_xy, self.params.clearance)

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


__all__ = ["CostFields", "GridGraph", "Memory"]
