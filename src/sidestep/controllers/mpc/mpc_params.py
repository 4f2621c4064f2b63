"""The potential-field MPC's parameters (Mitjans 2014: the horizon, the weights of eq. 21, the
obstacles and the solver; :class:`~.mpc.MPC`, and the clearance constraints of
:class:`~.mpc.MPCConstrained`) and the ``info`` it reports at every step."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from ...core.params import Spec, param, params_model
from ..latency import Setting


@dataclass(frozen=True, eq=False, kw_only=True)
class MPCInfo:
    """``controller.info`` of :class:`MPC` and :class:`MPCConstrained` at one step: the plan
    followed (the solution, or a fallback) and how the solve went."""

    predicted: np.ndarray  # (N+1, 3) predicted states (m, m, rad), x_0 the current pose
    inputs: np.ndarray  # (N, 2) planned inputs (v, ω), or (v_x, v_y) on a single integrator
    cost: dict[str, float]  # goal, repulsion, input, rate, terminal, slack (NaN on a fallback)
    status: str  # the solver's return status
    success: bool  # the solve succeeded (its plan is followed)
    fallback: str | None  # "shifted" (the previous plan, shifted), "stop", "brake", or None
    iterations: int  # solver iterations, restarts included
    restarts: int  # solves from the detour guesses
    solve_time: float  # wall time (s) of all the solves
    obstacle_points: np.ndarray  # (J, 2) disc obstacle centres (world frame, m), closest first
    obstacle_radii: np.ndarray  # (J,) their radii (m)
    obstacle_edges: np.ndarray  # (P, E, 4) polygon edges (a_x, a_y, b_x, b_y) of the map


@params_model
class MPCParams(Spec):
    horizon: int = param(6, "horizon length N (steps)", ge=1, le=100)
    step: float = param(0.4, "prediction step h (s), independent of the simulator's dt", gt=0)
    goal_weight: float = param(
        0.5,
        "w_g of the stage cost w_g‖x_i − x_t‖² (1/m²·cost); k_att/2 of the potential field",
        ge=0,
    )
    beta: float = param(1.0, "weight β of the repulsive soft constraint (eq. 19)", ge=0)
    k_rep: float = param(0.5, "repulsive gain k_rep of U_rep (m²·cost)", gt=0)
    rho_0: float = param(1.0, "distance of influence ρ_0 (m)", gt=0)
    input_weight: tuple[float, float] = param(
        (0.01, 0.01), "R: weights of v² and ω² (s²/m², s²/rad²)"
    )
    rate_weight: tuple[float, float] = param(
        (0.05, 0.02), "S: weights of Δv² and Δω² between steps"
    )
    substeps: int = param(
        3,
        "points along each step at which the stage cost is averaged "
        "(1: at x_i only, as eq. 21; more: a long step cannot jump an obstacle)",
        gt=0,
    )
    terminal_weight: float = param(
        0.0, "w_N of m(x_N) = w_N‖x_N − x_t‖² (0: the paper's m = 0)", ge=0
    )
    obstacles: Literal["map", "proximity", "scan"] = param(
        "proximity",
        "'map': the known obstacles (circles and polygons, as in the paper's simulations); "
        "'proximity': a disc at the closest point of every obstacle; 'scan': a disc at every range return",
    )
    disc_radius: float = param(0.0, "radius (m) of the disc placed at every obstacle point", ge=0)
    max_obstacles: int = param(24, "disc slots of the problem; the closest discs are kept", gt=0)
    max_polygons: int = param(4, "polygon slots ('map'); the closest polygons are kept", gt=0)
    max_edges: int = param(8, "edges per polygon slot; the closest edges are kept", gt=0)
    v_max: float | None = param(None, "speed bound (m/s); None: the robot's", allow_inf=False)
    v_min: float | None = param(None, "lowest speed (m/s); None: the robot's")
    omega_max: float | None = param(None, "turn-rate bound (rad/s); None: the robot's")
    integrator: Literal["exact", "rk4"] = param(
        "exact", "unicycle discretisation: exact arcs or RK4"
    )
    solver: Literal["ipopt", "ddp", "fatrop", "sqp_qrqp", "sqp_osqp", "sqp_qpoases"] = param(
        "ipopt",
        "'ddp': Newton's method by a Riccati recursion with control limits (unicycle, "
        "repulsion as a cost; otherwise IPOPT); 'ipopt', 'fatrop' (structure-exploiting "
        "interior point) or CasADi's sqpmethod on the named QP solver",
    )
    restarts: bool = param(
        True,
        "when the warm-started plan stalls (see progress) — with ddp also when it enters an "
        "obstacle or is a saddle point — also solve from left- and right-turning guesses (ddp: "
        "and turns on the spot) and keep the best: breaks symmetric local minima",
    )
    progress: float = param(
        0.1,
        "a plan stalls when it gains less than this fraction of its reach "
        "N·h·v_max toward the goal",
        ge=0,
    )
    max_iter: int = param(100, "solver iteration limit", gt=0)
    tol: float = param(1e-6, "solver tolerance", gt=0)
    latency_compensation: Setting = param(
        "auto",
        "solve from the state the command will act on: the pose and velocity predicted over "
        "the plant's declared latency from the commands sent (controllers/latency.py; the "
        "unicycle model); auto: where the plant declares a delay, true: wherever it declares "
        "itself, false: never",
    )
    respect_accel: Setting = param(
        "auto",
        "bound the plan's input rate by acceleration limits a: |u_0 − u_prev| ≤ a·dt, "
        "|u_i − u_{i−1}| ≤ a·h, hard constraints of the NLP (ipopt, the sqp solvers), each "
        "input's box around the one before it (ddp); not fatrop; auto: the plant's declared "
        "limits, where it declares them; true: the tighter of the robot's max_accel / "
        "max_angular_accel and the plant's, everywhere (the ideal loop too); false: never",
    )
    time_budget: float | None = param(
        None,
        "compute time per step (s): ddp stops at it with its best iterate (its iterations only "
        "decrease the cost), IPOPT at its max_wall_time (the iterate kept where only boxes bind: "
        "the cost formulation), and no restart begins past it; none: unlimited",
        gt=0,
    )
    memory: float = param(
        5.0,
        "obstacle points ('proximity', 'scan') are remembered this long "
        "(s) and the slots filled by direction; 0: the latest reading alone, "
        "closest first",
        ge=0,
    )
    clearance: float = param(
        0.0,
        "least clearance (m) the robot keeps from obstacles beyond its radius: the repulsion's "
        "ρ is measured from the radius grown by this, so U_rep and its range ρ_0 start there",
        ge=0,
    )
    brake_margin: float = param(
        0.1,
        "the robot stops when its plan enters an obstacle disc "
        "within its braking distance plus this (m)",
        ge=0,
    )
    jit: bool | None = param(
        None,
        "ddp: compile its generated functions with the C compiler ($CC, cc or gcc, -O1), "
        "once per problem shape, cached in ~/.cache/sidestep (10-30 s the first time, several "
        "times faster solves after); None: wherever a compiler is found (SIDESTEP_JIT=0: never), "
        "interpreted otherwise; true: compile, warn where it cannot; false: interpreted",
    )


@params_model
class MPCConstrainedParams(MPCParams):
    renamed_params: ClassVar[dict[str, str]] = {"safety_distance": "clearance"}

    clearance: float = param(
        0.25,
        "least clearance (m) the robot keeps from obstacles beyond its radius: d_safe of the "
        "constraints ρ_j(x_i) ≥ d_safe − s_i on the predicted states",
        ge=0,
    )
    slack_weight: float = param(100.0, "exact-penalty weight w_s of the clearance slack", gt=0)


__all__ = ["MPCConstrainedParams", "MPCInfo", "MPCParams"]
