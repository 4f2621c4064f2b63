"""Controllers around controllers, composed where a controller is built so that a reader sees
them: ``CollisionMonitor(Arriving(DynamicWindow(params)), safety)`` is what ``sidestep.make("dwa", monitor=True)``
returns (:func:`sidestep.controllers.make`).

- :class:`Wrapper`: a controller that is another one to the world: its ``name``, ``params``,
  ``supports``, ``info``, ``needs``, progress and counters are the inner controller's.
- :class:`Arriving`: the arrival law of :mod:`.arrival` applied to the inner controller's
  command (slow to the goal, stop inside ``Observation.goal_tolerance``, no circling it), one
  robot at a time or a batch at once.

- :class:`~sidestep.controllers.safety.CollisionMonitor` (in its own package): a wrapper that
  checks the inner command against the scan and slows or stops it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .arrival import arrive, arrive_batch
from .base import Controller, Observation, ObservationBatch, _one_key


class Wrapper(Controller):
    """A controller around ``inner``, which it stands for: identity, parameters, readings,
    internals, progress and counters are the inner controller's, and so are its goal, robot and
    every attribute the wrapper does not have itself (a plot reads ``ctrl.grid`` through it)."""

    def __init__(self, inner: Controller) -> None:
        self.inner = inner
        self.name = inner.name  # type: ignore[misc]
        self.summary = inner.summary  # type: ignore[misc]
        self.supports = inner.supports  # type: ignore[misc]

    @property
    def params(self) -> Any:
        return self.inner.params

    @params.setter
    def params(self, value: Any) -> None:
        self.inner.params = value

    @property
    def info(self) -> Any:
        return self.inner.info

    @info.setter
    def info(self, value: Any) -> None:
        self.inner.info = value

    @property
    def needs(self) -> frozenset[str]:
        return self.inner.needs

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        self.inner.reset(goal, robot)

    def compute(self, obs: Observation) -> np.ndarray:
        return self.inner.compute(obs)

    def progress(self) -> float | None:
        return self.inner.progress()

    def stats(self) -> dict[str, float]:
        return self.inner.stats()

    def __getattr__(self, name: str) -> Any:
        if name == "inner":  # not set yet (copying, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.inner, name)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.inner!r})"


class Arriving(Wrapper):
    """The inner controller's command capped by the arrival law (:func:`.arrival.arrive`).

    A command that is not ``n_u`` finite values within the robot's bounds reaches the caller as
    it is, so that the producer of observations can end the run with status ``error``. Robots
    whose inner controllers share a batch key (:meth:`Controller.batch_key`) are computed
    together, the law then applied to every row at once (:func:`.arrival.arrive_batch`)."""

    def __setattr__(self, name: str, value: Any) -> None:
        """The law has no state of its own: an attribute of the inner controller's (its state,
        a solver a test replaces) is set on it; those of the wrapper's class stay its own."""
        inner = self.__dict__.get("inner")
        if (
            inner is not None
            and name not in self.__dict__
            and not hasattr(type(self), name)
            and hasattr(inner, name)
        ):
            setattr(inner, name, value)
        else:
            object.__setattr__(self, name, value)

    @property
    def intervention(self) -> str | None:  # type: ignore[override]
        return self.inner.intervention

    def compute(self, obs: Observation) -> np.ndarray:
        u = np.asarray(self.inner.compute(obs), dtype=float)
        dyn = self.inner.dynamics
        # within the bounds: |clip(u) − u| ≤ 1e-9 (np.allclose(rtol=0) on a finite u, fewer calls)
        if (
            u.shape != (dyn.n_u,)
            or not np.isfinite(u).all()
            or not (np.abs(dyn.clip(u) - u) <= 1e-9).all()
        ):
            return u
        return arrive(dyn, np.asarray(obs.pose, dtype=float), obs.goal, obs.goal_tolerance, u)

    @classmethod
    def batch_key(cls, ctrl: Controller) -> tuple | None:
        inner = ctrl.inner if isinstance(ctrl, Arriving) else None
        if inner is None or "compute" in vars(ctrl):
            return None
        key = type(inner).batch_key(inner)
        return None if key is None else (cls, *key)

    @classmethod
    def compute_batch(
        cls, controllers: Sequence[Controller], obs: ObservationBatch, *, grouped: bool = False
    ) -> np.ndarray:
        ctrls = list(controllers)
        inners = [c.inner for c in ctrls if isinstance(c, Arriving)]
        u = None
        if inners and len(inners) == len(ctrls) and (grouped or _one_key(ctrls)):
            u = type(inners[0]).vectorised_compute(inners, obs)
        if u is None:  # each alone, as compute
            return np.array(
                [
                    np.asarray(c.compute(obs.observation(i)), dtype=float)
                    for i, c in enumerate(ctrls)
                ]
            )
        u = np.asarray(u, dtype=float)
        dyn = inners[0].dynamics
        if u.shape != (len(ctrls), dyn.n_u):
            return u
        return arrive_batch(dyn, obs.pose, obs.goal, obs.tolerances, u, checked=True)


__all__ = ["Arriving", "Wrapper"]
