"""Model Predictive Path Integral control (Williams, Drews, Goldfain, Rehg & Theodorou 2017,
"Information theoretic MPC for model-based reinforcement learning"), the method of ROS 2
Navigation2's MPPI controller.

Around the nominal input sequence ū = (ū_0 … ū_{T−1}), K sequences are sampled,

    u^k_t = clip(ū_t + ε^k_t),   ε^k_t ~ N(0, Σ),   Σ = diag(σ_v², σ_ω²),

rolled out on the unicycle over T steps of ``model_dt``, and scored

    S^k = Σ_t [ w_g D(x^k_t)/T + w_o U_rep(ρ(x^k_t)) + w_c 1{ρ < 0}(1 − ρ/5 cm)
                + w_e ‖u^k_t‖² + w_s ‖u^k_t − u^k_{t−1}‖² + γ ū_tᵀ Σ⁻¹ ε^k_t ] + w_T D(x^k_T),

with D the goal cost (the Euclidean distance, or the cost-to-go on the occupancy memory — the
returns marked in the shared rolling costmap, :mod:`sidestep.planning.costmap` — which plays
the part of Navigation2's planner and path critics: Dijkstra over a costmap whose cells cost 1 in the clear, more within ``inflation_radius`` of a return, and
``lethal_cost`` where the disc would touch one), U_rep the potential
field of eq. 5 (the potential field's own, :mod:`sidestep.controllers.field.potential`) on ρ,
the distance from the robot's boundary to the nearest remembered range return, and the
collision indicator. The state terms depend on x only, so they are tabulated
on the memory's grid at every step that adds returns,

    c(x) = w_g D(x)/T + w_o U_rep(ρ(x)) + w_c 1{ρ < 0}(1 − ρ/5 cm),   c_T(x) = w_T D(x),

with ρ from a Euclidean distance transform of the occupancy grid: scoring K rollouts of T
steps is one gather of K·T cells, whatever the number of remembered returns. The update is
the softmin (path-integral) average

    w^k = exp(−(S^k − min S)/λ) / Σ_j exp(−(S^j − min S)/λ),   ū ← ū + Σ_k w^k ε^k,

with temperature λ; ū_0 is applied and ū is shifted by one step. Beside the K Gaussian
samples, the sequences of an ancillary controller are weighted by the same softmin (Biased-MPPI,
Trevisan & Alonso-Mora 2024): a follower of the cost-to-go's steepest descent at three speeds,
which proposes what the cloud round ū cannot reach (turning round, slowing into a gap); it is
left out while moving obstacles are tracked, whose motion the static cost-to-go does not know. When the averaged sequence
would collide while the best sample does not, the best sample becomes the nominal sequence.
When the sequence followed still brings the robot onto a return of the current scan within the
braking distance of its first speed v, d_b = v·dt + v²/(2a) + ``brake_margin`` (a: the robot's
``max_accel``), the plan cannot
stay clear and the robot brakes: v = 0 over the whole sequence, its turn rates kept (a disc
turning on the spot sweeps nothing), and the next samples start from standstill — where every
sample enters the obstacle, their average does too, and it would otherwise be followed.
Everything is vectorised over samples and steps (float32 rollouts, channel-first (2, K, T)
inputs); the noise is the Box–Muller transform of uniforms from a generator seeded by ``seed``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ...core.params import Spec, param, params_model
from ...perception import MovingObstacles, ObstacleTracker
from ...planning.costmap import Costmap, CostmapConfig
from ..base import Controller, Observation, register
from ..field.potential import repulsive_potential
from .mppi_moving import moving_cost


def _collision(rho: np.ndarray) -> np.ndarray:
    """1{ρ < 0}(1 − ρ/5 cm): every step inside an obstacle, deeper is worse (a sample can
    still climb out)."""
    return np.where(rho < 0, 1.0 - rho / 0.05, 0.0)


@dataclass(frozen=True, eq=False, kw_only=True)
class MPPIInfo:
    """``controller.info`` of :class:`MPPI` at one step (states (m, m, rad))."""

    predicted: np.ndarray  # (T+1, 3) the nominal rollout, the robot's pose first
    best_sample_used: bool  # the averaged sequence would collide: the best sample replaced it
    braked: bool = False  # the plan entered an obstacle within the braking distance: v = 0
    best: np.ndarray  # (T+1, 3) the rollout of the lowest-cost sample
    samples: np.ndarray  # (k, T+1, 3) a few of the sampled rollouts (for plots)
    weights_ess: float  # effective sample size 1/Σ(w^k)² of the softmin weights
    cost: dict[str, float]  # the nominal sequence's cost: goal, obstacle, collision, effort, smooth


@params_model
class MPPIParams(Spec):
    samples: int = param(2000, "K: sampled input sequences per step", gt=0)
    time_steps: int = param(56, "T: steps of each rollout", gt=0)
    model_dt: float = param(0.05, "rollout step (s)", gt=0)
    temperature: float = param(0.3, "λ of the softmin weights", gt=0, tune=(0.05, 2.0),
                               log=True)
    gamma: float = param(0.015, "γ: weight of the path-integral control cost ūᵀΣ⁻¹ε", ge=0)
    std: tuple[float, float] = param((0.2, 0.4), "σ_v (m/s), σ_ω (rad/s) of the sampling noise")
    goal_weight: float = param(40.0, "w_g: mean goal cost along the rollout (1/m)", ge=0,
                               tune=(5.0, 150.0), log=True)
    terminal_weight: float = param(40.0, "w_T: goal cost at the rollout's end (1/m)", ge=0,
                                   tune=(5.0, 150.0), log=True)
    goal_cost: Literal["navigation", "euclidean"] = param(
        "navigation", "'navigation': cost-to-go (m) on the remembered occupancy grid; 'euclidean': ‖x − x_t‖"
    )
    obstacle_weight: float = param(1.0, "w_o of the repulsive potential", ge=0,
                                   tune=(0.1, 10.0), log=True)
    k_rep: float = param(0.05, "k_rep of U_rep = ½k_rep(1/ρ − 1/ρ_0)² (m²)", gt=0,
                         tune=(0.01, 0.5), log=True)
    rho_0: float = param(0.4, "distance of influence ρ_0 (m)", gt=0, tune=(0.2, 1.0))
    collision_cost: float = param(1000.0, "w_c: cost of every rollout step inside an obstacle", ge=0)
    effort_weight: float = param(0.01, "w_e of ‖u‖²", ge=0)
    smooth_weight: float = param(0.02, "w_s of ‖Δu‖² between rollout steps", ge=0,
                                 tune=(0.001, 0.2), log=True)
    resolution: float = param(0.05, "cell size (m) of the obstacle-distance grid", gt=0)
    plan_resolution: float = param(0.1, "cell size (m) of the cost-to-go grid", gt=0)
    lethal_cost: float = param(50.0, "cost per metre of the cost-to-go through a cell where the "
                               "disc would touch a remembered return (free cells: 1)", ge=1)
    replan_period: float = param(0.5, "the cost-to-go is recomputed from new returns at most "
                                 "this often (s); obstacle distances at every new return", ge=0)
    extent: float = param(4.0, "the grids cover the box of start and goal grown by this (m)", gt=0)
    track_moving: bool = param(
        True, "predict the discs tracked moving in the scans instead of remembering them, and "
        "clear remembered cells the scan sees through (mppi_moving)")
    moving_speed: float = param(0.1, "speed (m/s) from which a tracked disc counts as moving",
                                ge=0)
    inflation_radius: float = param(0.3, "ρ_inf: the cost-to-go's cells within this clearance "
                                    "(m) of a remembered return cost more", gt=0)
    inflation_weight: float = param(2.0, "w_inf: extra cost per metre of the cost-to-go at zero "
                                    "clearance, falling linearly to 0 at ρ_inf", ge=0)
    ancillary: bool = param(True, "add the sequences of ancillary controllers to the samples "
                            "(Biased-MPPI): following the cost-to-go at three speeds")
    ancillary_arcs: bool = param(False, "with ``ancillary``, also the 15 constant arcs")
    brake_margin: float = param(0.1, "the robot stops when the plan enters an obstacle within "
                                "its braking distance plus this (m)", ge=0)
    seed: int = param(0, "seed of the sampling noise")


@register
class MPPI(Controller):
    """Model predictive path integral control on the unicycle, scored on the range scan."""

    name = "mppi"
    summary = "MPPI (Williams et al. 2017; Navigation2's MPPI controller), sampled rollouts"
    Params = MPPIParams
    shared_costmap: Costmap | None = None  # set before reset to read a costmap shared with others

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        """Start a run: the noise generator seeded again, a zero nominal sequence, no memory."""
        super().reset(goal, robot)
        p = self.params
        self.rng = np.random.default_rng(p.seed)
        self.u_nom = np.zeros((p.time_steps, 2))
        self.u_prev = np.zeros(2)  # the last applied (v, ω), for the smoothness term
        self._t = 0.0
        self.costmap = Costmap.for_reader(self.costmap_config(), self.goal, self.shared_costmap)
        self._grid: np.ndarray | None = None  # remembered hits, obstacle-distance resolution
        self._origin = np.zeros(2)
        self._dist: np.ndarray | None = None  # distance (m) to the nearest remembered hit
        self._ctg: np.ndarray | None = None  # cost-to-go (m), planning resolution
        self._D = self._stage_field = self._terminal_field = np.zeros(0)  # the cost fields
        self._dirty = True
        self._descent_field, self._descent_of = np.zeros((0, 0)), None  # of this cost-to-go
        self._replans = 0
        self._fallbacks = 0
        self._brakes = 0
        self._tracker = ObstacleTracker()  # the brake's, to tell moving returns (track_moving off)
        self._refreshed_at = -np.inf
        self.tracker = ObstacleTracker(min_speed=p.moving_speed) if p.track_moving else None
        self.moving = MovingObstacles(np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), np.zeros(0, bool))

    def stats(self) -> dict[str, float]:
        return {"mppi_replans": self._replans, "mppi_best_sample_used": self._fallbacks,
                "mppi_brakes": self._brakes}

    # ---------------------------------------------------------------------------- memory
    def costmap_config(self) -> CostmapConfig:
        """The shared costmap's layers this controller reads (:mod:`sidestep.planning.costmap`):
        each return's own cell on ``resolution`` cells over the start–goal box grown by
        ``extent`` (fixed), cleared along the beams when tracking moving obstacles."""
        p = self.params
        return CostmapConfig(p.resolution, "fixed", p.extent, clearing=p.track_moving,
                             protect=2 * p.resolution)

    def remember(self, obs: Observation) -> None:
        """Fold the scan into the costmap (built once per step, :meth:`Costmap.update`): when
        tracking moving obstacles, the cells the scan sees through are cleared and the moving
        discs' returns left out (:mod:`.mppi_moving`)."""
        exclude = None
        if self.tracker is not None:
            self.moving = self.tracker.update(obs.scan, obs.pose, obs.t)
            exclude = self.moving.moving_hits
        cm = self.costmap.update(obs, exclude)
        self._grid = cm.grid.occupied.T  # indexed (x, y)
        self._origin = np.array(cm.grid.origin)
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
            i = np.minimum(np.arange(self._grid.shape[0]) // f, self._ctg.shape[0] - 1)
            j = np.minimum(np.arange(self._grid.shape[1]) // f, self._ctg.shape[1] - 1)
            return self._ctg[np.ix_(i, j)]
        cx = self._origin[0] + (np.arange(self._grid.shape[0]) + 0.5) * p.resolution
        cy = self._origin[1] + (np.arange(self._grid.shape[1]) + 0.5) * p.resolution
        return np.hypot(cx[:, None] - self.goal[0], cy[None, :] - self.goal[1])

    def _fields(self) -> None:
        """The state cost of a rollout step and of its end, per cell (flattened, float32):

            c(x) = w_g D(x)/T + w_o U_rep(ρ(x)) + w_c 1{ρ < 0}(1 − ρ/5 cm),   c_T(x) = w_T D(x),

        so that scoring K rollouts of T steps is one gather of K·T cells."""
        p = self.params
        D = self._D = self._goal_field()
        rho = self._dist - self.robot.radius
        stage = p.goal_weight * D / p.time_steps
        stage += p.obstacle_weight * repulsive_potential(rho, p.k_rep, p.rho_0)
        stage += p.collision_cost * _collision(rho)
        self._stage_field = stage.astype(np.float32).ravel()
        self._terminal_field = (p.terminal_weight * D).astype(np.float32).ravel()

    def _cost_to_go(self) -> np.ndarray:
        """Cost-to-go D (m) to the goal on the planning grid (``plan_resolution``; unknown space
        counts as free): Dijkstra on the 8-connected grid, a step between neighbours a and b
        costing its length times ½(c(a) + c(b)), with

            c = 1 + w_inf · max(0, 1 − ρ/ρ_inf)   where the disc clears every remembered
                                                return by ρ > 0 (ρ_inf: ``inflation_radius``,
                                                w_inf: ``inflation_weight``),
            c = ``lethal_cost``                  where it would touch one (ρ ≤ 0 at some fine
                                                cell of the cell),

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
        nx, ny = -(-self._dist.shape[0] // f), -(-self._dist.shape[1] // f)
        block = np.full((nx * f, ny * f), np.inf)
        block[: self._dist.shape[0], : self._dist.shape[1]] = self._dist
        d = block.reshape(nx, f, ny, f).min(axis=(1, 3))  # the least clearance in each cell
        res = p.resolution * f
        rho = d - self.robot.radius  # the disc's least clearance in the cell
        cost = 1.0 + p.inflation_weight * np.clip(1.0 - rho / p.inflation_radius, 0.0, 1.0)
        cost = np.where(rho > 0, cost, p.lethal_cost).ravel()
        ids = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, wts = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            a = ids[max(0, -dx):nx - max(0, dx), max(0, -dy):ny - max(0, dy)].ravel()
            b = ids[max(0, dx):nx + min(0, dx) or None, max(0, dy):ny + min(0, dy) or None].ravel()
            rows.append(a)
            cols.append(b)
            wts.append(res * np.hypot(dx, dy) * 0.5 * (cost[a] + cost[b]))
        r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
        g = coo_matrix((w, (r, c)), shape=(nx * ny, nx * ny)).tocsr()
        gi = np.clip(np.floor((self.goal - self._origin) / res).astype(int), 0, [nx - 1, ny - 1])
        return dijkstra(g, directed=False, indices=int(ids[gi[0], gi[1]])).reshape(nx, ny)

    def _descent(self) -> np.ndarray:
        """The direction (rad) of steepest descent of the cost-to-go at every planning cell: the
        bearing of its 8-neighbour with the least D (the goal's cell: toward the goal)."""
        D = self._ctg
        nx, ny = D.shape
        pad = np.pad(D, 1, constant_values=np.inf)
        moves = [(dx, dy) for dx in (-1, 0, 1) for dy in (-1, 0, 1) if dx or dy]
        nb = np.stack([pad[1 + dx:nx + 1 + dx, 1 + dy:ny + 1 + dy] for dx, dy in moves])
        nb = (nb - D[None]) / np.hypot(*np.array(moves).T)[:, None, None]  # slope of each move
        k = np.argmin(nb, axis=0)
        ang = np.arctan2(np.array(moves)[:, 1], np.array(moves)[:, 0])
        return ang[k]

    def ancillary(self, pose: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """The input sequences (2, A, T) of Biased-MPPI's ancillary controllers (Trevisan &
        Alonso-Mora 2024, "Biased-MPPI: informing sampling-based model predictive control by
        fusing ancillary controllers"), added to the K Gaussian samples and weighted with them
        by the same softmin: the importance sampler stays unbiased in the limit, and a good
        sequence the Gaussian cloud round ū cannot reach — turning round on the spot, slowing
        into a gap, following the cost-to-go round a trap — is there to be weighted.

        - **Follow the cost-to-go** at three speed caps (v_max, v_max/2, v_max/4): at every
          rollout step the heading error e to the steepest descent of D (:meth:`_descent`),
          ω = clip(k e, ±ω_max) with k = 2/s, v = v_cap · max(0, cos e)²  (turn on the spot
          when the descent lies behind).
        - **Arcs**: constant (v, ω) on the grid v ∈ {0, ½, 1}·v_max × ω ∈ {−1, −½, 0, ½, 1}·ω_max,
          the dynamic window's candidates held over the horizon."""
        p = self.params
        T, h = p.time_steps, p.model_dt
        seqs = []
        if p.goal_cost == "navigation" and self._ctg is not None:
            if self._descent_of is not self._ctg:
                self._descent_field, self._descent_of = self._descent(), self._ctg
            res = p.resolution * max(int(round(p.plan_resolution / p.resolution)), 1)
            caps = hi[0] * np.array([1.0, 0.5, 0.25])
            n = len(caps)
            x, y, th = np.full(n, pose[0]), np.full(n, pose[1]), np.full(n, pose[2])
            v = np.zeros((n, T))
            w = np.zeros((n, T))
            for t in range(T):
                want = self._lookup(self._descent_field, res, np.stack([x, y], -1))
                e = (want - th + np.pi) % (2 * np.pi) - np.pi
                w[:, t] = np.clip(2.0 * e, lo[1], hi[1])
                v[:, t] = np.clip(caps * np.maximum(np.cos(e), 0.0) ** 2, lo[0], hi[0])
                x = x + v[:, t] * h * np.cos(th)
                y = y + v[:, t] * h * np.sin(th)
                th = th + w[:, t] * h
            seqs.append(np.stack([v, w]))
        if p.ancillary_arcs:
            vg, wg = np.meshgrid([lo[0], 0.5 * (lo[0] + hi[0]), hi[0]],
                                 [lo[1], 0.5 * lo[1], 0.0, 0.5 * hi[1], hi[1]], indexing="ij")
            seqs.append(np.stack([np.repeat(vg.ravel()[:, None], T, axis=1),
                                  np.repeat(wg.ravel()[:, None], T, axis=1)]))  # (2, 15, T)
        return np.concatenate(seqs, axis=1) if seqs else np.zeros((2, 0, T))

    def _lookup(self, grid: np.ndarray, res: float, xy: np.ndarray) -> np.ndarray:
        idx = np.floor((xy - self._origin) / res).astype(np.intp)
        i = np.clip(idx[..., 0], 0, grid.shape[0] - 1)
        j = np.clip(idx[..., 1], 0, grid.shape[1] - 1)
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
        return self._lookup(self._dist, self.params.resolution, xy) - self.robot.radius

    # ----------------------------------------------------------------------------- rollout
    def rollout(self, pose: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Positions and headings (K, T+1, 3) of the unicycle under inputs u (K, T, 2)."""
        x, y, th = self._positions(pose, u[..., 0], u[..., 1], np.float64)
        z = np.zeros(u.shape[:1] + (1,))
        return np.stack([np.concatenate([z + pose[0], x], axis=1), np.concatenate([z + pose[1], y], axis=1),
                         np.concatenate([z + pose[2], th], axis=1)], axis=-1)

    def _positions(self, pose: np.ndarray, v: np.ndarray, w: np.ndarray, dtype: Any = np.float32) -> tuple:
        """x_t, y_t, θ_t for t = 1 … T (each (K, T)) under speeds v and turn rates ω (K, T):
        θ_t = θ_0 + Σ_{s<t} ω_s h,  p_t = p_0 + Σ_{s<t} v_s h (cos θ_s, sin θ_s)  (h = ``model_dt``)."""
        dt = self.params.model_dt
        wdt = w.astype(dtype) * dtype(dt)
        th = np.cumsum(wdt, axis=1)
        th += dtype(pose[2])
        heading = th - wdt  # θ_{t−1}, the heading of step t
        step = v.astype(dtype) * dtype(dt)
        x = np.cumsum(step * np.cos(heading), axis=1)
        y = np.cumsum(step * np.sin(heading), axis=1)
        x += dtype(pose[0])
        y += dtype(pose[1])
        return x, y, th

    def scores(self, traj: np.ndarray, u: np.ndarray, eps: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """S^k of every rollout (K,) from its states (K, T+1, ≥2), inputs and noise (K, T, 2),
        and its terms: the state costs sampled from the cost fields, effort, smoothness, control."""
        return self._scores(traj[:, 1:, 0], traj[:, 1:, 1], np.moveaxis(u, -1, 0), np.moveaxis(eps, -1, 0))

    def _scores(self, x: np.ndarray, y: np.ndarray, u: np.ndarray, eps: np.ndarray) -> tuple:
        """The same from positions (K, T) and channel-first inputs and noise (2, K, T)."""
        p = self.params
        cells = self._cells(x, y)
        sig_inv = 1.0 / np.square(np.asarray(p.std, dtype=float))
        du0 = u[:, :, 0] - self.u_prev[:, None]
        du = u[:, :, 1:] - u[:, :, :-1]
        terms = {
            "state": self._stage_field.take(cells).sum(axis=1, dtype=np.float64),
            "terminal": self._terminal_field.take(cells[:, -1]).astype(np.float64),
            "effort": p.effort_weight * np.einsum("ckt,ckt->k", u, u),
            "smooth": p.smooth_weight * (np.einsum("ckt,ckt->k", du, du) + np.einsum("ck,ck->k", du0, du0)),
            "control": np.einsum("ckt,ct->k", eps, p.gamma * self.u_nom.T * sig_inv[:, None]),
            "moving": moving_cost(x, y, p.model_dt, self.moving, self.robot.radius, p.k_rep,
                                  p.rho_0, p.obstacle_weight, p.collision_cost),
        }
        return sum(terms.values()), terms

    def noise(self, K: int, T: int) -> np.ndarray:
        """ε (2, K, T), ε_c ~ N(0, σ_c²): the Box–Muller transform of the generator's uniforms,
        r = √(−2 ln(1 − a)), (r cos 2πb, r sin 2πb) (float32)."""
        a, b = self.rng.random((2, K * T), dtype=np.float32)
        r = np.sqrt(np.float32(-2.0) * np.log1p(-a))
        b *= np.float32(2 * np.pi)
        sd = np.asarray(self.params.std, dtype=np.float32)
        return np.stack([(r * sd[0]) * np.cos(b), (r * sd[1]) * np.sin(b)]).reshape(2, K, T)

    def cost_terms(self, traj: np.ndarray, u: np.ndarray) -> dict[str, float]:
        """The state cost of one rollout (T+1, 3) split into goal, obstacle and collision, read
        from D and ρ directly (for ``info``; the same values as the cost fields)."""
        p = self.params
        xy = traj[None, 1:, :2]
        D = self._D.ravel()[self._cells(xy[..., 0], xy[..., 1])]
        rho = self._clearance(xy)
        du = np.diff(u, axis=0, prepend=self.u_prev[None])
        return {
            "goal": float(p.goal_weight * D.mean() + p.terminal_weight * D[0, -1]),
            "obstacle": float(p.obstacle_weight * repulsive_potential(rho, p.k_rep, p.rho_0).sum()),
            "collision": float(p.collision_cost * _collision(rho).sum()),
            "effort": float(p.effort_weight * np.sum(u * u)),
            "smooth": float(p.smooth_weight * np.sum(du * du)),
        }

    def _must_brake(self, traj: np.ndarray, hits: np.ndarray, v: float, dt: float) -> bool:
        """The rollout (states (T+1, ≥2)) brings the robot's disc onto a return of the current
        scan (``hits`` (N, 2), world frame) within the braking distance d_b = v·dt + v²/(2a) +
        ``brake_margin`` of its speed v (a: the robot's ``max_accel``): a plan that cannot stay
        clear brakes. The current scan, not the memory, which keeps the trail of a moving
        obstacle, and its static returns only (those of tracked moving obstacles left out:
        stopping in their path does not keep them away); later contacts are left to the next replanning, which starts from a state
        where braking is still possible."""
        if not len(hits) or v <= 0:
            return False
        a = float(getattr(self.dynamics, "max_accel", np.inf))
        d_b = v * dt + (v * v / (2 * a) if np.isfinite(a) else 0.0) + self.params.brake_margin
        steps = int(np.ceil(d_b / max(v * self.params.model_dt, 1e-9))) + 1
        xy = traj[: steps + 1, :2]
        d = np.hypot(xy[:, None, 0] - hits[None, :, 0], xy[:, None, 1] - hits[None, :, 1])
        return bool(d.min() < self.robot.radius)

    def compute(self, obs: Observation) -> np.ndarray:
        if obs.scan is None:
            raise ValueError("mppi needs a RangeFinder scan")
        p = self.params
        d = self.dynamics
        lo = np.array([float(getattr(d, "min_speed", 0.0)), -float(getattr(d, "max_omega", 2.0))])
        hi = np.array([float(getattr(d, "max_speed", 1.0)), float(getattr(d, "max_omega", 2.0))])
        self.u_prev = np.asarray(obs.velocity, dtype=float)[:2]
        self._t = obs.t
        self.remember(obs)
        if self._dist is None or self._dirty:
            self._refresh(replan=obs.t - self._refreshed_at >= p.replan_period - 1e-9)

        K, T = p.samples, p.time_steps
        u_nom = self.u_nom.T[:, None, :]  # (2, 1, T)
        u = u_nom + self.noise(K, T)  # (2, K, T), channel first
        if p.ancillary and not len(self.moving):
            u = np.concatenate([u, self.ancillary(obs.pose, lo, hi).astype(u.dtype)], axis=1)
        for c in range(2):
            np.clip(u[c], lo[c], hi[c], out=u[c])
        eps = u - u_nom  # the noise actually applied, after saturation
        x, y, _ = self._positions(obs.pose, u[0], u[1])
        S, terms = self._scores(x, y, u, eps)
        w = np.exp(-(S - S.min()) / p.temperature)
        w /= w.sum()
        self.u_nom = np.clip(self.u_nom + np.einsum("k,ckt->tc", w, eps), lo, hi)
        best = int(np.argmin(S))
        u_best = u[:, best].T.copy()  # (T, 2)
        best_traj = self.rollout(obs.pose, u_best[None])[0]
        nominal = self.rollout(obs.pose, self.u_nom[None])
        rho_nom = self._clearance(nominal[0, 1:, :2])
        rho_best = self._clearance(best_traj[1:, :2])
        fell_back = bool(np.any(rho_nom < 0) and np.all(rho_best >= 0))
        if fell_back:  # the average of safe samples can be unsafe: take the best sample instead
            self.u_nom = u_best
            nominal = best_traj[None]
            rho_nom = rho_best
            self._fallbacks += 1
        hits = obs.scan.points(obs.pose)
        # the returns of tracked moving obstacles: from this step's tracks where the memory
        # already tracks them (remember), else from the brake's own tracker
        moving = (self.moving if self.tracker is not None
                  else self._tracker.update(obs.scan, obs.pose, obs.t)).moving_hits
        braked = self._must_brake(nominal[0], hits[~moving] if len(moving) == len(hits) else hits,
                                  abs(float(self.u_nom[0, 0])), obs.dt)
        if braked:  # the plan enters an obstacle before the robot could stop: stop, turn on
            self.u_nom[:, 0] = 0.0  # the spot as planned, and sample again from standstill
            nominal = self.rollout(obs.pose, self.u_nom[None])
            self._brakes += 1
        u0 = self.u_nom[0].copy()
        sub = slice(None, None, max(K // 50, 1))
        self.info = MPPIInfo(
            predicted=nominal[0],
            best_sample_used=fell_back,
            braked=braked,
            best=best_traj,
            samples=self.rollout(obs.pose, np.moveaxis(u[:, sub], 0, -1)),
            weights_ess=float(1.0 / np.sum(w**2)),
            cost=self.cost_terms(nominal[0], self.u_nom),
        )
        self.u_nom = np.vstack([self.u_nom[1:], self.u_nom[-1:]])
        return self.drive(obs, float(u0[0]), float(u0[1]))
