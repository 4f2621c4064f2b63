"""The critics of the window methods: the objective is a sum of small weighted terms (as
Navigation2's DWB scores trajectories), each normalised to [0, 1] over the admissible window.

Fox, Burgard & Thrun (1997) choose among the admissible pairs (v, ω) the maximum of

    G(v, ω) = σ(α · heading(v, ω) + β · dist(v, ω) + γ · velocity(v, ω)),

and every member of the family is that sum with other terms: a critic scores every candidate
arc of the window grid given a :class:`WindowContext` and returns one score per candidate
(an array of the grid's shape (n_v, n_ω)), **higher is better**. The controller normalises it
over the admissible pairs (:func:`normalised`, unless the critic sets ``normalise = False``),
multiplies it by the critic's weight and adds it to G.

Critics are named in the controller's parameters, ``critics: [heading, dist, velocity]``, and
their weights live there too, once: the paper's own parameter where the method has one (α, β,
γ of ``dwa``; α₁, α₂, α₃ of ``cvm``), otherwise ``weights: {name: w}``. A name is one of
:data:`WINDOW_CRITICS` or a user's class as ``package.module:Class`` (a :class:`WindowCritic`).
In Python, any object with ``name`` and ``score(ctx)`` is a critic (:class:`Critic`): it can be
added to a controller (``add_critic``) or reweighed (``reweigh``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import pydantic

from ...core.errors import ParameterError
from ...core.registry import Registry
from ...planning import NavigationFunction
from ...world.geometry import wrap_angle
from ..base import Observation
from .arcs import arc_pose
from .velocity_window import Window


@dataclass(frozen=True, eq=False)
class WindowContext:
    """What a critic sees: the window grid (``v``, ``w``, κ), the distance to collision ``dist``
    (m) and the ``admissible`` mask on it, the poses ``end`` (n_v, n_ω, 3) reached after the
    horizon (or at the obstacle), the observation, the robot's radius, and — for the global
    window — the ``navigation`` function (NF1 sampled at world points)."""

    obs: Observation
    goal: np.ndarray
    window: Window
    kappa: np.ndarray
    dist: np.ndarray
    admissible: np.ndarray
    end: np.ndarray
    t_end: np.ndarray
    horizon: float
    radius: float | np.ndarray
    cap: float
    points: np.ndarray
    navigation: NavigationFunction | None = None

    @property
    def v(self) -> np.ndarray:
        return self.window.v

    @property
    def w(self) -> np.ndarray:
        return self.window.w


@runtime_checkable
class Critic(Protocol):
    """One term of the objective: ``score(ctx)`` gives an array over the window grid, higher
    is better. It is normalised to [0, 1] over the admissible pairs (unless the critic sets
    ``normalise = False``) and added with its weight. An object's ``weight`` attribute, when it
    has one and it is not None, is the weight it brings to a controller it is added to."""

    @property
    def name(self) -> str: ...

    def score(self, ctx: WindowContext) -> np.ndarray: ...


class WindowCritic:
    """Base of the critics that can be named (:data:`WINDOW_CRITICS`, ``package.module:Class``).

    A subclass sets ``name``, implements ``score(ctx) -> array`` over the window grid (higher
    is better; finite where the pair is admissible) and may set ``normalise = False`` (its score
    is already on the scale it is weighed at) or define ``span(ctx)``: the smallest spread of
    its scores that counts as a full unit after normalisation. ``weight`` (None: the
    controller's parameter decides) is only the weight the critic brings when handed over in
    Python; the controller keeps every weight in its parameters."""

    name: ClassVar[str] = ""
    weight: float | None = None
    normalise: bool = True

    def score(self, ctx: WindowContext) -> np.ndarray:
        raise NotImplementedError

    def span(self, ctx: WindowContext) -> float:
        return 0.0


WINDOW_CRITICS: Registry[WindowCritic] = Registry("window critic", WindowCritic)
"""The critics of the window family by name: heading, dist, velocity (Fox 1997), nf1 (Brock &
Khatib 1999), speed, head (Simmons 1996)."""


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class HeadingCritic(WindowCritic):
    """heading(v, ω) = π − |∠(θ_end, goal − p_end)| (rad): faces the goal at the arc's end
    (Fox, Burgard & Thrun 1997; the end after the horizon T, or where the arc meets an
    obstacle). A full unit after normalisation is a spread of π/2."""

    weight: float | None = None
    name: ClassVar[str] = "heading"

    def score(self, ctx: WindowContext) -> np.ndarray:
        e = ctx.end
        to_goal = np.arctan2(ctx.goal[1] - e[..., 1], ctx.goal[0] - e[..., 0])
        return np.pi - np.abs(wrap_angle(to_goal - e[..., 2]))

    def span(self, ctx: WindowContext) -> float:
        return float(np.pi / 2)


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class DistCritic(WindowCritic):
    """dist(v, ω): the arc length (m) to the first obstacle on the curvature, capped at L
    (Fox's "large constant" for a free arc). Normalised over the window with a full unit of L/2
    (Fox); with ``normalise=False`` it is Simmons' D_lim(v, ω)/L ∈ [0, 1] as it is (``cvm``)."""

    weight: float | None = None
    normalise: bool = True
    name: ClassVar[str] = "dist"

    def score(self, ctx: WindowContext) -> np.ndarray:
        return ctx.dist if self.normalise else ctx.dist / ctx.cap

    def span(self, ctx: WindowContext) -> float:
        return 0.5 * ctx.cap


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class VelocityCritic(WindowCritic):
    """velocity(v, ω) = v (m/s): fast progress. With ``absolute`` the spread that counts as a
    full unit is the whole speed range v_max − v_min, not just the window's (the window is
    only 2 v̇ Δt tall, so a renormalised velocity term would weigh a 0.2 m/s difference as
    much as the full range and keep the robot at top speed where it cannot turn)."""

    weight: float | None = None
    absolute: bool = False
    name: ClassVar[str] = "velocity"

    def score(self, ctx: WindowContext) -> np.ndarray:
        return ctx.v

    def span(self, ctx: WindowContext) -> float:
        lo, hi = ctx.window.limits[:2]
        return float(hi - lo) if self.absolute else 0.0


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class NF1Critic(WindowCritic):
    """nf1(v, ω) = NF1(p) − min_k NF1(p_k) (m): progress along the navigation function, the
    best value reached at ``samples`` poses p_k along the arc (so an arc through the goal
    scores its full distance; Brock & Khatib's replacement for the heading term). A full unit
    after normalisation is half the way the robot can go in the horizon, v_max T / 2, so that
    a small difference between arcs (a few cells) is not blown up to the whole weight α."""

    weight: float | None = None
    samples: int = 12
    name: ClassVar[str] = "nf1"

    def score(self, ctx: WindowContext) -> np.ndarray:
        if ctx.navigation is None:
            raise ValueError("the nf1 critic needs a navigation function (global_dwa)")
        here = ctx.navigation.value(ctx.obs.pose[None, :2])[0]
        f = np.linspace(1.0 / self.samples, 1.0, self.samples)
        t = ctx.t_end[..., None] * f
        pk = arc_pose(ctx.obs.pose, ctx.v[..., None], ctx.w[..., None], t)
        return here - ctx.navigation.value(pk[..., :2]).min(axis=-1)

    def span(self, ctx: WindowContext) -> float:
        return 0.5 * ctx.horizon * ctx.window.limits[1]


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class SpeedCritic(WindowCritic):
    """speed(v) = v / v_max (Simmons 1996), in [0, 1] as it is."""

    weight: float | None = None
    normalise: bool = False
    name: ClassVar[str] = "speed"

    def score(self, ctx: WindowContext) -> np.ndarray:
        return ctx.v / ctx.window.limits[1]


@WINDOW_CRITICS.register
@dataclass(frozen=True)
class HeadCritic(WindowCritic):
    """head(ω) = 1 − |θ_goal − ω T_c| / π (Simmons 1996), θ_goal the goal's bearing from the
    robot and T_c a time constant (s; ``cvm``'s ``t_c``), in [0, 1] as it is."""

    weight: float | None = None
    t_c: float = 0.5
    normalise: bool = False
    name: ClassVar[str] = "head"

    def score(self, ctx: WindowContext) -> np.ndarray:
        pose = ctx.obs.pose
        bearing = np.arctan2(ctx.goal[1] - pose[1], ctx.goal[0] - pose[0]) - pose[2]
        return 1.0 - np.abs(wrap_angle(bearing - ctx.w * self.t_c)) / np.pi


# ---------------------------------------------------------------- critics as parameters
def critic_names(registry: Registry[Any]) -> Any:
    """The type of a ``critics`` parameter: names of ``registry`` (or ``package.module:Class``),
    written as a YAML list or as one comma-separated string (``--set dwa.critics=heading,dist``);
    an unknown name is refused with the known ones, a critic named twice too."""

    def split(value: Any) -> Any:
        if isinstance(value, str):
            return tuple(s.strip() for s in value.split(",") if s.strip())
        return value

    def known(names: tuple[str, ...]) -> tuple[str, ...]:
        seen: set[str] = set()
        for n in names:
            try:
                cls = registry.get(n)
            except ParameterError as e:
                raise ValueError(str(e)) from None
            if cls.name in seen:
                raise ValueError(f"{registry.kind} {cls.name!r} is named twice")
            seen.add(cls.name)
        return names

    return Annotated[
        tuple[str, ...], pydantic.BeforeValidator(split), pydantic.AfterValidator(known)
    ]


Weights = dict[str, Annotated[float, pydantic.Strict(), pydantic.Field(ge=0)]]
"""The type of a ``weights`` parameter: critic name → weight (≥ 0)."""


def check_weights(weights: Mapping[str, float], own: Mapping[str, str]) -> None:
    """A critic whose weight is a parameter of its own (``own``: critic → parameter) is not
    weighed in ``weights`` as well: each weight has one place."""
    for name in weights:
        if name in own:
            raise ValueError(
                f"weights: the weight of critic {name!r} is the parameter "
                f"{own[name]!r}; set {own[name]} instead"
            )


def normalised(score: np.ndarray, admissible: np.ndarray, span: float = 0.0) -> np.ndarray:
    """(s − min) / max(max − min, span) over the admissible pairs: 0 for the worst pair, 1 for
    the best unless their spread is below ``span`` (a difference the critic deems small is not
    blown up to a full unit); 0 everywhere where the critic cannot decide."""
    s = np.asarray(score, dtype=float)
    if not admissible.any():
        return np.zeros_like(s)
    vals = s[admissible]
    finite = vals[np.isfinite(vals)]
    if not len(finite):
        return np.zeros_like(s)
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo <= 1e-12:
        return np.zeros_like(s)
    out = (np.nan_to_num(s, nan=lo, posinf=hi, neginf=lo) - lo) / max(hi - lo, span)
    return np.clip(out, 0.0, 1.0)


def smooth(g: np.ndarray, sigma: float) -> np.ndarray:
    """σ of the objective: a Gaussian blur of ``sigma`` samples over the window grid."""
    if sigma <= 0:
        return g
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(g, sigma, mode="nearest")


__all__ = [
    "WINDOW_CRITICS",
    "Critic",
    "DistCritic",
    "HeadCritic",
    "HeadingCritic",
    "NF1Critic",
    "SpeedCritic",
    "VelocityCritic",
    "Weights",
    "WindowContext",
    "WindowCritic",
    "check_weights",
    "critic_names",
    "normalised",
    "smooth",
]
