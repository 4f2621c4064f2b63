"""Potential-field model-predictive control (Mitjans 2014, the paper appended to the report).

Discrete-time MPC (paper eqs. 8–12) over the unicycle x(k+1) = f(x(k), u(k)) (eq. 24), discretised
exactly (an arc of constant v, ω) or with RK4 at the controller's own ``step`` h:

    min_u  V(x, u) = Σ_{i=1..N} [ w_g ‖x_i − x_t‖² + β U_rep(x_i) ]              (eq. 21)
                     + Σ_{i=0..N−1} [ ‖u_i‖²_R + ‖u_i − u_{i−1}‖²_S ] + m(x_N)
    s.t.   x_0 = x̂,  x_{i+1} = f(x_i, u_i),  u_i ∈ U                              (eq. 12)

with U_rep = Σ_j ½ k_rep (1/ρ_j − 1/ρ_0)² for ρ_j ≤ ρ_0 (eq. 5), ρ_j the distance from the
robot's boundary to obstacle j — the repulsive field as the soft constraint β I(x) of eq. 19 —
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
ρ_j(x_i) ≥ d_safe − s_i, s_i ≥ 0, with the exact penalty w_s (s_i + 10 s_i²) (Kerrigan &
Maciejowski, the paper's ref. [7]).

Each call is warm-started from the previous plan shifted by the elapsed time. A failed solve
(infeasible, iteration limit, non-finite) never raises: the controller follows the shifted
previous plan while it lasts, then stops; failures and fallbacks are counted in :meth:`stats`.
The repulsion is a soft constraint, so a solved plan (or the shifted one) may still enter an
obstacle: when it does within the braking distance d_b = v·dt + v²/(2a) + ``brake_margin`` of its
first speed v (a: the robot's ``max_accel``), checked against every obstacle disc, the robot
brakes (v = 0, the planned turn kept: a disc turns on the spot without sweeping anything).

The problem is :mod:`.problem`, transcribed for IPOPT and its kin by :mod:`.ipopt` and for the
Riccati–Newton method by :mod:`.ddp`; the obstacles are gathered by :mod:`.obstacles`, the warm
starts are :mod:`.plans`.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...core.errors import require
from ...robot.dynamics import SingleIntegrator
from ..base import Controller, Observation, register
from . import codegen, ddp, ipopt, plans
from .mpc_layout import VectorLayout
from .mpc_params import MPCConstrainedParams, MPCInfo, MPCParams
from .obstacles import PointMemory, disc_obstacles, polygon_obstacles, sectors, slots
from .problem import OcpParameters, OcpShape, OcpWeights, SolveResult

_STOP = np.zeros(2)
_GOOD = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "success", "Success"}


@register
class MPC(VectorLayout, Controller):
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
        pick = sectors(obs.pose, q, r, self.robot.radius, p.max_obstacles)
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

    # ------------------------------------------------------------------------------ solve
    def _ocp(self, n_slots: int | None = None) -> Any:
        """The (cached) solver of this problem shape, with ``n_slots`` disc slots (default
        ``max_obstacles``)."""
        p = self.params
        cache = getattr(self, "_ocps", None)
        if cache is None or cache[0] is not p:  # one table per parameter object
            fresh: tuple[Any, dict[Any, Any]] = (p, {})
            cache = self._ocps = fresh
        key = (n_slots, self.model)
        if key in cache[1]:
            return cache[1][key]
        solver = p.solver if self.formulation == "cost" else "ipopt"
        if solver == "ddp" and self.model != "unicycle":
            solver = "ipopt"  # the holonomic model's ‖u‖ ≤ v_max is not a box
        M = p.max_obstacles if n_slots is None or solver != "ddp" else n_slots
        shape = OcpShape(
            p.horizon,
            p.step,
            M,
            self.model,
            p.integrator,
            self.formulation,
            solver,
            p.max_iter,
            p.tol,
            p.substeps,
            p.max_polygons if p.obstacles == "map" else 0,
            p.max_edges,
            jit=solver == "ddp" and self._jit(),
        )
        ocp = cache[1][key] = ddp.get(shape) if solver == "ddp" else ipopt.get(shape)
        return ocp

    def _jit(self) -> bool:
        """Whether ddp compiles: ``jit``, or where it is None whether a compiler is found
        (looked up once per controller)."""
        if self.params.jit is not None:
            return self.params.jit
        if getattr(self, "_jit_default", None) is None:
            self._jit_default = codegen.default_on()
        return self._jit_default

    def _weights(self, v_max: float) -> OcpWeights:
        p = self.params
        cached = getattr(self, "_weights_of", None)  # (parameters, v_max, weights)
        if cached is not None and cached[0] is p and cached[1] == v_max:
            return cached[2]
        w = OcpWeights(
            goal_weight=p.goal_weight,
            beta=p.beta,
            k_rep=p.k_rep,
            rho_0=p.rho_0,
            input_weight_v=p.input_weight[0],
            input_weight_w=p.input_weight[1],
            rate_weight_v=p.rate_weight[0],
            rate_weight_w=p.rate_weight[1],
            terminal_weight=p.terminal_weight,
            safety_distance=getattr(p, "safety_distance", 0.0),
            slack_weight=getattr(p, "slack_weight", 0.0),
            v_max=v_max,
        )
        self._weights_of = (p, v_max, w)
        return w

    def _solve(
        self,
        ocp: Any,
        x_hat: np.ndarray,
        u_guess: np.ndarray,
        par: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        lam0: tuple[np.ndarray, np.ndarray] | None,
    ) -> SolveResult:
        """One solve from the inputs u_guess (N, 2) with the parameter vector ``par`` (and, for
        the interior point, the multipliers ``lam0``); never raises."""
        p = self.params
        if isinstance(ocp, ddp.Ddp):  # the Riccati-Newton solver: the inputs only, no multipliers
            return ocp.solve(u_guess, par, lo, hi, p.max_iter, p.tol)
        w0 = self._pack(ocp, self.predict(x_hat, u_guess), u_guess)
        lbx, ubx = self._box(ocp, lo, hi)
        args: dict[str, Any] = {
            "x0": w0,
            "p": par,
            "lbx": lbx,
            "ubx": ubx,
            "lbg": ocp.lbg,
            "ubg": ocp.ubg,
        }
        if lam0 is not None:
            args.update(lam_x0=lam0[0], lam_g0=lam0[1])
        try:
            sol = ocp.solver(**args)
        except RuntimeError as e:  # CasADi raises on a NaN in a function evaluation
            return SolveResult(False, f"exception: {e}".splitlines()[0][:120], 0, None, np.inf)
        st = ocp.solver.stats()
        status = str(st.get("return_status", "unknown"))
        w = np.asarray(sol["x"]).ravel()
        f = float(sol["f"])
        ok = (bool(st.get("success", False)) or status in _GOOD) and bool(np.all(np.isfinite(w)))
        ok = ok and np.isfinite(f)
        lam = (np.asarray(sol["lam_x"]).ravel(), np.asarray(sol["lam_g"]).ravel())
        return SolveResult(ok, status, int(st.get("iter_count", 0)), w, f, lam=lam)

    def _stalled(self, ocp: Any, w: np.ndarray | None, x_hat: np.ndarray) -> bool:
        """The plan ends no closer to the goal than ``progress`` times its reach."""
        assert w is not None, "called for a usable plan, which has a decision vector"
        p = self.params
        x_end = w[ocp.x_index(p.horizon)][:2]
        reach = self.bounds()[1][0] * p.horizon * p.step
        gain = np.linalg.norm(x_hat[:2] - self.goal) - np.linalg.norm(x_end - self.goal)
        return bool(gain < p.progress * reach)

    def _slots_needed(
        self, q: np.ndarray, r_disc: np.ndarray, pose: np.ndarray, lo: np.ndarray, hi: np.ndarray
    ) -> int:
        """Disc slots that can matter over the horizon, in steps of 8 (at most ``max_obstacles``).
        Every predicted point lies within the reach N·h·max|v| of the pose, so a disc whose
        clearance from the pose exceeds ρ_0 + reach adds nothing to the cost nor to its
        derivatives anywhere the plan can go; the discs come closest first."""
        p = self.params
        reach = p.horizon * p.step * max(abs(lo[0]), abs(hi[0]))
        rho = np.hypot(q[:, 0] - pose[0], q[:, 1] - pose[1]) - r_disc - self.robot.radius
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
            self.robot.radius,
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

    @staticmethod
    def _enters(r: SolveResult) -> bool:
        """The plan enters an obstacle: a cost point at clearance ρ < 0 (where the solver says)."""
        return bool(r.ok and r.clearance is not None and r.clearance < 0)

    def _solve_with_restarts(
        self,
        ocp: Any,
        x_hat: np.ndarray,
        u_guess: np.ndarray,
        par: np.ndarray,
        lo: np.ndarray,
        hi: np.ndarray,
        lam0: tuple[np.ndarray, np.ndarray] | None,
    ) -> tuple[SolveResult, int, int]:
        """The warm-started solve and, where it stalls, fails, enters an obstacle or is a saddle
        point, the detour guesses too; the best result, the iterations of all and the number of
        restarts."""
        best = self._solve(ocp, x_hat, u_guess, par, lo, hi, lam0)
        iters, restarts = best.iterations, 0
        # ddp, a Newton method, stops at the stationary point nearest its start: there a plan
        # that enters an obstacle or is a saddle point also calls for the restarts
        hits = self._enters(best)
        if self.params.restarts and (
            not best.ok
            or best.status == "saddle point"
            or hits
            or self._stalled(ocp, best.w, x_hat)
        ):
            # a symmetric, stalled or colliding plan is a local minimum: try turning guesses
            # as well; a plan that stays out of the obstacles beats one that does not, then
            # the cheaper one wins
            p = self.params
            for guess in plans.detours(
                x_hat,
                self.goal,
                p.horizon,
                lo,
                hi,
                self.model == "single_integrator",
                p.solver == "ddp",
            ):
                r = self._solve(ocp, x_hat, guess, par, lo, hi, None)
                restarts += 1
                if r.ok:
                    r_hits = self._enters(r)
                    if not best.ok or (r_hits, r.cost) < (hits, best.cost - 1e-9):
                        best, hits = r, r_hits
                iters += r.iterations
        return best, iters, restarts

    def _plan(
        self,
        obs: Observation,
        ocp: Any,
        r: SolveResult,
        par: np.ndarray,
        shifted: np.ndarray | None,
        x_hat: np.ndarray,
    ) -> tuple:
        """The plan to follow: the solution, or on a failure the shifted previous plan while it
        lasts, then a stop. States (N+1, 3), inputs (N, 2), the cost terms and the fallback."""
        if r.ok:
            assert r.w is not None, "a usable plan has a decision vector"
            xs, us = self._unpack(ocp, r.w)
            self._plan_u, self._plan_age = us.copy(), 0.0
            terms = r.terms if r.terms is not None else [float(t) for t in ocp.terms(r.w, par)]
            self._lam = r.lam
            return xs, us, terms, None
        self._counts["failures"] += 1
        self._lam = None
        if shifted is not None:
            fallback = "shifted"
            self._counts["fallback_shifted"] += 1
            us = shifted
            self._plan_age += obs.dt
        else:
            fallback = "stop"
            self._counts["fallback_stop"] += 1
            us = np.zeros((self.params.horizon, 2))
            self._plan_u = None
        return self.predict(x_hat, us), us, [float("nan")] * 6, fallback

    def compute(self, obs: Observation) -> np.ndarray:
        lo, hi = self.bounds()
        q, r_disc = self.obstacle_points(obs)
        ocp = self._ocp(self._slots_needed(q, r_disc, obs.pose, lo, hi))
        segs, margins = self.obstacle_polygons(obs)
        params = self._parameters(obs, ocp, q, r_disc, segs, margins, hi[0])
        x_hat, par = params.x_hat, params.pack()

        p = self.params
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
        return self.drive(obs, float(u0[0]), float(u0[1]))


@register
class MPCConstrained(MPC):
    """Potential-field MPC with clearance as slack-softened hard constraints, not a cost."""

    name = "mpc_constrained"
    summary = "MPC with clearance constraints ρ_j(x_i) ≥ d_safe − s_i (CasADi, IPOPT)"
    Params = MPCConstrainedParams
    formulation = "constraint"
