"""Robot motion models x(k+1) = f(x(k), u(k)) (Mitjans 2014's eq. 1), all with state x = [x, y, θ].

Every model is a frozen dataclass with ``deriv(x, u)``, ``step(x, u, dt)`` and ``clip(u)``; the
functions broadcast over leading axes, so (K, 3) states and (K, 2) inputs roll out K robots at
once. ``to_unicycle``/``from_unicycle`` translate to and from the (v, ω) that most controllers
reason in, so one controller drives any model.

The models are a registry (:data:`DYNAMICS`, also ``MODELS``): a scenario's
``dynamics: {model: NAME}`` names a registered one, or a user's class as
``package.module:Class`` (a :class:`DynamicsModel`). The protocol, the registry and the
:class:`RobotModel` live in :mod:`.base`, importable from here as well; this module holds the
built-in models and the exact unicycle step they share (:func:`unicycle_step`, and
:func:`unicycle_steps` for N robots, compiled in :mod:`._dynamics_jit`).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import model_validator

from ..core.params import param, params_model
from ..world.geometry import wrap_angle
from .base import DYNAMICS, MODELS, Dynamics, DynamicsModel, RobotModel


@params_model
class _SpeedRange(DynamicsModel):
    """A forward speed range: ``min_speed`` ≤ ``max_speed`` (a negative ``min_speed`` reverses)."""

    @model_validator(mode="after")
    def _ordered(self) -> _SpeedRange:
        lo, hi = getattr(self, "min_speed", 0.0), self.max_speed
        if lo > hi:
            raise ValueError(f"min_speed ({lo:g} m/s) must not exceed max_speed ({hi:g} m/s)")
        return self


def unicycle_step(
    x: np.ndarray, v: float | np.ndarray, w: float | np.ndarray, dt: float | np.ndarray
) -> np.ndarray:
    """Exact integration of ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω for constant (v, ω) over dt.

    For ω ≠ 0 the robot moves on an arc of radius v/ω:
    x⁺ = x + v/ω (sin(θ + ω dt) − sin θ),  y⁺ = y − v/ω (cos(θ + ω dt) − cos θ).
    """
    x = np.asarray(x, dtype=float)
    if x.ndim == 1 and np.ndim(v) == 0 and np.ndim(w) == 0 and np.ndim(dt) == 0:
        return _unicycle_step_scalar(x, float(v), float(w), float(dt))
    th = x[..., 2]
    dth = w * dt
    small = np.abs(dth) < 1e-9
    safe = np.where(small, 1.0, dth)
    # chord factors: sin(dθ)/dθ and (1 − cos dθ)/dθ, well conditioned for small dθ
    s1 = np.where(small, 1.0 - dth**2 / 6.0, np.sin(safe) / safe)
    s2 = np.where(small, dth / 2.0, (1.0 - np.cos(safe)) / safe)
    d = v * dt
    c, s = np.cos(th), np.sin(th)
    out = np.empty(np.broadcast_shapes(x.shape, np.shape(d) + (3,)))
    out[..., 0] = x[..., 0] + d * (c * s1 - s * s2)
    out[..., 1] = x[..., 1] + d * (s * s1 + c * s2)
    out[..., 2] = wrap_angle(th + dth)
    return out


def unicycle_steps(
    x: np.ndarray, u: np.ndarray, dt: float, backend: str | None = None
) -> np.ndarray:
    """N unicycles' states (N, 3) after one step under u = [v, ω] (N, 2): row by row the
    one-robot formulas of :func:`unicycle_step` (:mod:`sidestep.robot._dynamics_jit`, compiled), or
    its array path (``backend="numpy"``, equal to rounding). None: as :mod:`sidestep.core.kernels`
    chooses."""
    from ..core import kernels

    jit = kernels.compiled("sidestep.robot._dynamics_jit", backend)
    if jit is not None:
        return jit.unicycle_steps_compiled(x, u, dt)
    u = np.asarray(u, dtype=float)
    return unicycle_step(np.asarray(x, dtype=float), u[:, 0], u[:, 1], dt)


def _unicycle_step_scalar(x: np.ndarray, v: float, w: float, dt: float) -> np.ndarray:
    th, dth = float(x[2]), w * dt
    if abs(dth) < 1e-9:
        s1, s2 = 1.0 - dth * dth / 6.0, dth / 2.0
    else:
        s1, s2 = math.sin(dth) / dth, (1.0 - math.cos(dth)) / dth
    c, s, d = math.cos(th), math.sin(th), v * dt
    th2 = math.pi - math.fmod(math.pi - (th + dth), 2 * math.pi)
    if th2 > math.pi:
        th2 -= 2 * math.pi
    elif th2 <= -math.pi:
        th2 += 2 * math.pi
    return np.array([x[0] + d * (c * s1 - s * s2), x[1] + d * (s * s1 + c * s2), th2])


@DYNAMICS.register
@params_model
class Unicycle(_SpeedRange):
    """ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω; u = [v, ω] (m/s, rad/s); integrated exactly.

    ``max_accel`` (m/s²) and ``max_angular_accel`` (rad/s²) are the robot's limits that
    velocity-space controllers respect; the kinematic model itself only saturates u.
    """

    max_speed: float = param(1.0, "top speed v_max (m/s)", gt=0)
    min_speed: float = param(0.0, "lowest speed v_min (m/s); negative: it may reverse")
    max_omega: float = param(2.0, "top turn rate ω_max (rad/s)", gt=0)
    max_accel: float = param(
        2.0, "acceleration limit (m/s²) for velocity-space controllers", gt=0, allow_inf=True
    )
    max_angular_accel: float = param(
        4.0, "angular acceleration limit (rad/s²)", gt=0, allow_inf=True
    )

    name: ClassVar[str] = "unicycle"
    n_u: ClassVar[int] = 2

    @property
    def u_low(self) -> np.ndarray:
        return np.array([self.min_speed, -self.max_omega])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_speed, self.max_omega])

    @property
    def min_turning_radius(self) -> float:
        return 0.0

    def clip(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if u.shape == (2,):
            return np.array(
                [
                    min(max(u[0], self.min_speed), self.max_speed),
                    min(max(u[1], -self.max_omega), self.max_omega),
                ]
            )
        return np.clip(u, self.u_low, self.u_high)

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        th = x[..., 2]
        return np.stack([u[..., 0] * np.cos(th), u[..., 0] * np.sin(th), u[..., 1]], axis=-1)

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return unicycle_step(x, u[..., 0], u[..., 1], dt)

    def to_unicycle(self, x: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        return float(u[0]), float(u[1])

    def from_unicycle(self, x: np.ndarray, v: float, w: float) -> np.ndarray:
        return self.clip(np.array([v, w], dtype=float))


@DYNAMICS.register
@params_model
class SingleIntegrator(DynamicsModel):
    """ẋ = u_x, ẏ = u_y, ‖u‖ ≤ max_speed (m/s). The heading θ follows the direction of motion,
    so a sensor mounted on the robot faces where it goes (it is kept when the robot stops)."""

    max_speed: float = param(1.0, "top speed ‖u‖ (m/s)", gt=0)
    max_accel: float = param(np.inf, "acceleration limit (m/s²); inf: none", gt=0, allow_inf=True)

    name: ClassVar[str] = "single_integrator"
    n_u: ClassVar[int] = 2
    heading_from_motion: ClassVar[bool] = True

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_speed, -self.max_speed])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_speed, self.max_speed])

    @property
    def min_turning_radius(self) -> float:
        return 0.0

    def clip(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        n = np.linalg.norm(u, axis=-1, keepdims=True)
        return u * np.minimum(1.0, self.max_speed / np.maximum(n, 1e-300))

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.concatenate([u, np.zeros(u.shape[:-1] + (1,))], axis=-1)

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        x, u = np.asarray(x, dtype=float), np.asarray(u, dtype=float)
        out = np.array(np.broadcast_to(x, np.broadcast_shapes(x.shape, u.shape[:-1] + (3,))))
        out[..., :2] = x[..., :2] + u * dt
        moving = np.hypot(u[..., 0], u[..., 1]) > 1e-9
        out[..., 2] = np.where(moving, np.arctan2(u[..., 1], u[..., 0]), x[..., 2])
        return out

    def to_unicycle(self, x: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        return float(np.hypot(u[0], u[1])), 0.0

    def from_unicycle(self, x: np.ndarray, v: float, w: float) -> np.ndarray:
        """Move at speed v along the heading a unicycle reaches after turning at ω for 0.1 s
        (controllers that can steer a holonomic robot directly use ``Controller.steer``)."""
        th = float(x[2]) + float(w) * 0.1
        return self.clip(np.array([v * np.cos(th), v * np.sin(th)]))


@DYNAMICS.register
@params_model
class DifferentialDrive(DynamicsModel):
    """Two driven wheels of radius ``wheel_radius`` (m), ``wheel_base`` (m) apart; u = [ω_L, ω_R]
    wheel speeds (rad/s), |ω_wheel| ≤ max_wheel_speed. v = r(ω_R + ω_L)/2, ω = r(ω_R − ω_L)/b;
    integrated exactly as the equivalent unicycle."""

    wheel_radius: float = param(0.05, "wheel radius r (m)", gt=0)
    wheel_base: float = param(0.3, "distance b between the wheels (m)", gt=0)
    max_wheel_speed: float = param(20.0, "top wheel speed (rad/s)", gt=0)
    max_accel: float = param(2.0, "acceleration limit (m/s²)", gt=0, allow_inf=True)
    max_angular_accel: float = param(
        4.0, "angular acceleration limit (rad/s²)", gt=0, allow_inf=True
    )

    name: ClassVar[str] = "differential_drive"
    n_u: ClassVar[int] = 2

    @property
    def u_low(self) -> np.ndarray:
        return np.array([-self.max_wheel_speed, -self.max_wheel_speed])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_wheel_speed, self.max_wheel_speed])

    @property
    def max_speed(self) -> float:
        return self.wheel_radius * self.max_wheel_speed

    @property
    def max_omega(self) -> float:
        return 2 * self.wheel_radius * self.max_wheel_speed / self.wheel_base

    @property
    def min_turning_radius(self) -> float:
        return 0.0

    def clip(self, u: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(u, dtype=float), self.u_low, self.u_high)

    def _vw(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        u = np.asarray(u, dtype=float)
        r, b = self.wheel_radius, self.wheel_base
        return r * (u[..., 1] + u[..., 0]) / 2, r * (u[..., 1] - u[..., 0]) / b

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        v, w = self._vw(u)
        return Unicycle().deriv(x, np.stack([v, w], axis=-1))

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        v, w = self._vw(u)
        return unicycle_step(x, v, w, dt)

    def to_unicycle(self, x: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        v, w = self._vw(u)
        return float(v), float(w)

    def from_unicycle(self, x: np.ndarray, v: float, w: float) -> np.ndarray:
        r, b = self.wheel_radius, self.wheel_base
        u = np.array([(v - w * b / 2) / r, (v + w * b / 2) / r])
        # scale both wheels together so the arc's curvature is kept under saturation
        peak = np.max(np.abs(u))
        return u * min(1.0, self.max_wheel_speed / peak) if peak > 0 else u


@DYNAMICS.register
@params_model
class Bicycle(_SpeedRange):
    """Kinematic bicycle about the rear axle: θ̇ = v tan δ / L; u = [v, δ] (m/s, rad) with
    |δ| ≤ max_steer — the Ackermann constraint, so the robot cannot turn tighter than
    R_min = L / tan δ_max. Integrated exactly (a constant δ is an arc)."""

    wheelbase: float = param(0.5, "wheelbase L (m)", gt=0)
    max_speed: float = param(1.0, "top speed (m/s)", gt=0)
    min_speed: float = param(0.0, "lowest speed (m/s); negative: it may reverse")
    max_steer: float = param(0.5, "steering limit δ_max (rad)", gt=0, lt=math.pi / 2)
    max_accel: float = param(2.0, "acceleration limit (m/s²)", gt=0, allow_inf=True)
    max_angular_accel: float = param(
        4.0, "angular acceleration limit (rad/s²)", gt=0, allow_inf=True
    )

    name: ClassVar[str] = "bicycle"
    n_u: ClassVar[int] = 2

    @property
    def u_low(self) -> np.ndarray:
        return np.array([self.min_speed, -self.max_steer])

    @property
    def u_high(self) -> np.ndarray:
        return np.array([self.max_speed, self.max_steer])

    @property
    def max_omega(self) -> float:
        return self.max_speed * np.tan(self.max_steer) / self.wheelbase

    @property
    def min_turning_radius(self) -> float:
        return self.wheelbase / np.tan(self.max_steer)

    def clip(self, u: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(u, dtype=float), self.u_low, self.u_high)

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        w = u[..., 0] * np.tan(u[..., 1]) / self.wheelbase
        return Unicycle().deriv(x, np.stack([u[..., 0], w], axis=-1))

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return unicycle_step(x, u[..., 0], u[..., 0] * np.tan(u[..., 1]) / self.wheelbase, dt)

    def to_unicycle(self, x: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        return float(u[0]), float(u[0] * np.tan(u[1]) / self.wheelbase)

    def from_unicycle(self, x: np.ndarray, v: float, w: float) -> np.ndarray:
        v = float(np.clip(v, self.min_speed, self.max_speed))
        if abs(v) < 1e-6:
            delta = np.sign(w) * self.max_steer if w else 0.0
        else:
            delta = np.arctan(w * self.wheelbase / v)
        return self.clip(np.array([v, delta]))


__all__ = [
    "DYNAMICS",
    "MODELS",
    "Bicycle",
    "DifferentialDrive",
    "Dynamics",
    "DynamicsModel",
    "RobotModel",
    "SingleIntegrator",
    "Unicycle",
    "unicycle_step",
    "unicycle_steps",
]
