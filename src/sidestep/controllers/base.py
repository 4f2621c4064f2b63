"""The controller interface: pose, velocity, goal and sensor readings in; a command out.

A controller never reads the simulator: it sees an :class:`Observation` — exactly what a real
robot has (a pose estimate, its velocity, a goal, a range scan, optionally proximity readings or
a map) — and returns the input vector of its robot's dynamics. Its internals after each call
are in ``controller.info`` for plots: a dataclass of its family (``BugInfo``, ``HistogramInfo``,
``WindowInfo``, ``MPCInfo``, ...), made afresh by every call. Controllers are built by name from
the registry with validated parameters: an unknown parameter is an error that names it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Any, Callable, ClassVar, Mapping

import numpy as np

from ..params import FieldDoc, Invalid, Spec, as_dict, fields_of, override, params_model, validate
from ..dynamics import MODELS, RobotModel, SingleIntegrator, Unicycle
from ..errors import ParameterError
from ..geometry import wrap_angle
from ..sensors import Proximity, Scan
from .arrival import arrive


@dataclass(frozen=True, eq=False)
class Observation:
    """What the robot knows at time ``t`` (s).

    ``pose`` [x, y, θ] (m, rad); ``velocity`` [v, ω] (m/s, rad/s), the last applied command in
    unicycle terms; ``goal`` [x, y]; ``goal_tolerance`` (m), the distance within which the goal
    counts as reached (the goal checker's, which Navigation2 also hands its controllers);
    ``scan`` from a RangeFinder, ``proximity`` from a ProximitySensor and ``map`` (a prior
    world or grid) when the controller declared them.
    """

    t: float
    pose: np.ndarray
    velocity: np.ndarray
    goal: np.ndarray
    dt: float = 0.1
    scan: Scan | None = None
    proximity: Proximity | None = None
    map: Any = None
    goal_tolerance: float = 0.1


class ControllerFailure(Exception):
    """Raised by a controller that knows it cannot succeed; ends the episode with a reason."""

    status = "error"


class GoalUnreachable(ControllerFailure):
    """The controller has established that the goal cannot be reached (e.g. a Bug algorithm
    that went once around an obstacle enclosing the goal)."""

    status = "unreachable"


@params_model
class NoParams(Spec):
    """A controller without parameters."""


class UnsupportedRobot(ParameterError):
    """The controller cannot drive this robot's dynamics model."""


def model_name(dynamics: Any) -> str:
    """The scenario name of a dynamics model (``unicycle``, ``bicycle``, ...)."""
    for name, cls in MODELS.items():
        if type(dynamics) is cls:
            return name
    return type(dynamics).__name__


class Controller:
    """Base class. Subclasses set ``name``, ``Params`` (a parameter model, see
    :mod:`sidestep.params`), ``supports`` (the dynamics models it drives, by scenario name),
    implement :meth:`compute` and, when they read more than the pose, velocity and goal, the
    :attr:`needs` property. :meth:`reset` is called with the goal and the robot before each run
    and creates all of the controller's run state; ``__init__`` builds only what depends on the
    parameters alone. Each :meth:`compute` sets :attr:`info` to a new dataclass instance of its
    family (None before the first call). :func:`sidestep.check_controller` tests the whole
    contract.

    Arriving is part of every method: the :meth:`compute` a subclass defines is wrapped so that
    its command goes through the arrival law of :mod:`.arrival` (slow to the goal, stop inside
    ``Observation.goal_tolerance``; no circling it). A class that sets :attr:`arrival` False
    (a test fixture driving a fixed command) returns its commands as they are."""

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    Params: ClassVar[type] = NoParams
    supports: ClassVar[frozenset[str]] = frozenset(MODELS)
    arrival: ClassVar[bool] = True  # the command goes through the arrival law

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        own = cls.__dict__.get("compute")
        if own is not None and not getattr(own, "arrives", False):
            cls.compute = _arriving(own)  # type: ignore[method-assign]

    def __init__(self, params: Any = None, **overrides: Any) -> None:
        if params is None:
            params = self.Params()
        elif not isinstance(params, self.Params):
            params = validate_params(type(self), params)
        if overrides:
            params = override_params(type(self), params, overrides)
        self.params = params
        self.info: Any = None  # a dataclass instance, made afresh by each compute
        self.goal = np.zeros(2)
        self.robot = RobotModel(Unicycle())

    # ---------------------------------------------------------------------------- interface
    def reset(self, goal: np.ndarray, robot: RobotModel | None = None) -> None:
        """Start a new run toward ``goal`` [x, y] with ``robot``; clears the controller's memory.

        Raises :class:`UnsupportedRobot` for a dynamics model outside :attr:`supports`."""
        if robot is not None and model_name(robot.dynamics) not in self.supports:
            raise UnsupportedRobot(
                f"controller {self.name!r} cannot drive a {model_name(robot.dynamics)} robot "
                f"(it drives: {', '.join(sorted(self.supports))})")
        self.goal = np.asarray(goal, dtype=float)[:2].copy()
        if robot is not None:
            self.robot = robot
        self.info = None

    @property
    def needs(self) -> frozenset[str]:
        """The readings — ``scan``, ``proximity``, ``map`` — this controller reads with its
        parameters (``self.params``); a producer of observations (the simulator, a ROS node)
        hands it only these. The base reads none: the pose, velocity and goal only."""
        return frozenset()

    def compute(self, obs: Observation) -> np.ndarray:
        """The robot's input for observation ``obs``: a 1-D float array of
        ``robot.dynamics.n_u`` values within its bounds (``[v, ω]`` for a unicycle).

        ``obs`` holds exactly what :attr:`needs` declares (a scan, proximity readings, a map)
        beside the pose, velocity and goal; it may come from the simulator, a ROS node or a log.
        After the call :attr:`info` is a new dataclass instance that describes the controller's
        internals at this step (for plots; never changed afterwards, so a recorder keeps it
        as it is). Raise
        :class:`ControllerFailure` (or :class:`GoalUnreachable`) to end a run with a reason::

            ctrl = sidestep.make("potential_field", sensing="scan")
            ctrl.reset(goal=[3.0, 1.0], robot=RobotModel(Unicycle(), radius=0.2))
            u = ctrl.compute(Observation(t=0.0, pose=pose, velocity=vw, goal=goal, scan=scan))
        """
        raise NotImplementedError

    def progress(self) -> float | None:
        """The progress (m) the method vouches it has made since :meth:`reset` by its own
        measure, beside the distance to the goal; None (the base) when it vouches for none.

        Non-decreasing over a run. A producer of observations that ends runs without progress
        (the simulator's stuck check) counts a gain here as progress: a boundary follower going
        round an obstacle (Bug1's circumnavigation) moves away from the goal for a while and is
        not stuck. A Bug reports the arc it followed along boundaries, each place counted on its
        first two passes only, so a loop that repeats is no progress
        (:class:`~sidestep.controllers.bug.BoundaryOdometer`). Asked after each :meth:`compute`.
        """
        return None

    def stats(self) -> dict[str, float]:
        """Counters over the run so far (e.g. solver failures), added to the episode metrics;
        asked after :meth:`reset`."""
        return {}

    # ------------------------------------------------------------------------------ helpers
    @property
    def dynamics(self) -> Any:
        return self.robot.dynamics

    def drive(self, obs: Observation, v: float, w: float) -> np.ndarray:
        """The robot's input that realises the unicycle command (v, ω), saturated."""
        return self.dynamics.from_unicycle(obs.pose, v, w)

    def steer(self, obs: Observation, speed: float, heading: float, k_omega: float) -> np.ndarray:
        """Move at ``speed`` toward world ``heading``: a holonomic robot goes there directly;
        a unicycle-like robot gets ω = k_ω·wrap(heading − θ) (the seed's P law)."""
        if isinstance(self.dynamics, SingleIntegrator):
            return self.dynamics.clip(speed * np.array([np.cos(heading), np.sin(heading)]))
        err = wrap_angle(heading - obs.pose[2])
        return self.drive(obs, speed, k_omega * err)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params})"


def _arriving(compute: Callable[[Controller, Observation], np.ndarray]
              ) -> Callable[[Controller, Observation], np.ndarray]:
    """``compute`` followed by the arrival law (:func:`.arrival.arrive`)."""

    @functools.wraps(compute)
    def arriving(self: Controller, obs: Observation) -> np.ndarray:
        u = np.asarray(compute(self, obs), dtype=float)
        # |clip(u) − u| ≤ 1e-9 on a finite u: np.allclose(clip(u), u, rtol=0, atol=1e-9)
        if not self.arrival or u.shape != (self.dynamics.n_u,) or not np.all(np.isfinite(u)) \
                or not np.all(np.abs(self.dynamics.clip(u) - u) <= 1e-9):
            return u  # an ill-formed or out-of-bounds command reaches the producer as it is
        return arrive(self.dynamics, np.asarray(obs.pose, dtype=float), obs.goal,
                      obs.goal_tolerance, u)

    arriving.arrives = True  # type: ignore[attr-defined]
    return arriving


# ------------------------------------------------------------------------------ the registry
REGISTRY: dict[str, type[Controller]] = {}


def register(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available by ``cls.name``; a name is registered once."""
    if not cls.name:
        raise TypeError(f"{cls.__name__} has no name")
    old = REGISTRY.get(cls.name)
    # the same class defined again (its module reloaded) replaces itself; another class may not
    if old is not None and (old.__module__, old.__qualname__) != (cls.__module__, cls.__qualname__):
        raise TypeError(f"controller name {cls.name!r} is already registered by "
                        f"{old.__module__}.{old.__qualname__}")
    REGISTRY[cls.name] = cls
    return cls


def controller_class(name: str) -> type[Controller]:
    from . import _load_all

    _load_all()
    if name not in REGISTRY:
        known = ", ".join(sorted(REGISTRY))
        raise ParameterError(f"unknown controller {name!r} (known: {known})")
    return REGISTRY[name]


def validate_params(cls: type[Controller], values: Any, where: str = "") -> Any:
    """Validate ``values`` (a mapping or a ``cls.Params``) into ``cls.Params``; an unknown or
    ill-typed parameter names itself."""
    try:
        return validate(cls.Params, values)
    except Invalid as e:
        prefix = f"{where}: " if where else ""
        raise ParameterError(f"{prefix}controller {cls.name!r}: parameter {e}") from None


def override_params(cls: type[Controller], params: Any, changes: Mapping[str, Any],
                    where: str = "") -> Any:
    """``params`` with ``changes`` applied and validated again."""
    try:
        return override(validate(cls.Params, params), changes)
    except Invalid as e:
        prefix = f"{where}: " if where else ""
        raise ParameterError(f"{prefix}controller {cls.name!r}: parameter {e}") from None


def make(name: str, params: Any = None, *, monitor: Any = None, **overrides: Any) -> Controller:
    """Build the registered controller ``name``: ``params`` is its validated ``Params`` or a
    mapping of them; ``overrides`` are applied on top and validated again. ``monitor`` (True,
    a mapping of :class:`~sidestep.controllers.safety.SafetyParams` or those) wraps it in a
    :class:`~sidestep.controllers.safety.CollisionMonitor`; None (the default) leaves it bare.
    (Not ``safety``: VFH's and others' ``safety`` is a parameter of their own.)"""
    cls = controller_class(name)
    p = validate_params(cls, params if params is not None else {})
    ctrl = cls(override_params(cls, p, overrides) if overrides else p)
    if monitor is None or monitor is False:
        return ctrl
    from .safety import monitored

    return monitored(ctrl, monitor)


def describe(name: str) -> list[FieldDoc]:
    """Every parameter of controller ``name``: name, type, default, doc (unit included), bounds."""
    return fields_of(controller_class(name).Params)


__all__ = [
    "Observation",
    "Controller",
    "ControllerFailure",
    "GoalUnreachable",
    "UnsupportedRobot",
    "model_name",
    "REGISTRY",
    "register",
    "make",
    "describe",
    "controller_class",
    "validate_params",
    "override_params",
    "as_dict",
    "replace",
]
