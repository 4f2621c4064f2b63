"""The controller contract as a check, as Gymnasium's ``env_checker`` is for environments.

:func:`check_controller` runs a controller in a small world (Mitjans 2014's Bug scenario: a
rectangle across the start–goal line, a noisy sonar ring, proximity readings and, when it reads
one, the world as a prior map) on every dynamics model, and raises :class:`ContractViolation`
naming the first broken rule:

1. on every model in ``supports``: each command is a finite array of ``n_u`` values within the
   robot's input bounds, ``info`` is a dataclass instance made afresh by each call, and the
   run does not end ``error``; ``progress()`` is None or finite and never decreases;
2. it reads only what :attr:`~sidestep.controllers.base.Controller.needs` declares — the
   simulator hands it nothing else, so a controller that reads more fails rule 1;
3. the same seed gives the same run, bit for bit;
4. ``reset`` leaves nothing of a previous run: the same object, run again after a different
   run, repeats its first run exactly;
5. on every other model, ``reset`` refuses the robot with
   :class:`~sidestep.controllers.base.UnsupportedRobot`;
6. a class with a vectorised law (:meth:`~sidestep.controllers.base.Controller.vectorised_compute`)
   drives three unicycles computed together (:meth:`~sidestep.controllers.base.Controller.compute_batch`)
   along the paths each follows computed alone, to 1e-9 m, with ``info`` of the same class.

>>> from sidestep import check_controller
>>> check_controller("potential_field")["unicycle"]
'ok'
"""

from __future__ import annotations

from dataclasses import is_dataclass
from typing import Any

import numpy as np

from ..controllers.base import (
    Controller,
    UnsupportedRobot,
    controller_class,
    validate_params,
)
from ..controllers.build import build
from ..robot.dynamics import MODELS

START, GOAL, OTHER_GOAL = (-3.0, 0.0, -0.349), (3.0, 1.0), (2.5, -1.5)


class ContractViolation(AssertionError):
    """A controller broke its contract; the message names the rule, the model and the step."""


def _world() -> Any:
    from ..world.geometry import rectangle
    from ..world.obstacles import Obstacle, World

    return World((Obstacle(rectangle((0.0, 0.5), (1.0, 2.0))),), (-5.0, -4.0, 5.0, 4.0))


def _episode(
    ctrl: Controller, model: str, seed: int, goal: tuple[float, float], steps: int
) -> tuple[Any, list[tuple[np.ndarray, Any, float | None]]]:
    """Run ``ctrl`` for ``steps`` steps; the episode and every raw (command, info) pair."""
    from ..sensors.range import ProximitySensor, RangeFinder
    from .loop import Agent, SimConfig, Simulator

    world = _world()
    known = world if "map" in ctrl.needs else None
    agent = Agent(
        ctrl,
        start=np.array(START),
        goal=np.asarray(goal),
        dynamics=MODELS[model](),
        radius=0.2,
        sensors={
            "scan": RangeFinder(n_beams=72, max_range=1.5, noise_std=0.01),
            "proximity": ProximitySensor(max_range=3.0),
        },
        prior_map=known,
    )
    calls: list[tuple[np.ndarray, Any, float | None]] = []
    compute = type(ctrl).compute

    def recording(obs: Any) -> np.ndarray:
        u = compute(ctrl, obs)
        calls.append((np.array(u, dtype=float, copy=True), ctrl.info, ctrl.progress()))
        return u

    ctrl.compute = recording  # type: ignore[method-assign]  # this instance only, undone below
    try:
        sim = Simulator(
            world, [agent], SimConfig(dt=0.05, t_max=steps * 0.05, record_scans=False), seed=seed
        )
        (ep,) = sim.run()
    finally:
        del ctrl.compute
    return ep, calls


def _check_commands(name: str, model: str, ep: Any, calls: list, n_u: int, dyn: Any) -> None:
    if ep.status == "error":
        raise ContractViolation(f"{name} on a {model}: the run ended 'error': {ep.reason}")
    if not calls:
        raise ContractViolation(f"{name} on a {model}: compute was never called")
    for k, (u, info, prog) in enumerate(calls):
        where = f"{name} on a {model}, step {k}"
        if u.shape != (n_u,) or not np.all(np.isfinite(u)):
            raise ContractViolation(f"{where}: command {u!r} is not {n_u} finite values")
        if not np.allclose(dyn.clip(u), u, atol=1e-9):
            raise ContractViolation(
                f"{where}: command {u} lies outside the input bounds [{dyn.u_low}, {dyn.u_high}]"
            )
        if info is None or not is_dataclass(info) or isinstance(info, type):
            raise ContractViolation(
                f"{where}: controller.info is {type(info).__name__}, not a "
                "dataclass instance, after compute"
            )
        if k and info is calls[k - 1][1]:
            raise ContractViolation(
                f"{where}: controller.info is the object of the previous "
                "step: compute must make a new one"
            )
        before = calls[k - 1][2] if k else None
        if prog is not None and (not np.isfinite(prog) or (before is not None and prog < before)):
            raise ContractViolation(
                f"{where}: progress() is {prog!r} after {before!r}: it must "
                "be finite and never decrease"
            )


def _same(a: Any, b: Any) -> bool:
    return (
        a.x.shape == b.x.shape
        and np.array_equal(a.x, b.x)
        and np.array_equal(a.u, b.u)
        and a.status == b.status
    )


def _crowd(cls: type[Controller], p: Any, batch: bool, steps: int) -> list[Any]:
    """Three unicycles with ``build(cls, p)`` in the check's world, computed together or alone."""
    from ..sensors.range import ProximitySensor, RangeFinder
    from .loop import Agent, SimConfig, Simulator

    world = _world()
    agents = []
    for k, (start, goal) in enumerate(
        [(START, GOAL), ((-3.0, 1.5, 0.0), OTHER_GOAL), ((3.0, -1.0, 3.0), (-3.0, 0.5))]
    ):
        ctrl = build(cls, p)
        agents.append(
            Agent(
                ctrl,
                start=np.array(start),
                goal=np.array(goal),
                radius=0.2,
                name=f"r{k}",
                sensors={
                    "scan": RangeFinder(n_beams=72, max_range=1.5, noise_std=0.01),
                    "proximity": ProximitySensor(max_range=3.0),
                },
                prior_map=world if "map" in ctrl.needs else None,
            )
        )
    sim = Simulator(
        world,
        agents,
        SimConfig(dt=0.05, t_max=steps * 0.05, record_scans=False, record_info=True, batch=batch),
        seed=3,
    )
    return sim.run()


def _check_batch(name: str, cls: type[Controller], p: Any, steps: int) -> None:
    together, alone = _crowd(cls, p, True, steps), _crowd(cls, p, False, steps)
    for a, b in zip(together, alone):
        if (
            a.x.shape != b.x.shape
            or not np.allclose(a.x, b.x, rtol=0.0, atol=1e-9)
            or a.status != b.status
        ):
            raise ContractViolation(
                f"{name}: robot {a.agent} computed with others by "
                "compute_batch does not follow its path computed alone"
            )
        if a.info and type(a.info[-1]) is not type(b.info[-1]):
            raise ContractViolation(
                f"{name}: controller.info after compute_batch is "
                f"{type(a.info[-1]).__name__}, not {type(b.info[-1]).__name__}"
            )


def check_controller(
    name_or_class: str | type[Controller], params: Any = None, steps: int = 40
) -> dict[str, str]:
    """Check the contract of a controller (a registered name or a class) built with
    ``params`` (default: its defaults); ``{model: 'ok' | 'refused'}`` for every dynamics
    model, or :class:`ContractViolation` at the first broken rule."""
    cls = controller_class(name_or_class) if isinstance(name_or_class, str) else name_or_class
    p = validate_params(cls, params if params is not None else {})
    name = cls.name or cls.__name__
    needs = build(cls, p).needs
    if not needs <= {"scan", "proximity", "map"}:
        raise ContractViolation(f"{name}: needs {sorted(needs)} names an unknown reading")
    out: dict[str, str] = {}
    for model in MODELS:
        if model not in cls.supports:
            try:
                _episode(build(cls, p), model, 1, GOAL, steps)
            except UnsupportedRobot:
                out[model] = "refused"
                continue
            raise ContractViolation(f"{name} claims not to drive a {model} but did not refuse it")
        dyn = MODELS[model]()
        ctrl = build(cls, p)
        first, calls = _episode(ctrl, model, 1, GOAL, steps)
        _check_commands(name, model, first, calls, dyn.n_u, dyn)
        again, _ = _episode(build(cls, p), model, 1, GOAL, steps)
        if not _same(first, again):
            raise ContractViolation(f"{name} on a {model}: two runs from seed 1 differ")
        _episode(ctrl, model, 2, OTHER_GOAL, steps)
        after, _ = _episode(ctrl, model, 1, GOAL, steps)
        if not _same(first, after):
            raise ContractViolation(
                f"{name} on a {model}: after reset the same object does not "
                "repeat its first run (state is left from a previous run)"
            )
        out[model] = "ok"
    probe = build(cls, p)
    probe.reset(np.asarray(GOAL), None)
    if "unicycle" in cls.supports and type(probe).batch_key(probe) is not None:
        _check_batch(name, cls, p, steps)
    return out


__all__ = ["ContractViolation", "check_controller"]
