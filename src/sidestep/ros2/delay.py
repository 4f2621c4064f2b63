"""Delay compensation: the observation as it will be when the command takes effect.

A command computed from the pose p(t₀) reaches the wheels at t₀ + D, D being the odometry's age
when the node reads it plus the step's own compute time; meanwhile the robot carries on with the
command it was last given. A controller that plans from p(t₀) plans for a robot that is no
longer there: at 1 m/s a delay of 0.15 s is 0.15 m closer to an obstacle than it thinks, and a
dynamic window (Fox, Burgard & Thrun 1997, whose admissible velocities are those that stop in
time, v ≤ √(2·d·a_brake)) brakes too late. This is the dead-time compensation of predictive
control (the Smith predictor's idea: Smith 1957, "Closer control of loops with dead time"): the
state is predicted forward over the dead time with the model and the commands already issued,

    p̂ = f(p(t₀), u_last, D),    v̂ = u_last,    t̂ = t₀ + D,

f the robot's own kinematics (:meth:`Dynamics.step`, exact for the unicycle), and the scan,
taken at p(t₀), is put into the predicted frame: each return r(cos α, sin α) moves by the
inverse of the motion p(t₀) → p̂ (beams with no return keep their direction at the cap, as
:func:`sidestep.ros2.messages.scan_from_laserscan` does for a scan mounted off the base).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace
from typing import Any

import numpy as np

from ..controllers.observation import Observation
from ..sensors.range import Scan

MAX_DELAY = 1.0  # s: a longer dead time is not predicted over (the watchdog stops the robot)


def moved_scan(scan: Scan, pose: np.ndarray, ahead: np.ndarray) -> Scan:
    """``scan`` taken at ``pose`` (x, y, θ) as seen from ``ahead``."""
    c0, s0 = np.cos(pose[2]), np.sin(pose[2])
    dx, dy = ahead[0] - pose[0], ahead[1] - pose[1]
    # the new origin in the old frame, and the turn between the frames
    ox, oy = c0 * dx + s0 * dy, -s0 * dx + c0 * dy
    turn = ahead[2] - pose[2]
    px = scan.ranges * np.cos(scan.angles) - ox
    py = scan.ranges * np.sin(scan.angles) - oy
    angles = np.arctan2(py, px) - turn
    ranges = np.where(scan.hit, np.minimum(np.hypot(px, py), scan.max_range), scan.max_range)
    angles = np.arctan2(np.sin(angles), np.cos(angles))
    return Scan(
        angles=angles,
        ranges=ranges,
        max_range=scan.max_range,
        hit=scan.hit.copy(),
        noise_std=scan.noise_std,
    )


class InFlight:
    """The commands the node published, (time on the node's clock, v, ω), the last
    ``MAX_DELAY`` s of them: what the robot executes between its odometry and the new command."""

    def __init__(self) -> None:
        self.sent: deque[tuple[float, float, float]] = deque()

    def add(self, t: float, v: float, w: float) -> None:
        self.sent.append((float(t), float(v), float(w)))
        while len(self.sent) > 1 and self.sent[1][0] < t - MAX_DELAY:
            self.sent.popleft()

    def predicted(self, obs: Observation, dynamics: Any, t0: float, t1: float) -> Observation:
        """``obs`` (its pose that of time ``t0`` on the node's clock) moved ahead to ``t1``:
        the pose integrated with ``dynamics`` (a :class:`~sidestep.robot.base.Dynamics`)
        under the command in force at ``t0`` (the last sent by then; none sent: the odometry's
        own velocity) and each later one from the time it was sent, the velocity the last
        command's, the scan put into the predicted frame. Unchanged for no delay; a delay
        beyond ``MAX_DELAY`` is cut to it."""
        t1 = min(t1, t0 + MAX_DELAY)
        if not t1 > t0:
            return obs
        v, w = float(obs.velocity[0]), float(obs.velocity[1])
        pose, t = np.array(obs.pose, dtype=float), t0
        # the commands from the last one sent by t0 (the one in force then) on, oldest first
        later: list[tuple[float, float, float]] = []
        for sent in reversed(self.sent):
            later.append(sent)
            if sent[0] <= t0:
                break
        for when, cv, cw in [*reversed(later), (math.inf, 0.0, 0.0)]:
            if when > t:
                end = min(when, t1)
                if end > t:
                    u = dynamics.from_unicycle(pose, v, w)
                    pose = np.asarray(dynamics.step(pose, u, end - t), dtype=float)
                    t = end
                if t >= t1:
                    break
            v, w = cv, cw
        scan = None if obs.scan is None else moved_scan(obs.scan, obs.pose, pose)
        return replace(obs, t=obs.t + (t1 - t0), pose=pose, velocity=np.array([v, w]), scan=scan)


__all__ = ["MAX_DELAY", "InFlight", "moved_scan"]
