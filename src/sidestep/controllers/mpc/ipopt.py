"""The potential-field MPC as a CasADi NLP, solved by IPOPT (the default), fatrop or CasADi's
sqpmethod, built once per problem shape and cached.

Multiple shooting, the decision vector ordered stage by stage (x_0, u_0, x_1, u_1, …, x_N) and
the constraints as x_0 = x̂, then per stage its path constraints followed by the gap-closing
x_{k+1} = F(x_k, u_k), so that a structure-exploiting solver (fatrop) detects the OCP on its own.
The parameters are those of :class:`.problem.OcpParameters`.

CasADi is imported here only inside the builders; this module is loaded by the controllers
when they first solve.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..field.potential import repulsive_potential
from .problem import OcpParameters, OcpShape, polygon_clearance_ca, unicycle_step_ca

_CACHE: dict[OcpShape, Ocp] = {}


@dataclass
class Ocp:
    shape: OcpShape
    solver: Any
    n_x: int
    n_u: int
    n_w: int
    lbg: np.ndarray
    ubg: np.ndarray
    terms: Any  # casadi Function (w, p) -> the cost terms
    rate_rows: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))  # (N,)

    def rate_bounds(self, bound: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) with the input-rate rows of step i bounded by ±``bound`` [i] (N, 2) (None:
        unbounded)."""
        if not self.rate_rows.size:
            return self.lbg, self.ubg
        lbg, ubg = self.lbg.copy(), self.ubg.copy()
        b = np.full((len(self.rate_rows), 2), np.inf) if bound is None else bound
        for i, row in enumerate(self.rate_rows):
            lbg[row : row + 2], ubg[row : row + 2] = -b[i], b[i]
        return lbg, ubg

    def x_index(self, k: int) -> slice:
        s = k * (self.n_x + self.n_u)
        return slice(s, s + self.n_x)

    def u_index(self, k: int) -> slice:
        s = k * (self.n_x + self.n_u) + self.n_x
        return slice(s, s + self.n_u)


def get(shape: OcpShape) -> Ocp:
    """The (cached) solver for ``shape``."""
    if shape not in _CACHE:
        _CACHE[shape] = _build(shape)
    return _CACHE[shape]


@dataclass
class _Nlp:
    """The NLP as it is written: decision variables, constraints and their bounds, cost terms."""

    w: list = field(default_factory=list)
    g: list = field(default_factory=list)
    lbg: list = field(default_factory=list)
    ubg: list = field(default_factory=list)
    rate_rows: list = field(default_factory=list)  # the first row of each step's u_i − u_{i−1}
    J: dict = field(
        default_factory=lambda: dict.fromkeys(("goal", "rep", "input", "rate", "term", "slack"), 0)
    )

    def constrain(self, expr: Any, lo: float, hi: float, n: int) -> None:
        self.g.append(expr)
        self.lbg += [lo] * n
        self.ubg += [hi] * n


def _model(ca: Any, s: OcpShape) -> Any:
    """F(x, u): the discrete model over one step."""
    us = ca.SX.sym("u", 2)
    if s.model == "unicycle":
        xs = ca.SX.sym("x", 3)
        return ca.Function("F", [xs, us], [unicycle_step_ca(ca, s, xs, us)])
    x2 = ca.SX.sym("x", 2)
    return ca.Function("F", [x2, us], [x2 + s.step * us])  # exact for a single integrator


def _clearance(ca: Any, s: OcpShape, sym: OcpParameters, xk: Any) -> Any:
    """ρ_j(x): distance from the robot's boundary to every obstacle j (M + P,)."""
    M = s.n_obstacles
    d = sym.q_obs - ca.repmat(xk[:2], 1, M)
    rho = ca.sqrt(ca.sum1(d**2) + 1e-9).T - sym.r_obs
    if s.n_polygons == 0:
        return rho
    return ca.vertcat(rho, polygon_clearance_ca(ca, xk[:2], sym.seg, sym.r_poly, s.n_edges))


def _shooting(
    ca: Any, s: OcpShape, sym: OcpParameters, X: list, U: list, F: Any, nlp: _Nlp
) -> None:
    """x_0 = x̂, the gap-closing constraints, ‖u‖ ≤ v_max (holonomic), the input and rate costs,
    and where the shape is ``rate_limited`` the rows u_i − u_{i−1} (u_{−1} the previous input),
    bounded at each solve by ±a Δt_i (:meth:`Ocp.rate_bounds`)."""
    W, n_x = sym.weights, X[0].shape[0]
    for k in range(s.horizon):
        nlp.w += [X[k], U[k]]
        if k == 0:
            nlp.constrain(X[0] - sym.x_hat[:n_x], 0.0, 0.0, n_x)
        uk = U[k][:2]
        nlp.J["input"] += W.input_weight_v * uk[0] ** 2 + W.input_weight_w * uk[1] ** 2
        du = uk - (sym.u_prev if k == 0 else U[k - 1][:2])
        nlp.J["rate"] += W.rate_weight_v * du[0] ** 2 + W.rate_weight_w * du[1] ** 2
        if s.rate_limited:
            nlp.rate_rows.append(len(nlp.lbg))
            nlp.constrain(du, -np.inf, np.inf, 2)
        if s.model == "single_integrator":  # ‖u‖ ≤ v_max keeps the direction when saturated
            nlp.constrain(ca.sumsqr(uk) - W.v_max**2, -np.inf, 0.0, 1)
        nlp.constrain(X[k + 1] - F(X[k], uk), 0.0, 0.0, n_x)
    nlp.w.append(X[s.horizon])


def _chord_costs(ca: Any, s: OcpShape, sym: OcpParameters, X: list, U: list, nlp: _Nlp) -> None:
    """The stage cost on the predicted states x_1 … x_N (x_0 is fixed: its cost is a constant),
    averaged over S points along each chord so that a long step cannot jump an obstacle; with
    the "constraint" formulation the clearance constraints at the same points instead."""
    W, S, N = sym.weights, s.substeps, s.horizon
    for k in range(1, N + 1):
        for j in range(1, S + 1):
            xk = X[k - 1][:2] + (j / S) * (X[k][:2] - X[k - 1][:2])
            nlp.J["goal"] += W.goal_weight / S * ca.sumsqr(xk - sym.goal)
            if s.formulation == "cost":
                rep = repulsive_potential(_clearance(ca, s, sym, xk), W.k_rep, W.rho_0)
                nlp.J["rep"] += W.beta / S * ca.sum1(rep)
    if s.formulation == "constraint":
        # ρ_j(x) + s_k ≥ d_safe at the S chord points of step k, s_k ≥ 0 (bounds); not
        # stage-wise (x_{k+1} with u_k), so this formulation is solved with IPOPT
        for k in range(1, N + 1):
            nlp.J["slack"] += W.slack_weight * (U[k - 1][2] + 10 * U[k - 1][2] ** 2)
            for j in range(1, S + 1):
                xk = X[k - 1][:2] + (j / S) * (X[k][:2] - X[k - 1][:2])
                nlp.constrain(
                    _clearance(ca, s, sym, xk) + U[k - 1][2] - W.safety_distance,
                    0.0,
                    np.inf,
                    s.n_obstacles + s.n_polygons,
                )
    nlp.J["term"] = W.terminal_weight * ca.sumsqr(X[N][:2] - sym.goal)


def _sqp_options(s: OcpShape) -> dict[str, Any]:
    """SQP on the exact Hessian, regularised where the repulsion makes it indefinite; one
    sparse QP per iteration, warm-started from the previous plan and multipliers."""
    qp = s.solver[4:]
    qp_opts: dict[str, Any] = {"error_on_fail": False}
    if qp == "qrqp":
        qp_opts.update(print_iter=False, print_header=False, print_info=False)
    elif qp == "osqp":
        qp_opts.update(
            warm_start_primal=True,
            warm_start_dual=True,
            osqp={"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "polish": True},
        )
    elif qp == "qpoases":
        qp_opts.update(printLevel="none", sparse=True)
    return {
        "qpsol": qp,
        "qpsol_options": qp_opts,
        "max_iter": s.max_iter,
        "tol_pr": s.tol,
        "tol_du": s.tol,
        "min_step_size": 1e-12,
        "convexify_strategy": "regularize",
        "convexify_margin": 1e-6,
        "print_header": False,
        "print_iteration": False,
        "print_status": False,
        "error_on_fail": False,
    }


def _options(s: OcpShape, lbg: list, ubg: list) -> tuple[str, dict[str, Any]]:
    """The nlpsol plugin and its options, with the shape's ``options`` laid over them."""
    common: dict[str, Any] = {"expand": True, "print_time": False}
    if s.solver == "fatrop":
        plugin = "fatrop"
        opts: dict[str, Any] = {
            **common,
            "structure_detection": "auto",
            "debug": False,
            "equality": [bool(lo == hi) for lo, hi in zip(lbg, ubg)],
            # the options fatrop's C interface knows (CasADi 3.8 rejects any other, e.g.
            # IPOPT's warm_start_init_point): it starts from the given primal guess as it is
            "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol, "mu_init": 1e-2},
        }
    elif s.solver.startswith("sqp_"):
        plugin, opts = "sqpmethod", {**common, **_sqp_options(s)}
    else:
        plugin = "ipopt"
        # warm-started interior point: start near the previous solution's barrier parameter,
        # keep the primal guess (small bound pushes) and the multipliers
        opts = {
            **common,
            "ipopt": {
                "print_level": 0,
                "sb": "yes",
                "max_iter": s.max_iter,
                "tol": s.tol,
                "acceptable_tol": 1e-3,
                "acceptable_iter": 3,
                "warm_start_init_point": "yes",
                "mu_init": 1e-3,
                "warm_start_bound_push": 1e-6,
                "warm_start_mult_bound_push": 1e-6,
                "warm_start_slack_bound_push": 1e-6,
                "hessian_approximation": "exact",
                "linear_solver": "mumps",
            },
        }
        if s.formulation == "constraint":
            # the clearance constraints make the KKT system mostly inequality rows (M·N·S of
            # them); MUMPS's automatic permuting and scaling of it (a weighted matching at
            # every factorisation) cost about a third of each solve there, and leave the
            # iterations and the plans the same to the solver's tolerance: both off
            opts["ipopt"].update(mumps_permuting_scaling=0, mumps_scaling=0)
    inner: dict[str, Any] = opts[plugin] if plugin in ("ipopt", "fatrop") else opts
    inner.update(dict(s.options))
    return plugin, opts


def _build(s: OcpShape) -> Ocp:
    import casadi as ca

    n_x = 3 if s.model == "unicycle" else 2
    n_u = 2 + (1 if s.formulation == "constraint" else 0)  # + one clearance slack per stage
    F = _model(ca, s)
    sym, p = OcpParameters.symbols(ca, s)
    X = [ca.SX.sym(f"x{k}", n_x) for k in range(s.horizon + 1)]
    U = [ca.SX.sym(f"u{k}", n_u) for k in range(s.horizon)]
    nlp = _Nlp()
    _shooting(ca, s, sym, X, U, F, nlp)
    _chord_costs(ca, s, sym, X, U, nlp)
    J = nlp.J
    cost = J["goal"] + J["rep"] + J["input"] + J["rate"] + J["term"] + J["slack"]
    wv, gv = ca.vertcat(*nlp.w), ca.vertcat(*nlp.g)
    plugin, opts = _options(s, nlp.lbg, nlp.ubg)
    solver = ca.nlpsol(f"pfmpc_{s.solver}", plugin, {"x": wv, "p": p, "f": cost, "g": gv}, opts)
    terms = ca.Function(
        "terms", [wv, p], [J["goal"], J["rep"], J["input"], J["rate"], J["term"], J["slack"]]
    )
    lbg, ubg = np.array(nlp.lbg), np.array(nlp.ubg)
    rows = np.array(nlp.rate_rows, dtype=int)
    return Ocp(s, solver, n_x, n_u, int(wv.shape[0]), lbg, ubg, terms, rows)


__all__ = ["Ocp", "get"]
