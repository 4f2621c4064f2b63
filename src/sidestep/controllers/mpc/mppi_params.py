"""MPPI's parameters (the sampling, the cost terms and their weights, the memory's grids) and
the ``info`` it reports at every step (:class:`~.mppi.MPPI`; Williams et al. 2017)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Literal

import numpy as np
import pydantic

from ...core.params import Spec, param, params_model
from ...perception import MovingObstacles
from ..latency import Setting
from ..window.critics import Weights, check_weights, critic_names
from .mppi_costs import MPPI_COSTS

if TYPE_CHECKING:
    CostNames = tuple[str, ...]
else:
    CostNames = critic_names(MPPI_COSTS)


@dataclass(frozen=True, eq=False, kw_only=True)
class MPPIInfo:
    """``controller.info`` of :class:`MPPI` at one step (states (m, m, rad))."""

    predicted: np.ndarray  # (T+1, 3) the nominal rollout, the robot's pose first
    best_sample_used: bool  # the averaged sequence would collide: the best sample replaced it
    braked: bool = False  # the plan entered an obstacle within the braking distance: v = 0
    best: np.ndarray  # (T+1, 3) the rollout of the lowest-cost sample
    samples: np.ndarray  # (k, T+1, 3) a few of the sampled rollouts (for plots)
    weights_ess: float  # effective sample size 1/Σ(w^k)² of the softmin weights
    cost: dict[str, float]  # the nominal sequence's cost, by term (goal, terminal, obstacle, …)
    moving: MovingObstacles | None = None  # the discs tracked moving, predicted (track_moving)
    evaluated: int = 0  # the sequences rolled out and scored (fewer than K within a time budget)


@params_model
class MPPIParams(Spec):
    samples: int = param(2000, "K: sampled input sequences per step", gt=0)
    time_steps: int = param(56, "T: steps of each rollout", gt=0)
    model_dt: float = param(0.05, "rollout step (s)", gt=0)
    temperature: float = param(0.3, "λ of the softmin weights", gt=0, tune=(0.05, 2.0), log=True)
    gamma: float = param(0.015, "γ: weight of the path-integral control cost ūᵀΣ⁻¹ε", ge=0)
    std: tuple[float, float] = param((0.2, 0.4), "σ_v (m/s), σ_ω (rad/s) of the sampling noise")
    goal_weight: float = param(
        40.0, "w_g: mean goal cost along the rollout (1/m)", ge=0, tune=(5.0, 150.0), log=True
    )
    terminal_weight: float = param(
        40.0, "w_T: goal cost at the rollout's end (1/m)", ge=0, tune=(5.0, 150.0), log=True
    )
    goal_cost: Literal["navigation", "euclidean"] = param(
        "navigation",
        "'navigation': cost-to-go (m) on the remembered occupancy grid; 'euclidean': ‖x − x_t‖",
    )
    obstacle_weight: float = param(
        1.0, "w_o of the repulsive potential", ge=0, tune=(0.1, 10.0), log=True
    )
    k_rep: float = param(
        0.05, "k_rep of U_rep = ½k_rep(1/ρ − 1/ρ_0)² (m²)", gt=0, tune=(0.01, 0.5), log=True
    )
    rho_0: float = param(0.4, "distance of influence ρ_0 (m)", gt=0, tune=(0.2, 1.0))
    collision_cost: float = param(
        1000.0,
        "w_c: cost of every rollout step inside an obstacle grown by ``clearance``",
        ge=0,
    )
    collision_ramp: float = param(
        0.02,
        "δ: the collision cost of a step grows by w_c for every δ (m) its disc reaches past "
        "the clearance into the grown obstacle",
        gt=0,
    )
    effort_weight: float = param(0.01, "w_e of ‖u‖²", ge=0)
    smooth_weight: float = param(
        0.02, "w_s of ‖Δu‖² between rollout steps", ge=0, tune=(0.001, 0.2), log=True
    )
    resolution: float = param(0.05, "cell size (m) of the obstacle-distance grid", gt=0)
    plan_resolution: float = param(0.1, "cell size (m) of the cost-to-go grid", gt=0)
    lethal_cost: float = param(
        50.0,
        "cost per metre of the cost-to-go through a cell where the "
        "disc would touch a remembered return (free cells: 1)",
        ge=1,
    )
    replan_period: float = param(
        0.5,
        "the cost-to-go is recomputed from new returns at most "
        "this often (s); obstacle distances at every new return",
        ge=0,
    )
    extent: float = param(4.0, "the grids cover the box of start and goal grown by this (m)", gt=0)
    track_moving: bool = param(
        True,
        "predict the discs tracked moving in the scans instead of remembering them, and "
        "clear remembered cells the scan sees through (mppi_moving)",
    )
    noisy_clearing: bool = param(
        True,
        "with track_moving, under a plant that declares pose noise the current scan replaces "
        "the memory where it sees: a remembered cell a beam passes is cleared unless a current "
        "return lies within one cell (planning/costmap.py); false: the two-cell margins always",
    )
    perception: Literal["tracks", "kalman", "ground_truth"] = param(
        "tracks",
        "with track_moving, the moving discs predicted: 'tracks', tracked in the scans by "
        "least-squares slopes; 'kalman', by a Kalman filter each; 'ground_truth', the "
        "simulator's own states of them (a comparison point, no robot's)",
    )
    moving_sigma: float = param(
        0.0,
        "κ: each predicted moving disc grows by κ standard deviations of its centre",
        ge=0,
    )
    moving_speed_std: float = param(
        0.0,
        "α: the predicted centre's standard deviation grows by α·speed·t (a velocity off "
        "by this fraction of the speed)",
        ge=0,
    )
    moving_margin: float = param(0.0, "m_0: each predicted moving disc grows by this (m)", ge=0)
    moving_speed: float = param(0.1, "speed (m/s) from which a tracked disc counts as moving", ge=0)
    clearance: float = param(
        0.09,
        "least clearance (m) the robot keeps from obstacles beyond its radius: a rollout step "
        "whose disc comes within radius + this of a remembered return pays the collision cost, "
        "and the cost-to-go's lethal cells are grown by it",
        ge=0,
    )
    route_slack: float = param(
        2.0,
        "k: under a plant that declares pose noise σ_xy, the cost-to-go's lethal cells are "
        "grown by clearance − k·σ_xy (at least 0), not the clearance: a gap the memory's "
        "displaced returns narrow by up to k·σ_xy stays a way; the collision term keeps the "
        "full clearance; the ideal loop: the clearance (units of σ_xy)",
        ge=0,
    )
    inflation_radius: float = param(
        0.3,
        "ρ_inf: the cost-to-go's cells within this (m) of the lethal cells cost more",
        gt=0,
    )
    inflation_weight: float = param(
        2.0,
        "w_inf: extra cost per metre of the cost-to-go at zero "
        "clearance, falling linearly to 0 at ρ_inf",
        ge=0,
    )
    ancillary: bool = param(
        True,
        "add the sequences of ancillary controllers to the samples "
        "(Biased-MPPI): following the cost-to-go at three speeds",
    )
    ancillary_arcs: bool = param(False, "with ``ancillary``, also the 15 constant arcs")
    brake_margin: float = param(
        0.1,
        "the robot stops when the plan enters an obstacle within "
        "its braking distance plus this (m)",
        ge=0,
    )
    seed: int = param(0, "seed of the sampling noise")
    time_budget: float | None = param(
        None,
        "compute time per step (s): the samples are rolled out and scored in eighths until "
        "the next would overrun it, and the update uses those scored (at least one eighth); "
        "none: all K",
        gt=0,
    )
    threads: int = param(
        1,
        "threads the compiled passes over the samples run on (numba, SIDESTEP_KERNELS; "
        "0: numba's own, every core); the same result on any number",
        ge=0,
    )
    latency_compensation: Setting = param(
        "auto",
        "roll the samples out from the state the command will act on: the pose and velocity "
        "predicted over the plant's declared latency from the commands sent "
        "(controllers/latency.py); auto: where the plant declares a delay, true: wherever it "
        "declares itself, false: never",
    )
    respect_accel: Setting = param(
        "auto",
        "rate-limit every sampled sequence from the current velocity, "
        "u_t = u_{t-1} + clip(v_t - u_{t-1}, ±a·Δt) (Δt: the control period for the first "
        "input, model_dt after it); auto: a the plant's declared limits, where it declares "
        "them; true: the tighter of the robot's max_accel / max_angular_accel and the "
        "plant's, everywhere (the ideal loop too); false: never",
    )
    critics: CostNames = param(
        ("goal", "terminal", "obstacle", "collision", "effort", "smooth", "control", "moving"),
        "the cost terms of S, by name (" + ", ".join(MPPI_COSTS.names()) + ") or as "
        "package.module:Class; a list or 'a,b,c'",
    )
    weights: Weights = param(
        {},
        "weights of the cost terms that have no weight parameter of "
        "their own (moving, a user's), by name: {name: w}; default: the "
        "term's own weight, else 1",
    )

    # cost term -> the parameter that holds its weight
    weight_params: ClassVar[dict[str, str]] = {
        "goal": "goal_weight",
        "terminal": "terminal_weight",
        "obstacle": "obstacle_weight",
        "collision": "collision_cost",
        "effort": "effort_weight",
        "smooth": "smooth_weight",
        "control": "gamma",
    }

    @pydantic.model_validator(mode="after")
    def _weights_in_one_place(self) -> MPPIParams:
        check_weights(self.weights, type(self).weight_params)
        return self


__all__ = ["CostNames", "MPPIInfo", "MPPIParams"]
