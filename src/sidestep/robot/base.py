"""The dynamics models' extension point: the :class:`DynamicsModel` protocol, the
:data:`DYNAMICS` registry, and the :class:`RobotModel` a controller is given (its dynamics and
body).

A scenario file names a model by ``dynamics: {model: NAME}``: a registered one (the built-ins of
:mod:`.dynamics`), or a user's class as ``package.module:Class``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ..core.params import Spec, param, params_model
from ..core.registry import Registry


@params_model
class DynamicsModel(Spec):
    """Base of every dynamics model. An entry is a ``@params_model`` class whose fields are its
    limits (validated from the scenario file's ``dynamics`` mapping), with state
    x = [x, y, θ] (m, rad), and defines:

    - ``name`` (class attribute): its name in scenario files (``dynamics: {model: NAME}``);
    - ``n_u`` (class attribute): the length of the input u; ``u_low`` and ``u_high``, its bounds
      (arrays of ``n_u``);
    - ``clip(u)``: u brought within the bounds (an input within them is returned as it is);
    - ``deriv(x, u)``: ẋ, shape (…, 3); ``step(x, u, dt)``: the state after ``dt`` s under a
      constant u, heading wrapped to (−π, π]; both broadcast over leading axes ((K, 3) states
      and (K, n_u) inputs give K robots), and ``step`` with a zero input leaves x unchanged;
    - ``to_unicycle(x, u)`` → (v, ω) and ``from_unicycle(x, v, ω)`` → u, within the bounds: the
      translation that lets a controller reasoning in (v, ω) drive the model;
    - ``max_speed`` (m/s) and ``min_turning_radius`` (m), read by controllers.

    ``heading_from_motion`` is True for a model whose ``step`` sets θ to the direction of motion
    instead of integrating ``deriv``'s θ̇ (the single integrator); ``deriv`` then gives its
    position's rate only. The contract test (``tests/test_registries.py``) checks every entry.
    """

    name: ClassVar[str] = ""
    n_u: ClassVar[int] = 2
    heading_from_motion: ClassVar[bool] = False

    if TYPE_CHECKING:  # each model has a field or a property of that name

        @property
        def max_speed(self) -> float: ...

    @property
    def u_low(self) -> np.ndarray:
        raise NotImplementedError

    @property
    def u_high(self) -> np.ndarray:
        raise NotImplementedError

    @property
    def min_turning_radius(self) -> float:
        return 0.0

    def clip(self, u: np.ndarray) -> np.ndarray:
        return np.clip(np.asarray(u, dtype=float), self.u_low, self.u_high)

    def deriv(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def step(self, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
        raise NotImplementedError

    def to_unicycle(self, x: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        raise NotImplementedError

    def from_unicycle(self, x: np.ndarray, v: float, w: float) -> np.ndarray:
        raise NotImplementedError


DYNAMICS: Registry[DynamicsModel] = Registry("dynamics model", DynamicsModel)
"""Every dynamics model by name (``unicycle``, ``single_integrator``, ``differential_drive``,
``bicycle``, and those registered with ``@DYNAMICS.register``)."""


Dynamics = DynamicsModel  # any registered model, or a user's subclass

MODELS = DYNAMICS  # the name it had: a mapping of model names to classes


@params_model
class RobotModel(Spec):
    """What a controller may know about the robot it drives: its dynamics and its body
    (a disc of ``radius`` m, or a polygonal ``footprint`` in the robot frame)."""

    dynamics: Dynamics
    radius: float = param(0.2, "body radius (m)", gt=0)
    footprint: tuple[tuple[float, float], ...] | None = param(
        None, "polygonal footprint (robot-frame vertices, m); none: the disc", min_length=3
    )


__all__ = ["DYNAMICS", "MODELS", "Dynamics", "DynamicsModel", "RobotModel"]
