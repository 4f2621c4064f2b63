"""The optimal control problem of the potential-field MPC, built once with CasADi and cached.

Multiple shooting, the decision vector ordered stage by stage (x_0, u_0, x_1, u_1, …, x_N) and
the constraints as x_0 = x̂, then per stage its path constraints followed by the gap-closing
x_{k+1} = F(x_k, u_k), so that a structure-exploiting solver (fatrop) detects the OCP on its own.
Everything that changes from one call to the next (state, goal, previous input, obstacles,
weights) is a parameter, so one compiled solver serves every episode with the same shape.

CasADi is imported here only; this module is loaded by the controllers when they first solve.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..field.potential import repulsive_potential

_CACHE: dict[tuple, "Ocp"] = {}

# the weights vector, in this order, is part of the parameter vector
WEIGHTS = ("goal_weight", "beta", "k_rep", "rho_0", "input_weight_v", "input_weight_w",
           "rate_weight_v", "rate_weight_w", "terminal_weight", "safety_distance", "slack_weight",
           "v_max")


@dataclass(frozen=True)
class OcpShape:
    """Everything that changes the structure of the problem (the cache key)."""

    horizon: int
    step: float
    n_obstacles: int
    model: str  # "unicycle" (u = [v, ω]) or "single_integrator" (u = [u_x, u_y])
    integrator: str  # "exact" or "rk4"
    formulation: str  # "cost" (repulsion as a soft constraint, eq. 21) or "constraint"
    solver: str  # "ipopt", "fatrop" or "sqp_<qp solver>" (qrqp, osqp, qpoases)
    max_iter: int
    tol: float
    substeps: int = 1  # stage cost averaged over this many points along each step
    n_polygons: int = 0  # polygon slots (known-map obstacles), each of ``n_edges`` segments
    n_edges: int = 8
    options: tuple = ()  # (name, value) pairs overriding the solver's options (benchmarks)
    jit: bool = False  # ddp: its functions compiled to machine code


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


def _unicycle_exact(ca: Any, x: Any, u: Any, h: float) -> Any:
    """Exact arc of constant (v, ω) over h; the chord factors by their series near ω = 0."""
    th, d, dth = x[2], u[0] * h, u[1] * h
    small = dth**2 < 1e-8
    safe = ca.if_else(small, 1.0, dth)
    s1 = ca.if_else(small, 1 - dth**2 / 6, ca.sin(safe) / safe)
    s2 = ca.if_else(small, dth / 2, (1 - ca.cos(safe)) / safe)
    return ca.vertcat(
        x[0] + d * (ca.cos(th) * s1 - ca.sin(th) * s2),
        x[1] + d * (ca.sin(th) * s1 + ca.cos(th) * s2),
        th + dth,
    )


def _rk4(f: Any, x: Any, u: Any, h: float) -> Any:
    k1 = f(x, u)
    k2 = f(x + h / 2 * k1, u)
    k3 = f(x + h / 2 * k2, u)
    k4 = f(x + h * k3, u)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def polygon_clearance_ca(ca: Any, p: Any, seg: Any, r_poly: Any, n_edges: int) -> Any:
    """Distance from the robot's boundary at point p to every polygon (P,): the least distance
    to its edges seg (4, P·E; a_x, a_y, b_x, b_y), less its margin r_poly."""
    a, b = seg[:2, :], seg[2:, :]
    ab = b - a
    ax = ca.repmat(p, 1, seg.shape[1]) - a
    t = ca.fmin(1, ca.fmax(0, ca.sum1(ax * ab) / (ca.sum1(ab**2) + 1e-12)))
    c = ax - ca.repmat(t, 2, 1) * ab
    d_edge = ca.sqrt(ca.sum1(c**2) + 1e-9)  # (1, P·E)
    E = n_edges
    d_poly = [ca.mmin(d_edge[0, i * E:(i + 1) * E]) for i in range(seg.shape[1] // E)]
    return ca.vertcat(*d_poly) - r_poly


def _build(s: OcpShape) -> Ocp:
    import casadi as ca

    n_x = 3 if s.model == "unicycle" else 2
    n_u = 2 + (1 if s.formulation == "constraint" else 0)  # + one clearance slack per stage
    M, N, h = s.n_obstacles, s.horizon, s.step
    xs = ca.SX.sym("x", 3)
    us = ca.SX.sym("u", 2)
    if s.model == "unicycle":
        if s.integrator == "exact":
            F = ca.Function("F", [xs, us], [_unicycle_exact(ca, xs, us, h)])
        else:
            f = ca.Function("f", [xs, us], [ca.vertcat(us[0] * ca.cos(xs[2]), us[0] * ca.sin(xs[2]), us[1])])
            F = ca.Function("F", [xs, us], [_rk4(f, xs, us, h)])
    else:
        x2 = ca.SX.sym("x", 2)
        F = ca.Function("F", [x2, us], [x2 + h * us])  # exact for a single integrator

    # parameters: x̂ (3), goal (2), previous input (2), discs (centres 2M, radii M), polygon
    # edges (4·P·E) and offsets (P), weights; unused slots are placed far away
    P, E = s.n_polygons, s.n_edges
    x_hat = ca.SX.sym("x_hat", 3)
    goal = ca.SX.sym("goal", 2)
    u_prev = ca.SX.sym("u_prev", 2)
    q_obs = ca.SX.sym("q_obs", 2, M)
    r_obs = ca.SX.sym("r_obs", M)  # robot radius + disc radius (+ margin)
    seg = ca.SX.sym("seg", 4, P * E)  # a_x, a_y, b_x, b_y of every edge
    r_poly = ca.SX.sym("r_poly", P)  # robot radius + margin of every polygon
    wts = ca.SX.sym("w", len(WEIGHTS))
    W = dict(zip(WEIGHTS, ca.vertsplit(wts)))
    p = ca.vertcat(x_hat, goal, u_prev, ca.vec(q_obs), r_obs, ca.vec(seg), r_poly, wts)

    X = [ca.SX.sym(f"x{k}", n_x) for k in range(N + 1)]
    U = [ca.SX.sym(f"u{k}", n_u) for k in range(N)]
    w: list[Any] = []
    g: list[Any] = []
    lbg: list[float] = []
    ubg: list[float] = []
    J_goal = J_rep = J_input = J_rate = J_slack = 0

    def clearance(xk: Any) -> Any:
        """ρ_j(x): distance from the robot's boundary to every obstacle j (M + P,)."""
        d = q_obs - ca.repmat(xk[:2], 1, M)
        rho = ca.sqrt(ca.sum1(d**2) + 1e-9).T - r_obs
        if P == 0:
            return rho
        return ca.vertcat(rho, polygon_clearance_ca(ca, xk[:2], seg, r_poly, E))

    for k in range(N):
        w += [X[k], U[k]]
        if k == 0:
            g.append(X[0] - x_hat[:n_x])
            lbg += [0.0] * n_x
            ubg += [0.0] * n_x
        uk = U[k][:2]
        J_input += W["input_weight_v"] * uk[0] ** 2 + W["input_weight_w"] * uk[1] ** 2
        du = uk - (u_prev if k == 0 else U[k - 1][:2])
        J_rate += W["rate_weight_v"] * du[0] ** 2 + W["rate_weight_w"] * du[1] ** 2
        if s.model == "single_integrator":  # ‖u‖ ≤ v_max keeps the direction when saturated
            g.append(ca.sumsqr(uk) - W["v_max"] ** 2)
            lbg.append(-np.inf)
            ubg.append(0.0)
        g.append(X[k + 1] - F(X[k], uk))
        lbg += [0.0] * n_x
        ubg += [0.0] * n_x
    w.append(X[N])

    # stage cost on the predicted states x_1 … x_N (x_0 is fixed: its cost is a constant),
    # averaged over S points along each chord so that a long step cannot jump an obstacle
    S = s.substeps
    for k in range(1, N + 1):
        for j in range(1, S + 1):
            xk = X[k - 1][:2] + (j / S) * (X[k][:2] - X[k - 1][:2])
            J_goal += W["goal_weight"] / S * ca.sumsqr(xk - goal)
            if s.formulation == "cost":
                rep = repulsive_potential(clearance(xk), W["k_rep"], W["rho_0"])
                J_rep += W["beta"] / S * ca.sum1(rep)
    if s.formulation == "constraint":
        # ρ_j(x) + s_k ≥ d_safe at the S chord points of step k, s_k ≥ 0 (bounds); not
        # stage-wise (x_{k+1} with u_k), so this formulation is solved with IPOPT
        for k in range(1, N + 1):
            J_slack += W["slack_weight"] * (U[k - 1][2] + 10 * U[k - 1][2] ** 2)
            for j in range(1, S + 1):
                xk = X[k - 1][:2] + (j / S) * (X[k][:2] - X[k - 1][:2])
                g.append(clearance(xk) + U[k - 1][2] - W["safety_distance"])
                lbg += [0.0] * (M + P)
                ubg += [np.inf] * (M + P)
    J_term = W["terminal_weight"] * ca.sumsqr(X[N][:2] - goal)
    J = J_goal + J_rep + J_input + J_rate + J_term + J_slack

    wv, gv = ca.vertcat(*w), ca.vertcat(*g)
    nlp = {"x": wv, "p": p, "f": J, "g": gv}
    common: dict[str, Any] = {"expand": True, "print_time": False}
    if s.solver == "fatrop":
        plugin = "fatrop"
        opts: dict[str, Any] = {
            **common, "structure_detection": "auto", "debug": False,
            "equality": [bool(lo == hi) for lo, hi in zip(lbg, ubg)],
            "fatrop": {"print_level": 0, "max_iter": s.max_iter, "tol": s.tol,
                       "mu_init": 1e-2, "warm_start_init_point": True},
        }
    elif s.solver.startswith("sqp_"):
        # SQP on the exact Hessian, regularised where the repulsion makes it indefinite; one
        # sparse QP per iteration, warm-started from the previous plan and multipliers
        plugin, qp = "sqpmethod", s.solver[4:]
        qp_opts: dict[str, Any] = {"error_on_fail": False}
        if qp == "qrqp":
            qp_opts.update(print_iter=False, print_header=False, print_info=False)
        elif qp == "osqp":
            qp_opts.update(warm_start_primal=True, warm_start_dual=True,
                           osqp={"verbose": False, "eps_abs": 1e-7, "eps_rel": 1e-7, "polish": True})
        elif qp == "qpoases":
            qp_opts.update(printLevel="none", sparse=True)
        opts = {**common, "qpsol": qp, "qpsol_options": qp_opts, "max_iter": s.max_iter,
                "tol_pr": s.tol, "tol_du": s.tol, "min_step_size": 1e-12,
                "convexify_strategy": "regularize", "convexify_margin": 1e-6,
                "print_header": False, "print_iteration": False, "print_status": False,
                "error_on_fail": False}
    else:
        plugin = "ipopt"
        # warm-started interior point: start near the previous solution's barrier parameter,
        # keep the primal guess (small bound pushes) and the multipliers
        opts = {
            **common,
            "ipopt": {"print_level": 0, "sb": "yes", "max_iter": s.max_iter, "tol": s.tol,
                      "acceptable_tol": 1e-3, "acceptable_iter": 3, "warm_start_init_point": "yes",
                      "mu_init": 1e-3, "warm_start_bound_push": 1e-6, "warm_start_mult_bound_push": 1e-6,
                      "warm_start_slack_bound_push": 1e-6, "hessian_approximation": "exact",
                      "linear_solver": "mumps"},
        }
    inner = opts.get(plugin) if plugin in ("ipopt", "fatrop") else opts
    inner.update(dict(s.options))
    solver = ca.nlpsol(f"pfmpc_{s.solver}", plugin, nlp, opts)
    terms = ca.Function("terms", [wv, p], [J_goal, J_rep, J_input, J_rate, J_term, J_slack])
    return Ocp(s, solver, n_x, n_u, int(wv.shape[0]), np.array(lbg), np.array(ubg), terms)
