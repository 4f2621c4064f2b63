"""MPPI's cost terms, its critics (as Navigation2's MPPI controller has them): each scores the
K sampled rollouts given a :class:`RolloutContext` and returns one cost per rollout, a (K,)
array of floats, **lower is better**; the rollout's cost is their sum (Williams et al. 2017),

    S^k = Σ_c cost_c(rollout k; w_c),

each term with its weight w_c where its equation puts it. The default terms are

    goal       Σ_t w_g D(x_t)/T           (D: cost-to-go or Euclidean distance to the goal, m)
    terminal   w_T D(x_T)
    obstacle   Σ_t w_o U_rep(ρ(x_t))       (U_rep = ½k_rep(1/ρ − 1/ρ_0)², ρ the clearance)
    collision  Σ_t w_c 1{ρ < c}(1 + (c − ρ)/δ)   (c: ``clearance``, the margin kept;
                                                   δ: ``collision_ramp``)
    effort     Σ_t w_e ‖u_t‖²
    smooth     Σ_t w_s ‖u_t − u_{t−1}‖²    (u_{−1}: the velocity applied last)
    control    Σ_t γ ū_tᵀ Σ⁻¹ ε_t           (the path-integral control cost)
    moving     the obstacle and collision terms on the discs tracked moving (:mod:`.mppi_moving`)

A :class:`StateCost` depends on the state alone through D(x) and ρ(x): the controller
tabulates its stage terms into one per-cell field c(x) (and its terminal terms into c_T(x)) on
the occupancy memory's grid whenever that changes, so that scoring K rollouts of T steps is one
gather of K·T cells; its :meth:`StateCost.cost` at the rollout's points is the same sum (up to
the field's float32 and its cells). Every other term is computed on the rollouts.

They are named in the parameters, ``critics: [goal, terminal, obstacle, …]`` (one of
:data:`MPPI_COSTS`, or a user's :class:`MPPICost` as ``package.module:Class``), and weighed
there once: by the parameter of the term's own (``goal_weight``, …, ``gamma``), otherwise by
``weights: {name: w}`` (default: the class's ``weight``, else 1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ...core.registry import Registry
from ...perception import MovingObstacles
from ..field.potential import repulsive_potential
from .mppi_moving import moving_cost


def _collision(rho: np.ndarray, ramp: float) -> np.ndarray:
    """1{ρ < 0}(1 − ρ/δ): every step inside an obstacle, deeper is worse (a sample can still
    climb out), by one more unit for every δ (``ramp``, m) deeper."""
    return np.where(rho < 0, 1.0 - rho / ramp, 0.0)


@dataclass(frozen=True, eq=False)
class RolloutContext:
    """What a cost term sees: the K rollouts' positions ``x``, ``y`` (K, T) at t = h … T h
    (h = ``params.model_dt``), their inputs ``u`` and noise ``eps`` (2, K, T; channel first:
    v, ω), the velocity applied last ``u_prev`` (2,), the nominal sequence ``u_nom`` (T, 2),
    the controller's ``params``, the robot's ``radius`` (m), the ``moving`` obstacles tracked,
    and the goal cost D and clearance ρ at any points (``goal_cost_at``, ``clearance_at``)."""

    x: np.ndarray
    y: np.ndarray
    u: np.ndarray
    eps: np.ndarray
    u_prev: np.ndarray
    u_nom: np.ndarray
    params: Any
    radius: float
    moving: MovingObstacles
    goal_cost_at: Callable[[np.ndarray, np.ndarray], np.ndarray]
    clearance_at: Callable[[np.ndarray, np.ndarray], np.ndarray]


class MPPICost:
    """Base of MPPI's cost terms: ``cost(ctx, weight)`` gives one cost per rollout, (K,)
    floats, finite, lower is better, and 0 when ``weight`` is 0. ``weight`` (a class
    attribute; None: 1) is the default of a term that has no weight parameter of its own."""

    name: ClassVar[str] = ""
    weight: ClassVar[float | None] = None

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        raise NotImplementedError


class StateCost(MPPICost):
    """A term c(x) = f(D(x), ρ(x)) of the state alone, summed over the rollout's steps (or
    taken at its end, ``terminal``): ``state(D, rho, weight, params)`` is elementwise, so it is
    tabulated on the grid and read by one gather (:class:`~.mppi.MPPI`)."""

    terminal: ClassVar[bool] = False

    def state(self, D: np.ndarray, rho: np.ndarray, weight: float, params: Any) -> np.ndarray:
        raise NotImplementedError

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        c = self.state(
            ctx.goal_cost_at(ctx.x, ctx.y), ctx.clearance_at(ctx.x, ctx.y), weight, ctx.params
        )
        c = np.broadcast_to(c, ctx.x.shape)
        return np.asarray(c[:, -1] if self.terminal else c.sum(axis=1), dtype=np.float64)


MPPI_COSTS: Registry[MPPICost] = Registry("mppi critic", MPPICost)
"""MPPI's cost terms by name: goal, terminal, obstacle, collision, effort, smooth, control,
moving."""


@MPPI_COSTS.register
class GoalCost(StateCost):
    """goal: w_g D(x)/T at every step, D the cost-to-go (m) or the Euclidean distance."""

    name = "goal"

    def state(self, D: np.ndarray, rho: np.ndarray, weight: float, params: Any) -> np.ndarray:
        return weight * D / params.time_steps


@MPPI_COSTS.register
class TerminalCost(StateCost):
    """terminal: w_T D(x_T) at the rollout's end."""

    name = "terminal"
    terminal = True

    def state(self, D: np.ndarray, rho: np.ndarray, weight: float, params: Any) -> np.ndarray:
        return weight * D


@MPPI_COSTS.register
class ObstacleCost(StateCost):
    """obstacle: w_o U_rep(ρ(x)), the potential field's repulsive potential (eq. 5) on the
    clearance ρ (m) from the robot's boundary to the nearest remembered return."""

    name = "obstacle"

    def state(self, D: np.ndarray, rho: np.ndarray, weight: float, params: Any) -> np.ndarray:
        return weight * repulsive_potential(rho, params.k_rep, params.rho_0)


@MPPI_COSTS.register
class CollisionCost(StateCost):
    """collision: w_c 1{ρ < c}(1 + (c − ρ)/δ) at every step whose disc comes within the
    clearance c (``clearance``) of an obstacle: a step inside the grown obstacle collides."""

    name = "collision"

    def state(self, D: np.ndarray, rho: np.ndarray, weight: float, params: Any) -> np.ndarray:
        ramp = float(getattr(params, "collision_ramp", 0.05))
        return weight * _collision(rho - float(getattr(params, "clearance", 0.0)), ramp)


@MPPI_COSTS.register
class EffortCost(MPPICost):
    """effort: w_e Σ_t ‖u_t‖²."""

    name = "effort"

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        return weight * np.einsum("ckt,ckt->k", ctx.u, ctx.u)


@MPPI_COSTS.register
class SmoothCost(MPPICost):
    """smooth: w_s Σ_t ‖u_t − u_{t−1}‖², u_{−1} the velocity applied last."""

    name = "smooth"

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        u = ctx.u
        du0 = u[:, :, 0] - ctx.u_prev[:, None]
        du = u[:, :, 1:] - u[:, :, :-1]
        return weight * (np.einsum("ckt,ckt->k", du, du) + np.einsum("ck,ck->k", du0, du0))


@MPPI_COSTS.register
class ControlCost(MPPICost):
    """control: γ Σ_t ū_tᵀ Σ⁻¹ ε_t, the path-integral control cost of Williams et al. (2017),
    Σ = diag(σ_v², σ_ω²) the sampling noise's covariance."""

    name = "control"

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        sig_inv = 1.0 / np.square(np.asarray(ctx.params.std, dtype=float))
        return np.einsum("ckt,ct->k", ctx.eps, weight * ctx.u_nom.T * sig_inv[:, None])


@MPPI_COSTS.register
class MovingCost(MPPICost):
    """moving: Σ_t Σ_j [w_o U_rep(ρ_j(x_t)) + w_c 1{ρ_j < c}(1 + (c − ρ_j)/δ)] on the
    predicted discs c_j + u_j t tracked moving (c: ``clearance``;
    :func:`.mppi_moving.moving_cost`), times its weight."""

    name = "moving"

    def cost(self, ctx: RolloutContext, weight: float) -> np.ndarray:
        p = ctx.params
        return weight * moving_cost(
            ctx.x,
            ctx.y,
            p.model_dt,
            ctx.moving,
            ctx.radius,
            p.k_rep,
            p.rho_0,
            p.obstacle_weight,
            p.collision_cost,
            p.moving_sigma,
            p.moving_margin,
            p.moving_speed_std,
            float(getattr(p, "clearance", 0.0)),
            float(getattr(p, "collision_ramp", 0.05)),
        )


def tabulate(
    terms: list[tuple[StateCost, float]], D: np.ndarray, rho: np.ndarray, params: Any
) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The per-cell fields (flattened, float32) of the state terms: the stage cost
    c(x) = Σ_stage f(D, ρ) and the terminal cost c_T(x) = Σ_terminal f(D, ρ), summed in the
    order of ``terms``; None where there is no such term."""
    out: list[np.ndarray | None] = [None, None]
    for c, w in terms:
        f = c.state(D, rho, w, params)
        k = int(c.terminal)
        out[k] = f if out[k] is None else out[k] + f
    stage, terminal = (None if f is None else np.asarray(f).astype(np.float32).ravel() for f in out)
    return stage, terminal


__all__ = [
    "MPPI_COSTS",
    "CollisionCost",
    "ControlCost",
    "EffortCost",
    "GoalCost",
    "MPPICost",
    "MovingCost",
    "ObstacleCost",
    "RolloutContext",
    "SmoothCost",
    "StateCost",
    "TerminalCost",
    "tabulate",
]
