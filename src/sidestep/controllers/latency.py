"""Latency compensation: the state a command will act on, predicted from the commands the
controller sent itself.

A command computed at t applies at t + L (``PlantModel.command_delay``: the plant's latency,
one control period more where compute is charged), and the pose the controller is given is the
estimate of an earlier time s (``Observation.pose_stamp``). A controller that plans its own
motion from the observed pose plans from where the robot was, not from where its command will
find it. Navigation2's controllers meet the same gap by taking the robot's state from odometry
and the commands already sent; here the controller keeps the queue of its own commands, each
with the time it applies, t_i + L, and rolls the known plant forward from the estimate:

    u(τ)   the actuators' input: the target is the last command applied by τ, and
           u̇ = (u_target − u)/T within |u̇| ≤ a_max, |ü| ≤ j_max   (:mod:`sidestep.robot.actuators`)
    x(τ)   ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω from the estimate x(s), the exact arc over each
           substep at its mean input                                  (:func:`unicycle_step`)

over [s, t + L]; at t the velocity is reset to the one observed (the wheel encoders'). The
scan was taken from x(stamp of the scan) (a sweep completed between s and t), so the controller
plans from x(t + L), u(t + L) on the scan re-expressed from x(stamp) into the predicted frame,
and its command acts where it was planned. The roll is the plant's
own step, so on a plant without noise or jitter the predicted pose is the pose the robot
reaches (``tests/controllers/test_latency_compensation.py``).

A plant declares its latency and limits (:class:`~.observation.PlantModel` in the observation);
the ideal loop declares none, and nothing is predicted there.
"""

from __future__ import annotations

import itertools
from collections import deque
from dataclasses import replace
from typing import Any, Literal

import numpy as np

from ..robot.actuators import Actuator
from ..robot.dynamics import unicycle_step
from ..sensors.range import Scan
from .observation import Observation, PlantModel

EPS = 1e-9
Setting = bool | Literal["auto"]


def reframe(scan: Scan, pose: np.ndarray, to: np.ndarray) -> Scan:
    """``scan``, taken at ``pose``, re-expressed from ``to``: each beam's end point (the misses'
    at their range too) in ``to``'s frame, so that ``points(to)`` are ``points(pose)``."""
    end = scan.points(pose, hits_only=False)  # (n, 2), world frame
    dx, dy = end[:, 0] - to[0], end[:, 1] - to[1]
    ranges = np.hypot(dx, dy)
    angles = np.arctan2(dy, dx) - to[2]
    angles = np.arctan2(np.sin(angles), np.cos(angles))
    return Scan(angles, ranges, scan.max_range, scan.hit, scan.stamp, scan.noise_std)


def accel_limits(dynamics: Any, plant: PlantModel | None) -> tuple[float, float]:
    """(v̇, ω̇): the robot's acceleration limits, the plant's where it declares tighter ones."""
    acc = float(getattr(dynamics, "max_accel", np.inf))
    w_acc = float(getattr(dynamics, "max_angular_accel", np.inf))
    if plant is not None:
        acc, w_acc = min(acc, plant.max_accel), min(w_acc, plant.max_angular_accel)
    return acc, w_acc


def held_accel(
    dynamics: Any, plant: PlantModel | None, setting: Setting = "auto"
) -> tuple[float, float] | None:
    """The acceleration limits (v̇, ω̇) a controller holds its planned inputs to, or None (no
    limit). ``setting``: ``auto`` holds what the plant declares it enforces, where it declares
    a finite limit (the ideal loop, which enforces none, is left as it is; a plant looser than
    the robot model's own limits, as the Jackal's 20 m/s² against the bench robot's 2, is held
    at its own); true holds :func:`accel_limits`, the tighter of the robot's and the plant's,
    wherever they are finite (the ideal loop too); false never."""
    if setting is False:
        return None
    if setting == "auto":
        if plant is None:
            return None
        acc, w_acc = plant.max_accel, plant.max_angular_accel
    else:
        acc, w_acc = accel_limits(dynamics, plant)
    return (acc, w_acc) if np.isfinite(acc) or np.isfinite(w_acc) else None


class Compensation:
    """The queue of one controller's own commands (unicycle (v, ω), with the times they
    apply) and the prediction of the state they leave the robot in (see the module).
    ``setting``: ``auto`` predicts where the plant declares a delay, true wherever it
    declares itself, false never."""

    def __init__(self, setting: Setting = "auto") -> None:
        self.setting = setting
        self.sent: deque[tuple[float, np.ndarray]] = deque()
        self._last: tuple[float, np.ndarray, np.ndarray] | None = None  # (t, u, u̇) observed
        self.delay = 0.0  # s: the command delay L of the last prediction (0: none made)
        self.scan_pose = np.zeros(3)  # the pose the last predicted observation's scan was taken

    def active(self, obs: Observation) -> bool:
        """Whether this observation is predicted forward."""
        m = obs.plant
        if m is None or self.setting is False:
            return False
        return self.setting is True or m.late

    def record(self, obs: Observation, u: np.ndarray) -> None:
        """The command ``u`` (the robot's input, (v, ω) first) computed for ``obs``: it applies
        at t + L."""
        if obs.plant is not None:
            t_apply = obs.t + obs.plant.command_delay(obs.dt)
            self.sent.append((t_apply, np.array(u[:2], dtype=float)))

    def predict(self, obs: Observation, dynamics: Any = None) -> Observation:
        """``obs`` as of when the command computed now applies: the pose and velocity
        predicted at t + L (within ``dynamics``' speed bounds), the scan re-expressed from the
        predicted pose; ``t`` and everything else as observed. ``obs`` itself when inactive."""
        if not self.active(obs):
            self.delay = 0.0
            return obs
        m = obs.plant
        assert m is not None
        dt, t = obs.dt, obs.t
        L = m.command_delay(dt)
        stamp = t if obs.pose_stamp is None else min(float(obs.pose_stamp), t)
        vel = np.asarray(obs.velocity, dtype=float)[:2]
        act = Actuator(
            2,
            m.time_constant,
            np.array([m.max_accel, m.max_angular_accel]),
            np.array([m.max_jerk, m.max_angular_jerk]),
        )
        start = stamp
        if self._last is not None and self._last[0] <= stamp + EPS:
            start, act.u, act.rate = self._last[0], self._last[1].copy(), self._last[2].copy()
        else:
            act.u = vel.copy()
        self._prune(start)
        for t_apply, u in self.sent:
            act.queue.append((t_apply, u))
        clip = (lambda u: dynamics.clip(u)[:2]) if dynamics is not None else (lambda u: u)
        x = np.asarray(obs.pose, dtype=float)[:3].copy()
        self._roll(act, x.copy(), start, stamp, dt, m.substep, clip)  # the inputs alone
        # the scan was taken from the pose of its own stamp (a sweep's completion), between
        # the estimate's time and now
        taken = t if obs.scan is None or obs.scan.stamp is None else float(obs.scan.stamp)
        taken = min(max(taken, stamp), t)
        x = self._roll(act, x, stamp, taken, dt, m.substep, clip)
        self.scan_pose = x.copy()
        x = self._roll(act, x, taken, t, dt, m.substep, clip)
        act.u = vel.copy()
        self._last = (t, act.u.copy(), act.rate.copy())
        x = self._roll(act, x, t, t + L, dt, m.substep, clip)
        self.delay = L
        scan = None if obs.scan is None else reframe(obs.scan, self.scan_pose, x)
        return replace(obs, pose=x, velocity=act.u.copy(), scan=scan)

    def as_scanned(self, obs: Observation) -> Observation:
        """``obs`` with the pose its scan was taken from (predicted from the estimate by the
        last :meth:`predict` of it): the frame in which its beams start, for a memory of the
        returns. ``obs`` itself where nothing was predicted."""
        return replace(obs, pose=self.scan_pose.copy()) if self.active(obs) else obs

    def _prune(self, start: float) -> None:
        """Keep the commands applied after ``start`` and the last one applied by then."""
        while len(self.sent) > 1 and self.sent[1][0] <= start + EPS:
            self.sent.popleft()

    @staticmethod
    def _roll(
        act: Actuator,
        x: np.ndarray,
        a: float,
        b: float,
        dt: float,
        h: float,
        clip: Any,
    ) -> np.ndarray:
        """Run the actuators and the pose ``x`` from ``a`` to ``b``, a control period at a
        time, each split as the plant splits its step."""
        t0 = a
        while t0 < b - EPS:
            length = min(dt, b - t0)
            ts = act.boundaries(t0, length, h)
            for s, e in itertools.pairwise(ts):
                u = clip(act.segment(t0 + s, e - s))
                x = unicycle_step(x, u[0], u[1], e - s)
            act.u = clip(act.u)
            t0 += length
        return x


__all__ = ["Compensation", "Setting", "accel_limits", "held_accel", "reframe"]
