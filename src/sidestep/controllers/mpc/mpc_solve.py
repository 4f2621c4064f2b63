"""The solves of the potential-field MPC (:class:`~.mpc.MPC`): the solver of each problem shape
(built at the first solve and cached, :mod:`.ipopt` or :mod:`.ddp`), one solve from a guess that
never raises, the restarts from the detour guesses (:func:`.plans.detours`) where the warm-started
solve stalls, fails, enters an obstacle or stops at a saddle point, and the fallback when no plan
is usable: the shifted previous plan while it lasts, then a stop."""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np

from . import codegen, ddp, ipopt, plans
from .problem import OcpShape, OcpWeights, SolveResult

if TYPE_CHECKING:
    from ..base import Observation
    from .mpc_params import MPCParams

_GOOD = {"Solve_Succeeded", "Solved_To_Acceptable_Level", "success", "Success"}
# IPOPT stopped by its max_wall_time (a time budget): its iterate is usable where only the
# input boxes bind it (the cost formulation), not where clearance constraints may be violated
_OUT_OF_TIME = "Maximum_WallTime_Exceeded"


class Solving:
    """The solver, the solves and their fallbacks of :class:`~.mpc.MPC` (a part of it: it reads
    the controller's parameters, its model, bounds and prediction, its decision-vector layout
    (:class:`~.mpc_layout.VectorLayout`) and keeps its plan, multipliers and counters)."""

    if TYPE_CHECKING:
        params: MPCParams
        formulation: str
        goal: np.ndarray
        _plan_u: np.ndarray | None
        _plan_age: float
        _lam: tuple[np.ndarray, np.ndarray] | None
        _counts: dict[str, int]

        @property
        def model(self) -> str: ...

        def bounds(self) -> tuple[np.ndarray, np.ndarray]: ...

        def predict(self, x0: np.ndarray, u: np.ndarray) -> np.ndarray: ...

        def _pack(self, ocp: Any, xs: np.ndarray, us: np.ndarray) -> np.ndarray: ...

        def _unpack(self, ocp: Any, w: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

        def _box(
            self, ocp: Any, lo: np.ndarray, hi: np.ndarray
        ) -> tuple[np.ndarray, np.ndarray]: ...

    def _ocp(self, n_slots: int | None = None) -> Any:
        """The (cached) solver of this problem shape, with ``n_slots`` disc slots (default
        ``max_obstacles``)."""
        p = self.params
        cache = getattr(self, "_ocps", None)
        if cache is None or cache[0] is not p:  # one table per parameter object
            fresh: tuple[Any, dict[Any, Any]] = (p, {})
            cache = self._ocps = fresh
        rated = getattr(self, "_rate_bound", None) is not None
        key = (n_slots, self.model, rated)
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
            # a time budget bounds IPOPT's wall time (ddp checks the deadline itself)
            options=(("max_wall_time", p.time_budget),)
            if p.time_budget is not None and solver == "ipopt"
            else (),
            jit=solver == "ddp" and self._jit(),
            # the input-rate bounds as constraints of the NLP (ddp bounds each input around the
            # one before it itself; fatrop's stages cannot couple u_i to u_{i−1})
            rate_limited=rated and solver not in ("ddp", "fatrop"),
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
            # d_safe of the constraints; the cost formulation grows the radius instead
            safety_distance=p.clearance if self.formulation == "constraint" else 0.0,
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
            return ocp.solve(
                u_guess,
                par,
                lo,
                hi,
                p.max_iter,
                p.tol,
                getattr(self, "_deadline", None),
                getattr(self, "_rate_bound", None),
            )
        w0 = self._pack(ocp, self.predict(x_hat, u_guess), u_guess)
        lbx, ubx = self._box(ocp, lo, hi)
        lbg, ubg = ocp.rate_bounds(getattr(self, "_rate_bound", None))
        args: dict[str, Any] = {
            "x0": w0,
            "p": par,
            "lbx": lbx,
            "ubx": ubx,
            "lbg": lbg,
            "ubg": ubg,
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
        good = _GOOD | ({_OUT_OF_TIME} if self.formulation == "cost" else set())
        ok = (bool(st.get("success", False)) or status in good) and bool(np.all(np.isfinite(w)))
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
            deadline = getattr(self, "_deadline", None)
            for guess in plans.detours(
                x_hat,
                self.goal,
                p.horizon,
                lo,
                hi,
                self.model == "single_integrator",
                p.solver == "ddp",
            ):
                if deadline is not None and time.perf_counter() >= deadline:
                    break  # out of time: the best plan so far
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


__all__ = ["Solving"]
