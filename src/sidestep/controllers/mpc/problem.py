"""The optimal control problem of the potential-field MPC, shared by its two solvers: the
multiple-shooting NLP of IPOPT and its kin (:mod:`.ipopt`) and the single-shooting Riccati–Newton
method (:mod:`.ddp`).

Here are what both build from: the problem's shape (the structure, a cache key), its parameter
vector p (everything that changes from one call to the next — state, goal, previous input,
obstacles, weights — so that one built solver serves every episode of the same shape), the
discrete model and the clearance expressions (CasADi), and the result of one solve.

CasADi is imported inside the functions only; the solvers are built when the controller first
solves.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np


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
    rate_limited: bool = False  # |u_i − u_{i−1}| ≤ a Δt_i as constraints (IPOPT, SQP)


@dataclass(frozen=True)
class OcpWeights:
    """The weights and bounds of the cost, in the order they take in the parameter vector."""

    goal_weight: Any
    beta: Any
    k_rep: Any
    rho_0: Any
    input_weight_v: Any
    input_weight_w: Any
    rate_weight_v: Any
    rate_weight_w: Any
    terminal_weight: Any
    safety_distance: Any
    slack_weight: Any
    v_max: Any


@dataclass(frozen=True)
class OcpParameters:
    """The parameter vector p of the problem, field by field in this order: the state estimate
    x̂ (3), the goal (2), the previous input (2), the disc obstacles (centres, radii: the robot's
    radius + the disc's), the polygon edges (a_x, a_y, b_x, b_y) and offsets (the robot's radius
    + the polygon's margin), and the weights. Unused slots are placed far away.

    Numeric fields are arrays of shapes (M, 2), (M,), (P·E, 4), (P,) and :meth:`pack` makes the
    vector; the CasADi symbols of :meth:`symbols` hold the two tables transposed, (2, M) and
    (4, P·E), whose column-major ``vec`` is the row-major ``ravel`` of the arrays."""

    x_hat: Any
    goal: Any
    u_prev: Any
    q_obs: Any
    r_obs: Any
    seg: Any
    r_poly: Any
    weights: OcpWeights

    def pack(self) -> np.ndarray:
        """p as one float vector."""
        w = self.weights
        parts: list[Any] = [np.asarray(getattr(self, n)).reshape(-1) for n in _PARAMETER_FIELDS]
        parts.append([getattr(w, n) for n in _WEIGHT_FIELDS])
        return np.concatenate(parts, dtype=float)

    @staticmethod
    def symbols(ca: Any, shape: OcpShape) -> tuple[OcpParameters, Any]:
        """The parameters as CasADi symbols for ``shape``, and the vector p they make."""
        M, P, E = shape.n_obstacles, shape.n_polygons, shape.n_edges
        wts = ca.SX.sym("w", len(fields(OcpWeights)))
        sym = OcpParameters(
            ca.SX.sym("x_hat", 3),
            ca.SX.sym("goal", 2),
            ca.SX.sym("u_prev", 2),
            ca.SX.sym("q_obs", 2, M),
            ca.SX.sym("r_obs", M),
            ca.SX.sym("seg", 4, P * E),
            ca.SX.sym("r_poly", P),
            OcpWeights(*ca.vertsplit(wts)),
        )
        vector = ca.vertcat(
            *(ca.vec(getattr(sym, f.name)) for f in fields(sym) if f.name != "weights"), wts
        )
        return sym, vector


_PARAMETER_FIELDS = tuple(f.name for f in fields(OcpParameters) if f.name != "weights")
_WEIGHT_FIELDS = tuple(f.name for f in fields(OcpWeights))


@dataclass(frozen=True)
class SolveResult:
    """One solve: whether it gave a usable plan (``ok``), the solver's ``status``, its
    ``iterations``, the decision vector ``w`` (x_0, u_0, x_1, u_1, …, x_N; None when there is
    none), the cost V* (inf on failure), the multipliers (λ_x, λ_g) of an interior-point solve
    (``lam``), the cost terms (goal, repulsion, input, rate, terminal, slack) where the solver
    returns them, and the least clearance ρ (m) of the plan's cost points where it computes it."""

    ok: bool
    status: str
    iterations: int
    w: np.ndarray | None
    cost: float
    lam: tuple[np.ndarray, np.ndarray] | None = None
    terms: list[float] | None = None
    clearance: float | None = None


# ----------------------------------------------------------------------- CasADi expressions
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


def unicycle_step_ca(ca: Any, shape: OcpShape, x: Any, u: Any) -> Any:
    """x_{k+1} = f(x_k, u_k) of the unicycle over the step h: the exact arc or RK4."""
    if shape.integrator == "exact":
        return _unicycle_exact(ca, x, u, shape.step)
    f = ca.Function("f", [x, u], [ca.vertcat(u[0] * ca.cos(x[2]), u[0] * ca.sin(x[2]), u[1])])
    return _rk4(f, x, u, shape.step)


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
    d_poly = [ca.mmin(d_edge[0, i * E : (i + 1) * E]) for i in range(seg.shape[1] // E)]
    return ca.vertcat(*d_poly) - r_poly


__all__ = [
    "OcpParameters",
    "OcpShape",
    "OcpWeights",
    "SolveResult",
    "polygon_clearance_ca",
    "unicycle_step_ca",
]
