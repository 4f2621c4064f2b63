"""Potential-field model-predictive control (Mitjans 2014, the paper appended to the report).

Discrete-time MPC (paper eqs. 8–12) over the unicycle x(k+1) = f(x(k), u(k)) (eq. 24), discretised
exactly (an arc of constant v, ω) or with RK4 at the controller's own ``step`` h:

    min_u  V(x, u) = Σ_{i=1..N} [ w_g ‖x_i − x_t‖² + β U_rep(x_i) ]              (eq. 21)
                     + Σ_{i=0..N−1} [ ‖u_i‖²_R + ‖u_i − u_{i−1}‖²_S ] + m(x_N)
    s.t.   x_0 = x̂,  x_{i+1} = f(x_i, u_i),  u_i ∈ U                              (eq. 12)

with U_rep = Σ_j ½ k_rep (1/ρ_j − 1/ρ_0)² for ρ_j ≤ ρ_0 (eq. 5), ρ_j the distance from the
robot's boundary grown by ``clearance`` (the least clearance the robot keeps beyond its radius)
to obstacle j — the repulsive field as the soft constraint β I(x) of eq. 19 —
continued along its tangent below ρ_j = 5 mm, so that the solvers see a smooth, bounded cost
inside an obstacle too (the potential field's own U_rep, :mod:`..field.potential`).
The stage cost is charged on the predicted states x_1 … x_N: on x_0 it is a constant (the paper
writes i = 0 … N−1 for the same N terms). The paper's terminal cost is m = 0; ``terminal_weight``
adds m = w_N ‖x_N − x_t‖². With N = 1, R = S = 0, w_g = k_att/2, β = 1 and a small step on a
single integrator, x_1 − x_0 ∝ −∇(U_att + U_rep): the first move of the potential field (eq. 20).
With N > 1 the predicted path can leave the basin where −∇U_t = 0 (eqs. 22, 23).

The obstacles of the repulsion are points q_j, each a small disc: the closest point of every
obstacle from a ``ProximitySensor`` (``obstacles: proximity``, the field the potential field uses),
or, as the paper proposes for future work, a tiny round obstacle at every ``RangeFinder`` return
(``obstacles: scan``). They are held fixed over the horizon and renewed at every call. A
proximity sensor sees one point per obstacle, so of a concave obstacle (a U the robot has
entered) the problem would hold one wall and the plan would run through the others: the points
seen over the last ``memory`` s are remembered (one per 5 cm cell) and the slots are filled by
direction — the closest point in each of ``max_obstacles`` equal sectors around the robot, then
the closest of the rest (``memory: 0`` gives the latest reading, closest first).

``mpc_constrained`` replaces the repulsion by hard clearance constraints softened by a slack,
ρ_j(x_i) ≥ d_safe − s_i, s_i ≥ 0 (d_safe: ``clearance``, ρ_j from the robot's own radius), with
the exact penalty w_s (s_i + 10 s_i²) (Kerrigan &
Maciejowski, the paper's ref. [7]).

Each call is warm-started from the previous plan shifted by the elapsed time. A failed solve
(infeasible, iteration limit, non-finite) never raises: the controller follows the shifted
previous plan while it lasts, then stops; failures and fallbacks are counted in :meth:`stats`.
The repulsion is a soft constraint, so a solved plan (or the shifted one) may still enter an
obstacle: when it does within the braking distance d_b = v·dt + v²/(2a) + ``brake_margin`` of its
first speed v (a: the robot's ``max_accel``), checked against every obstacle disc, the robot
brakes (v = 0, the planned turn kept: a disc turns on the spot without sweeping anything).

Where the acceleration limits are held (``respect_accel``: by default the plant's, where it
declares them; ``true``: the tighter of the robot model's ``max_accel``, ``max_angular_accel``
and the plant's, everywhere), the plan's input rate is bounded by a = (v̇_max, ω̇_max),

    |u_0 − u_prev| ≤ a·dt  (the command, reached within the control period),
    |u_i − u_{i−1}| ≤ a·h  (i ≥ 1),

hard constraints of the NLP for IPOPT and the SQP solvers (whatever the formulation), the box of
each input around the one before it for ``ddp`` (:mod:`.ddp`); fatrop's stage structure cannot
couple u_i to u_{i−1} and holds none. The rate weight S stays the cost it was.

With a ``time_budget`` (s) the solve is anytime: ``ddp`` begins no iteration past the deadline
and returns the iterate reached (its accepted steps only decrease the cost, so it is the best
so far), IPOPT stops at its ``max_wall_time`` (the iterate kept in the cost formulation, whose
only constraints are the input boxes), and no restart begins past the deadline.

The problem is :mod:`.problem`, transcribed for IPOPT and its kin by :mod:`.ipopt` and for the
Riccati–Newton method by :mod:`.ddp`; the obstacles are gathered by :mod:`.obstacles`, the warm
starts are :mod:`.plans`; the solves, their restarts and fallbacks are :mod:`.mpc_solve`, the
decision vector's layout :mod:`.mpc_layout`, the parameters :mod:`.mpc_params`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...core.errors import require
from ...robot.dynamics import SingleIntegrator
from ..base import Controller, Observation, register
from ..latency import Compensation, held_accel
from . import plans
from .mpc_layout import VectorLayout
from .mpc_params import MPCConstrainedParams, MPCInfo, MPCParams
from .mpc_solve import _GOOD as _GOOD
from .mpc_solve import Solving
from .obstacles import PointMemory, disc_obstacles, polygon_obstacles, sectors, slots
from .problem import OcpParameters

_STOP = np.zeros(2)


@register
class MPC(Solving, VectorLayout, Controller):
    """Potential-field MPC: the repulsion is a soft constraint in the stage cost (paper eq. 21)."""

    name = "mpc"
    summary = "potential-field MPC (CasADi): horizon N > 1 escapes the potential field's traps"
    Params = MPCParams
    formulation = "cost"

    def __init__(self, params: Any = None, **overrides: Any) -> None:
        super().__init__(params, **overrides)
        require("casadi", "mpc", f"controller {self.name!r}")  # now, not at the first solve
        # the solvers depend on the parameters only: they are built (and cached, per problem
        # shape) at the first solve; the run state is created by reset

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({self.params.obstacles})  # "map", "proximity" or "scan"

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        """Start a run: no previous plan, no multipliers, the counters at zero."""
        super().reset(goal, robot)
        self._plan_u: np.ndarray | None = None  # (N, n_u) last accepted input sequence
        self._plan_age = 0.0  # s since that plan was computed
        self._lam: tuple[np.ndarray, np.ndarray] | None = None
        self._counts = {
            "solves": 0,
            "failures": 0,
            "fallback_shifted": 0,
            "fallback_stop": 0,
            "restarts": 0,
            "brakes": 0,
        }
        self._iters = 0
        self._solve_s: list[float] = []
        self._memory = PointMemory(self.params.memory)
        self._points = (np.zeros((0, 2)), np.zeros(0))  # every obstacle disc of this call
        self.compensation = Compensation(self.params.latency_compensation)

    def stats(self) -> dict[str, float]:
        c = self._counts
        n = max(c["solves"], 1)
        return {
            "mpc_solves": c["solves"],
            "mpc_failures": c["failures"],
            "mpc_fallback_shifted": c["fallback_shifted"],
            "mpc_fallback_stop": c["fallback_stop"],
            "mpc_restarts": c["restarts"],
            "mpc_brakes": c["brakes"],
            "mpc_mean_iterations": self._iters / n,
            "mpc_solve_ms_median": float(np.median(self._solve_s) * 1e3)
            if self._solve_s
            else float("nan"),
        }

    # ------------------------------------------------------------------------------ model
    @property
    def model(self) -> str:
        return "single_integrator" if isinstance(self.dynamics, SingleIntegrator) else "unicycle"

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Input bounds: (v_min, −ω_max), (v_max, ω_max) or, holonomic, the box of ‖u‖ ≤ v_max."""
        p, d = self.params, self.dynamics
        v_max = p.v_max if p.v_max is not None else float(getattr(d, "max_speed", 1.0))
        if self.model == "single_integrator":
            return np.array([-v_max, -v_max]), np.array([v_max, v_max])
        v_min = p.v_min if p.v_min is not None else float(getattr(d, "min_speed", 0.0))
        w_max = p.omega_max if p.omega_max is not None else float(getattr(d, "max_omega", 2.0))
        return np.array([v_min, -w_max]), np.array([v_max, w_max])

    def predict(self, x0: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Roll the prediction model out over the input sequence u (N, 2): states (N+1, 3), the
        unicycle by exact arcs of constant (v, ω), the heading unwrapped as in the NLP."""
        return plans.rollout(x0, u, self.params.step, self.model == "single_integrator")

    # -------------------------------------------------------------------------- obstacles
    def obstacle_points(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """Disc obstacles: centres q_j (J, 2, world frame) and radii (m), closest first, at most
        ``max_obstacles`` (the robot's radius not included)."""
        p = self.params
        if p.obstacles == "map" or p.memory <= 0:
            q, r = disc_obstacles(obs, p.obstacles, p.disc_radius, p.max_obstacles)
            self._points = (q, r)
            return q, r
        q_now, r_now = disc_obstacles(obs, p.obstacles, p.disc_radius, 1 << 30)
        q, r = self._memory.update(q_now, r_now, obs.t)
        # the braking test reads the memory and this reading's every point: the memory keeps
        # one point per cell, and the returns it drops can lie up to a cell's diagonal nearer
        self._points = (np.vstack([q, q_now]), np.concatenate([r, r_now])) if len(q_now) else (q, r)
        pick = sectors(obs.pose, q, r, self.grown_radius, p.max_obstacles)
        return q[pick], r[pick]

    def _enters_soon(self, obs: Observation, us: np.ndarray) -> bool:
        """The plan's disc enters an obstacle disc before it has covered the braking distance
        d_b = v·dt + v²/(2a) + ``brake_margin`` of its first speed v (a: the robot's
        ``max_accel``): a plan that cannot stay clear brakes (:func:`.plans.enters_within`)."""
        holonomic = self.model == "single_integrator"
        v = float(np.hypot(*us[0])) if holonomic else abs(float(us[0, 0]))
        a = float(getattr(self.dynamics, "max_accel", np.inf))
        d_b = v * obs.dt + (v * v / (2 * a) if np.isfinite(a) else 0.0) + self.params.brake_margin
        q, r = self._points
        return plans.enters_within(
            obs.pose, us, self.params.step, holonomic, q, r, self.robot.radius, d_b
        )

    def obstacle_polygons(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        """Polygon obstacles of the known map: edges (P, E, 4) as (a_x, a_y, b_x, b_y) and
        margins (P,), the closest ``max_polygons`` polygons and of each its closest edges."""
        p = self.params
        return polygon_obstacles(obs, p.obstacles, p.max_polygons, p.max_edges)

    @property
    def grown_radius(self) -> float:
        """The radius (m) the problem's clearances ρ_j are measured from: the robot's grown by
        ``clearance`` where the repulsion is a cost (U_rep, and its range ρ_0, start at the
        margin), the robot's alone where ``clearance`` is the constraint's d_safe."""
        grow = self.params.clearance if self.formulation == "cost" else 0.0
        return float(self.robot.radius + grow)

    # ------------------------------------------------------------------------- problem
    def _slots_needed(
        self, q: np.ndarray, r_disc: np.ndarray, pose: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> int:
        """Disc slots that can matter over the horizon, in steps of 8 (at most ``max_obstacles``).
        Every predicted point lies within the reach N·h·max|v| of the pose, so a disc whose
        clearance from the pose exceeds ρ_0 + reach adds nothing to the cost nor to its
        derivatives anywhere the plan can go; the discs come closest first."""
        p = self.params
        reach = p.horizon * p.step * max(abs(lo[0]), abs(hi[0]))
        rho = np.hypot(q[:, 0] - pose[0], q[:, 1] - pose[1]) - r_disc - self.grown_radius
        n = int(np.count_nonzero(~(rho >= p.rho_0 + reach)))  # NaN counts as relevant
        return int(min(p.max_obstacles, 8 * max(1, -(-n // 8))))

    def _parameters(
        self,
        obs: Observation,
        ocp: Any,
        q: np.ndarray,
        r_disc: np.ndarray,
        segs: np.ndarray,
        margins: np.ndarray,
        v_max: float,
    ) -> OcpParameters:
        """The problem's parameters for this call: the pose, the goal, the previous input, the
        obstacles in the problem's slots and the weights."""
        s = ocp.shape
        q_s, r_s, seg_s, rp_s = slots(
            obs.pose,
            self.grown_radius,
            q,
            r_disc,
            segs,
            margins,
            s.n_obstacles,
            s.n_polygons,
            self.params.max_edges,
        )
        u_prev = np.asarray(obs.velocity, dtype=float)[:2]
        if self.model == "single_integrator":
            u_prev = np.zeros(2) if self._plan_u is None else self._plan_u[0]
        x_hat = np.asarray(obs.pose, dtype=float)[:3]
        return OcpParameters(x_hat, self.goal, u_prev, q_s, r_s, seg_s, rp_s, self._weights(v_max))

    def compute(self, obs: Observation) -> np.ndarray:
        """The first input of the plan from the state the command will act on (``obs``
        predicted over the plant's declared latency, :mod:`..latency`; a unicycle's)."""
        seen = obs
        if self.model == "unicycle":
            obs = self.compensation.predict(obs, self.dynamics)
        budget = self.params.time_budget
        self._deadline = None if budget is None else time.perf_counter() + budget
        lo, hi = self.bounds()
        p = self.params
        held = held_accel(self.dynamics, obs.plant, p.respect_accel)
        self._rate_bound: np.ndarray | None = None
        if held is not None and self.model == "unicycle":  # a Δt_0 = dt, then the step h
            dts = np.r_[obs.dt, np.full(p.horizon - 1, p.step)]
            self._rate_bound = dts[:, None] * np.array(held)[None, :]
        q, r_disc = self.obstacle_points(obs)
        ocp = self._ocp(self._slots_needed(q, r_disc, obs.pose, lo, hi))
        segs, margins = self.obstacle_polygons(obs)
        params = self._parameters(obs, ocp, q, r_disc, segs, margins, hi[0])
        x_hat, par = params.x_hat, params.pack()

        shifted = plans.shifted(self._plan_u, self._plan_age + obs.dt, p.horizon, p.step)
        guess = (
            shifted
            if shifted is not None
            else plans.cold_start(
                obs.pose, self.goal, p.horizon, p.step, lo, hi, self.model == "single_integrator"
            )
        )
        u_guess = np.clip(guess, lo, hi)

        t0 = time.perf_counter()
        lam0 = self._lam if shifted is not None else None
        r, iters, restarts = self._solve_with_restarts(ocp, x_hat, u_guess, par, lo, hi, lam0)
        solve_s = time.perf_counter() - t0
        self._counts["solves"] += 1
        self._counts["restarts"] += restarts
        self._iters += iters
        self._solve_s.append(solve_s)

        xs, us, terms, fallback = self._plan(obs, ocp, r, par, shifted, x_hat)
        if fallback != "stop" and self._enters_soon(obs, us):
            us = us.copy()
            us[:, 0] = 0.0  # stop; a unicycle keeps its planned turn (a disc turns on the spot)
            if self.model == "single_integrator":
                us[:] = 0.0
            xs, fallback = self.predict(x_hat, us), "brake"
            self._counts["brakes"] += 1
        names = ("goal", "repulsion", "input", "rate", "terminal", "slack")
        self.info = MPCInfo(
            predicted=xs,
            inputs=us,
            cost=dict(zip(names, terms)),
            status=r.status,
            success=r.ok,
            fallback=fallback,
            iterations=iters,
            restarts=restarts,
            solve_time=solve_s,
            obstacle_points=q,
            obstacle_radii=r_disc,
            obstacle_edges=segs,
        )
        u0 = us[0]
        if self.model == "single_integrator":
            return self.dynamics.clip(u0)
        cmd = self.drive(obs, float(u0[0]), float(u0[1]))
        self.compensation.record(seen, cmd)
        return cmd


@register
class MPCConstrained(MPC):
    """Potential-field MPC with clearance as slack-softened hard constraints, not a cost."""

    name = "mpc_constrained"
    summary = "MPC with clearance constraints ρ_j(x_i) ≥ d_safe − s_i (CasADi, IPOPT)"
    Params = MPCConstrainedParams
    formulation = "constraint"
