"""The observation, action and reward of every environment here, vectorised over robots: the
Gymnasium spaces of one robot (:func:`spaces_of`), the observation rows (:func:`observation_rows`,
scaled by :class:`ObservationScale`) and the reward of a step (:func:`reward`, weighed by
:class:`RewardWeights`).

Observation (``float32``, one row per robot, ``B`` beams):

====================  =========  ==========================================================
index                 range      meaning
====================  =========  ==========================================================
``0 … B-1``           [0, 1]     range of beam i over the sensor's ``max_range`` (1: no hit)
``B``                 [0, 1]     goal distance over ``goal_range`` (clipped at 1)
``B+1``, ``B+2``      [-1, 1]    sin, cos of the goal's bearing in the robot frame
``B+3``               [-1, 1]    forward speed v over ``max_speed`` (the last command)
``B+4``               [-1, 1]    turn rate ω over ``max_omega`` (0 for a single integrator)
====================  =========  ==========================================================

Action: ``Box(-1, 1, (n_u,))`` mapped affinely onto the robot's input bounds
(:meth:`~sidestep.envs.core.Robot.command`), u = u_low + (a + 1)/2 · (u_high − u_low) (a
unicycle: a = (−1, 0) stops, (1, 0) drives straight at ``max_speed``), then saturated by the
dynamics as every controller's command is.

Reward of a step (:class:`RewardWeights`): r = w_progress·(d_k − d_{k+1}) − w_time·dt
+ w_success·[reached] − w_collision·[collided], with d the distance to the goal (m): a
potential-based progress term (Ng, Harada & Russell, ICML 1999), so the sum over an episode is
w_progress times the distance gained, whatever the path.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ..core.params import Spec, param, params_model


@params_model
class RewardWeights(Spec):
    """The weights of the reward: progress, collision, success, time."""

    progress: float = param(1.0, "reward per metre gained toward the goal (1/m)", ge=0)
    collision: float = param(10.0, "penalty of a collision, once", ge=0)
    success: float = param(10.0, "bonus of reaching the goal, once", ge=0)
    time: float = param(0.1, "cost per second of episode time (1/s)", ge=0)


@params_model
class ObservationScale(Spec):
    """How the observation is scaled to its bounds."""

    goal_range: float = param(10.0, "goal distance that reads 1 in the observation (m)", gt=0)


def spaces_of(robot: Any) -> tuple[gym.spaces.Box, gym.spaces.Box]:
    """(observation space, action space) of one robot (see the module's table)."""
    b = robot.sensor.n_beams
    low = np.concatenate([np.zeros(b + 1), -np.ones(4)]).astype(np.float32)
    obs = gym.spaces.Box(low, np.ones(b + 5, dtype=np.float32), dtype=np.float32)
    act = gym.spaces.Box(-1.0, 1.0, (robot.dynamics.n_u,), dtype=np.float32)
    return obs, act


def observation_rows(
    ranges: np.ndarray,
    max_range: float,
    poses: np.ndarray,
    goals: np.ndarray,
    velocities: np.ndarray,
    scales: np.ndarray,
    goal_range: float,
) -> np.ndarray:
    """Observation rows (see the module's table) of robots at ``poses`` (N, 3)."""
    dx, dy = goals[:, 0] - poses[:, 0], goals[:, 1] - poses[:, 1]
    bearing = np.arctan2(dy, dx) - poses[:, 2]
    out = np.empty((len(poses), ranges.shape[1] + 5), dtype=np.float32)
    out[:, : ranges.shape[1]] = np.clip(ranges / max_range, 0.0, 1.0)
    out[:, -5] = np.minimum(np.hypot(dx, dy) / goal_range, 1.0)
    out[:, -4] = np.sin(bearing)
    out[:, -3] = np.cos(bearing)
    out[:, -2:] = np.clip(velocities / scales, -1.0, 1.0)
    return out


def reward(
    w: RewardWeights, progress: np.ndarray, statuses: list[str], ran: np.ndarray, dt: float
) -> np.ndarray:
    """The reward of each robot for one step (see the module's formula); 0 where it did not run."""
    s = np.array(statuses)
    r = (
        w.progress * progress
        - w.time * dt
        + w.success * (s == "reached")
        - w.collision * (s == "collided")
    )
    return np.where(ran, r, 0.0)


__all__ = ["ObservationScale", "RewardWeights", "observation_rows", "reward", "spaces_of"]
