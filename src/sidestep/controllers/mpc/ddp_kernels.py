"""The hand-written C (``ddp_kernels.c``) of the chord points' terms of the Riccati–Newton solver (:mod:`.ddp`): the
stage cost at one point p, its gradient and Hessian, and its value alone — the functions
``point_cost`` and ``point_value`` of :mod:`.ddp_passes`, which take most of a pass's time
(every chord point against every disc slot). The compiled passes call these in place of the
CasADi expressions (``jit``, disc obstacles only: a problem with polygon slots keeps the
expressions); the expressions stay the definition, which the interpreted solver evaluates and
the tests compare these with.

At one point p, over the disc slots j (centre q_j, radius r_j: the robot's + the disc's) with
d_j = q_j − p, dist_j = √(‖d_j‖² + 10⁻⁹), ρ_j = dist_j − r_j, n_j = d_j / dist_j and U, U', U''
the repulsion of :mod:`..field.potential` (floor ρ_f, continued along its tangent below):

    c   = (w_g ‖p − x_t‖²,  β Σ_j U(ρ_j)) / S
    ∇c  = (2 w_g (p − x_t) − β Σ_j U'(ρ_j) n_j) / S
    ∇²c = (2 w_g I + β Σ_j [(U''(ρ_j) − b_j) n_j n_jᵀ + b_j I]) / S,   b_j = U'(ρ_j) / max(dist_j, r_j)

and the least clearance min_j ρ_j; S is the number of chord points per step. The clearances
are computed for every slot in a branch-free loop (vectorised by the compiler); the derivative
terms only for the slots within the influence (t = max(1/max(ρ_j, ρ_f) − 1/ρ_0, 0) > 0), below
the floor or not finite: beyond ρ_0 each of a slot's terms is a zero (±0), which leaves every
sum as it is; the sums are taken in slot order, as the expressions take them.
The functions follow CasADi's calling convention for external functions (``casadi_int``
sparsity arrays, ``name_n_in``, ``name_work`` …), so that the generated passes call them as
they would call a CasADi function.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

from ..field.potential import RHO_FLOOR
from .problem import OcpShape, OcpWeights

C_SOURCE = Path(__file__).with_name("ddp_kernels.c")  # the kernels; a shape's #defines go first


def names(shape: OcpShape) -> tuple[str, str]:
    """The C names of the two kernels of ``shape`` (by its disc slots and chord points)."""
    tag = f"m{shape.n_obstacles}_s{shape.substeps}"
    return f"sidestep_point_cost_{tag}", f"sidestep_point_value_{tag}"


def applies(shape: OcpShape) -> bool:
    """Whether the kernels stand for the expressions: disc obstacles only."""
    return shape.n_polygons == 0


def source(shape: OcpShape, n_par: int) -> str:
    """The C source of both kernels for ``shape`` with a parameter vector of ``n_par`` entries
    (the layout of :class:`.problem.OcpParameters`: x̂, goal, previous input, disc centres (x, y
    per slot), radii, then the weights)."""
    if not applies(shape):
        raise ValueError("the point kernels handle disc obstacles only (no polygon slots)")
    M, S = shape.n_obstacles, shape.substeps
    w0 = 7 + 3 * M
    if n_par != w0 + len(fields(OcpWeights)):
        raise ValueError(
            f"parameter vector of {n_par} entries, expected {w0 + len(fields(OcpWeights))}"
        )
    cost, value = names(shape)
    defines = {
        "SIDESTEP_COST": cost,
        "SIDESTEP_VALUE": value,
        "M_": M,
        "S_": f"{S}.0",
        "Q0_": 7,
        "R0_": 7 + 2 * M,
        "W0_": w0,
        "NPAR_": n_par,
        "PAR_ROWS_": ", ".join(map(str, range(n_par))),
        "RF_": repr(float(RHO_FLOOR)),
        "RF2_": repr(float(RHO_FLOOR) ** 2),
        "INV_RF_": repr(1 / float(RHO_FLOOR)),
    }
    return "".join(f"#define {k} {v}\n" for k, v in defines.items()) + C_SOURCE.read_text()


__all__ = ["applies", "names", "source"]
