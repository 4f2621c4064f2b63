"""The parameters and the step info every window method shares: the sampled velocity space and
the admissibility test (:class:`WindowParams`), the dynamic window's weights α, β, γ
(:class:`DynamicWindowParams`), and ``controller.info`` at one step (:class:`WindowInfo`). The
controller that reads them is :mod:`.dwa`."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import numpy as np
import pydantic

from ...core.params import Spec, param, params_model
from ...perception import MovingObstacles
from ..latency import Setting
from .critics import WINDOW_CRITICS, Weights, check_weights, critic_names

# the critics parameter's type: names of WINDOW_CRITICS or package.module:Class, a list or 'a,b'
if TYPE_CHECKING:
    CriticNames = tuple[str, ...]
else:
    CriticNames = critic_names(WINDOW_CRITICS)


@params_model
class WindowParams(Spec):
    """The sampled velocity space and the admissibility test, shared by the window methods."""

    n_v: int = param(20, "samples of v across the window", gt=0)
    n_omega: int = param(40, "samples of ω across the window", gt=0)
    horizon: float = param(1.5, "prediction horizon T (s) along each arc", gt=0, tune=(0.5, 4.0))
    sigma: float = param(1.0, "smoothing σ of the objective (window samples; 0: none)", ge=0)
    headway: float = param(
        0.5, "time (s) of travel kept free beyond the braking distance", ge=0, tune=(0.0, 1.5)
    )
    clearance: float = param(
        0.02,
        "least clearance (m) the robot keeps from obstacles beyond its radius: an arc is "
        "admissible while its disc of radius + this stays off every scan point",
        ge=0,
        tune=(0.0, 0.15),
    )
    scan_median: int = param(
        5,
        "beams (odd) of the running median over neighbouring beams taken of a scan that "
        "declares a range noise σ (over those within 5σ of each beam's range: "
        "perception/scan_filter.py); 1: none. A scan without noise is used as it is",
        ge=1,
        le=15,
    )
    noise_allowance: float = param(
        1.0,
        "k: where the scan declares a range noise σ (after the median, σ·√(π/2w)), the "
        "clearance kept from its returns is clearance − k·σ, at least 0 (the nearest of many "
        "noisy returns reads short; 0: the clearance as it is)",
        ge=0,
        tune=(0.0, 2.0),
    )
    dist_cap: float | None = param(
        1.0,
        "dist(v, ω) is capped here (m): an arc free this far counts as free (Simmons' L; "
        "it must exceed the stopping distance at v_max); none: the scan's max range",
        gt=0,
        tune=(0.5, 4.0),
    )
    turn_circles: Setting = param(
        "auto",
        "score a free circle that closes within dist_cap (2π·v/|ω| ≤ dist_cap) as the turn on "
        "the spot it tends to, by the way it opens (controllers/window/recovery.py); auto: "
        "where a plant declares itself, true: everywhere (the ideal loop too), false: never",
    )
    escape: Setting = param(
        "auto",
        "when no forward pair is admissible and no turn the window reaches opens as far as "
        "the window's fastest pair needs, turn on the spot away from the nearest point until one is "
        "(controllers/window/recovery.py); auto: where a plant declares itself, true: "
        "everywhere, false: never",
    )
    track_moving: bool = param(
        True,
        "track moving obstacles in the scans and check arcs "
        "against their predicted positions (Seder & Petrović 2007)",
    )
    moving_horizon: float = param(3.0, "how far ahead (s) moving obstacles are predicted", gt=0)
    moving_step: float = param(0.1, "time step (s) of the moving-obstacle check", gt=0)
    moving_speed: float = param(0.1, "a tracked obstacle faster than this (m/s) is moving", gt=0)
    latency_compensation: Setting = param(
        "auto",
        "plan from the state the command will act on: the pose and velocity predicted over "
        "the plant's declared latency from the commands sent (controllers/latency.py); auto: "
        "where the plant declares a delay, true: wherever it declares itself, false: never",
    )
    critics: CriticNames = param(
        ("heading", "dist", "velocity"),
        "the terms of the objective G, by name ("
        + ", ".join(WINDOW_CRITICS.names())
        + ") or as package.module:Class; a list or "
        "'a,b,c'",
    )
    weights: Weights = param(
        {},
        "weights of the critics that have no weight parameter of "
        "their own (a user's critic), by name: {name: w}; default: the "
        "critic's own weight, else 1",
    )

    # critic name -> the parameter that holds its weight (the method's own α, β, γ, …)
    weight_params: ClassVar[dict[str, str]] = {}
    renamed_params: ClassVar[dict[str, str]] = {"safety_margin": "clearance"}

    @pydantic.model_validator(mode="after")
    def _weights_in_one_place(self) -> WindowParams:
        check_weights(self.weights, type(self).weight_params)
        if self.scan_median % 2 == 0:
            raise ValueError(f"scan_median: a median's window is odd, got {self.scan_median}")
        return self


@params_model
class DynamicWindowParams(WindowParams):
    weight_params: ClassVar[dict[str, str]] = {
        "heading": "alpha",
        "nf1": "alpha",
        "dist": "beta",
        "velocity": "gamma",
    }

    alpha: float = param(
        0.5, "weight α of the heading (or nf1) term", ge=0, tune=(0.05, 5.0), log=True
    )
    beta: float = param(1.0, "weight β of the dist term", ge=0, tune=(0.05, 5.0), log=True)
    gamma: float = param(0.5, "weight γ of the velocity term", ge=0, tune=(0.05, 5.0), log=True)
    hold: float = param(
        0.0,
        "hysteresis on the chosen arc where the plant declares a delay (Observation.plant): "
        "of the admissible pairs whose objective is within this fraction of the best, the "
        "one nearest the last command sent (in window widths); 0: the best. The ideal loop "
        "declares no plant and takes the best",
        ge=0,
        le=1,
        tune=(0.0, 0.2),
    )


@dataclass(frozen=True, eq=False, kw_only=True)
class WindowInfo:
    """``controller.info`` of a window method at one step: the sampled velocity space, each
    grid (n_v, n_ω) over its pairs (v, ω) in m/s and rad/s, and the pair chosen.
    :class:`~.global_dwa.GlobalWindowInfo` and :class:`~.cvm.CurvatureVelocityInfo` add theirs."""

    window: tuple[float, float, float, float]  # the sampled window (v_lo, v_hi, ω_lo, ω_hi)
    dynamic_window: tuple[float, float, float, float]  # V_d, reachable within one period
    limits: tuple[float, float, float, float]  # V_s, the robot's limits
    v: np.ndarray  # (n_v, n_ω) speeds (m/s)
    w: np.ndarray  # (n_v, n_ω) turn rates (rad/s)
    dist: np.ndarray  # (n_v, n_ω) dist(v, ω): arc length (m) to the first obstacle, capped
    admissible: np.ndarray  # (n_v, n_ω) bool: V_a, the robot can stop in time
    scores: dict[str, np.ndarray]  # each critic's normalised score over the grid
    weights: dict[str, float]  # each critic's weight
    objective: np.ndarray  # (n_v, n_ω) G, the smoothed weighted sum
    choice: tuple[float, float]  # the chosen (v, ω)
    choice_index: tuple[int, int]  # its index in the grids
    admissible_found: bool  # some pair was admissible (else: the hardest braking)
    pose: np.ndarray  # (3,) the pose the arcs start from
    horizon: float  # T (s)
    arc_end: np.ndarray  # (n_v, n_ω, 3) poses reached after T or at the obstacle
    arc: np.ndarray  # (M, 3) poses along the chosen arc
    points: np.ndarray  # (N, 2) obstacle points (robot frame, m) of the dist test
    moving: MovingObstacles | None  # the moving obstacles tracked (None when tracking is off)
    escaping: bool = False  # the turn away from a wedge chose the pair (recovery.Escape)


__all__ = ["CriticNames", "DynamicWindowParams", "WindowInfo", "WindowParams"]
