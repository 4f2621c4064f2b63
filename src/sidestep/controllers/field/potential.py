"""The repulsive potential U_rep (Khatib 1986; the paper's eq. 5): the one definition the
potential field, MPPI and the potential-field MPC (both its IPOPT problem and its ddp solver)
charge, so that "the same field" is the same near an obstacle too.

    U_rep(ρ) = ½ k_rep (1/ρ − 1/ρ_0)²               ρ_f ≤ ρ ≤ ρ_0
             = 0                                    ρ > ρ_0
             = U_rep(ρ_f) + U'_rep(ρ_f) (ρ − ρ_f)     ρ < ρ_f   (C¹ linear continuation)

    U'_rep(ρ) = −k_rep (1/ρ − 1/ρ_0) / ρ²            ρ_f ≤ ρ ≤ ρ_0 (0 beyond, U'_rep(ρ_f) below)

with ρ the clearance from the robot's boundary to the obstacle (m), ρ_0 the distance of
influence and ρ_f = ``RHO_FLOOR`` = 5 mm. Eq. 5 is singular at ρ = 0; below the floor the
potential goes on growing along its tangent at ρ_f, through the obstacle's boundary and inside
it (ρ < 0), so the cost stays finite, continuous and continuously differentiable, and the
force −U'_rep ∇ρ stays bounded by k_rep (1/ρ_f − 1/ρ_0)/ρ_f² (about 4·10⁶ at the potential
field's defaults k_rep = 0.5, ρ_0 = 1 m). The continuation exists for the MPC's solvers, which
need a smooth, bounded cost wherever an iterate may go; a robot that keeps 5 mm of clearance
never meets it, so the field the controllers follow is eq. 5 itself.

Why 5 mm: the three controllers had three floors (the potential field 1 µm, MPPI 1 mm held
constant below, the MPC 2 cm with this continuation). With 2 cm or 1 cm for all, MPPI is stuck
in one of the 20 ``forest`` worlds (seed 11, resp. 13): at its defaults the cost of a rollout
step at an obstacle's edge (ρ = 0) falls from about 25 000 with its old floor to 175 at 2 cm;
at 5 mm it is about 2 950, MPPI crosses all 20, the potential field stays in the paper's traps
and the MPC (IPOPT and ddp) still passes the paper's table and the Newton-step tests.

The functions take numpy arrays or CasADi symbols alike: the operations are CasADi's where any
argument is a CasADi object, numpy's otherwise, and the expression is the same.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

RHO_FLOOR = 0.005  # ρ_f (m): below it U_rep continues along its tangent


class _Ops(NamedTuple):
    fmax: Callable[..., Any]
    fmin: Callable[..., Any]
    where: Callable[..., Any]


_NUMPY = _Ops(np.maximum, np.minimum, np.where)


def _ops(*args: Any) -> _Ops:
    """CasADi's fmax, fmin and if_else where an argument is a CasADi object, else numpy's."""
    if any(type(a).__module__.startswith("casadi") for a in args):
        import casadi as ca

        return _Ops(ca.fmax, ca.fmin, ca.if_else)
    return _NUMPY


def _floor_slope(m: _Ops, k_rep: Any, rho_0: Any) -> Any:
    """U'_rep(ρ_f): the slope of the continuation (≤ 0)."""
    return -k_rep * m.fmax(0, 1 / RHO_FLOOR - 1 / rho_0) / RHO_FLOOR**2


def repulsive_potential(rho: Any, k_rep: Any, rho_0: Any) -> Any:
    """U_rep(ρ) of every clearance ``rho`` (m), elementwise (the sum over obstacles is the
    caller's)."""
    m = _ops(rho, k_rep, rho_0)
    rc = m.fmax(rho, RHO_FLOOR)
    u = 0.5 * k_rep * m.fmax(0, 1 / rc - 1 / rho_0) ** 2
    return u + _floor_slope(m, k_rep, rho_0) * m.fmin(rho - RHO_FLOOR, 0)


def repulsive_slope(rho: Any, k_rep: Any, rho_0: Any) -> Any:
    """U'_rep(ρ) = dU_rep/dρ (≤ 0), elementwise."""
    m = _ops(rho, k_rep, rho_0)
    rc = m.fmax(rho, RHO_FLOOR)
    t = m.fmax(0, 1 / rc - 1 / rho_0)
    return m.where(rho < RHO_FLOOR, _floor_slope(m, k_rep, rho_0), -k_rep * t / rc**2)


def repulsive_curvature(rho: Any, k_rep: Any, rho_0: Any) -> Any:
    """U''_rep(ρ) = d²U_rep/dρ² (≥ 0; 0 on the continuation and beyond ρ_0), elementwise."""
    m = _ops(rho, k_rep, rho_0)
    rc = m.fmax(rho, RHO_FLOOR)
    t = m.fmax(0, 1 / rc - 1 / rho_0)
    return m.where(rho < RHO_FLOOR, 0, (t > 0) * k_rep / rc**4 + 2 * k_rep * t / rc**3)


def repulsive_force(
    q: np.ndarray, q_i: np.ndarray, rho_i: np.ndarray, k_rep: float, rho_0: float
) -> np.ndarray:
    """F_rep = −∇_q Σ_i U_rep(ρ_i) = Σ_i −U'_rep(ρ_i) (q − q_i)/‖q − q_i‖ (Mitjans 2014 eq. 2.5) at the
    point ``q`` (2,), for closest obstacle points ``q_i`` (K, 2) at clearances ``rho_i`` (K,)."""
    q_i = np.atleast_2d(q_i)
    rho_i = np.atleast_1d(np.asarray(rho_i, dtype=float))
    if len(rho_i) == 0:
        return np.zeros(2)
    diff = q[None, :] - q_i
    n = np.linalg.norm(diff, axis=1, keepdims=True)
    unit = np.divide(diff, n, out=np.zeros_like(diff), where=n > 0)
    mag = -repulsive_slope(rho_i, k_rep, rho_0)
    return (mag[:, None] * unit).sum(axis=0)


__all__ = [
    "RHO_FLOOR",
    "repulsive_curvature",
    "repulsive_force",
    "repulsive_potential",
    "repulsive_slope",
]
