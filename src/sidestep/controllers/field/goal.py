"""Goal seeking without obstacles: Mitjans 2014's proportional controller (paper eq. 2).

    v = k_v · ‖x − x_t‖ (saturated at the robot's limit),
    ω = k_ω · θ_err,  θ_err = atan2(y_t − y, x_t − x) − θ.

Both inputs vanish as the robot reaches the target. It sees no obstacle: it is the attractive
part of every other method and the baseline that collides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.params import Spec, param, params_model
from ..base import Controller, Observation, register


@params_model
class GoalParams(Spec):
    k_v: float = param(1.0, "speed gain k_v (1/s): v = k_v·distance to goal", gt=0)
    k_omega: float = param(2.0, "heading gain k_ω (1/s): ω = k_ω·θ_err", gt=0)


@dataclass(frozen=True)
class GoalInfo:
    """``controller.info`` of :class:`GoalSeeker` at one step."""

    distance: float  # ‖x_t − x‖ (m) to the goal
    heading: float  # world direction (rad) to the goal


@register
class GoalSeeker(Controller):
    """P controller toward the goal (paper eq. 2)."""

    name = "goal"
    summary = "P controller straight to the goal; sees no obstacle (paper eq. 2)"
    Params = GoalParams

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        delta = self.goal - obs.pose[:2]
        rho = float(np.hypot(*delta))
        heading = float(np.arctan2(delta[1], delta[0]))
        self.info = GoalInfo(distance=rho, heading=heading)
        return self.steer(obs, p.k_v * rho, heading, p.k_omega)
