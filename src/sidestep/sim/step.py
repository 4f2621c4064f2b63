"""One step of a set of tracks: the controller's box and the plant's of the block diagram.

    u, τ = controller.compute(obs)                 :func:`command` (one track; τ its compute time)
    U, τ = Controller.compute_batch(group, obs)    :func:`command_batch` (a batch; τ shared)
    :func:`step`:
      u   = dynamics.clip(u)                       the input bounds
      vw  = dynamics.to_unicycle(x, u)             the velocity the next observation reports
      x⁺  = dynamics.step(x, u, dt)                x(k+1) = f(x(k), u(k)), exactly
      each track's record: u, vw, τ, x⁺ (and its scan, controller.info, a monitor's zone)

:func:`step` is the one plant step of sidestep: the simulator calls it for a track computed
alone and for a batch, and the vector environment's lanes
(:func:`sidestep.envs.batch.step_lanes`) for the commands a policy chose. One track moves by
its dynamics' one-robot path; N unicycles by :func:`~sidestep.robot.dynamics.unicycle_steps`
(the same formulas row by row); N robots of another model by its ``step`` over the rows.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..controllers.base import Controller, ControllerFailure, Observation, ObservationBatch
from ..robot.dynamics import Dynamics, Unicycle, unicycle_steps
from .agent import Track


def command(tr: Track, obs: Observation) -> tuple[np.ndarray | None, float]:
    """The command of ``tr``'s controller for ``obs`` (1-D, ``n_u`` values) and its compute
    time (s); None where the track's run ended: the controller raised (a
    :class:`ControllerFailure` ends it with its status, any other error as ``error``) or
    returned a command of the wrong shape."""
    c = tr.agent.controller
    t0 = time.perf_counter()
    try:
        u = np.asarray(c.compute(obs), dtype=float)
    except ControllerFailure as e:
        tr.end(e.status, f"{type(e).__name__}: {e}")
        return None, 0.0
    except Exception as e:
        tr.end("error", f"controller raised {type(e).__name__}: {e}")
        return None, 0.0
    elapsed = time.perf_counter() - t0
    if u.shape != (tr.agent.dynamics.n_u,):
        tr.end("error", f"controller returned a non-finite or ill-shaped command {u!r}")
        return None, 0.0
    return u, elapsed


def command_batch(
    cls: type[Controller], controllers: Sequence[Any], obs: ObservationBatch, n_u: int
) -> tuple[np.ndarray | None, float]:
    """The commands (N, ``n_u``) of N controllers of class ``cls`` grouped by their batch key,
    by one :meth:`Controller.compute_batch` call, and its time (s); None where the call raises
    or returns no (N, n_u) array (each is then computed alone, where errors are judged)."""
    t0 = time.perf_counter()
    try:
        u = np.asarray(cls.compute_batch(controllers, obs, grouped=True), dtype=float)
    except Exception:
        return None, 0.0
    elapsed = time.perf_counter() - t0
    if u.shape != (len(controllers), n_u):
        return None, 0.0
    return u, elapsed


def integrate(dynamics: Dynamics, x: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """x⁺ (N, 3) of N robots of one ``dynamics`` at ``x`` (N, 3) under ``u`` (N, n_u) over
    ``dt`` s: one robot by the model's one-robot path, N unicycles by
    :func:`~sidestep.robot.dynamics.unicycle_steps`, others by ``step`` over the rows."""
    if len(x) == 1:
        return dynamics.step(x[0], u[0], dt)[None]
    if type(dynamics) is Unicycle:
        return unicycle_steps(x, u, dt)
    return dynamics.step(x, u, dt)


def step(
    tracks: Sequence[Track],
    u: np.ndarray,
    dt: float,
    *,
    x: np.ndarray | None = None,
    compute_time: float | np.ndarray = 0.0,
    scans: Sequence[Any] | None = None,
    record_info: bool = False,
) -> None:
    """Move ``tracks`` (their robots share one dynamics model) one step of ``dt`` s under
    their controllers' commands ``u`` (N, n_u), saturated (see the module), and append it to
    their records: the input, the velocity (v, ω), ``compute_time`` (s; one for all, or (N,)),
    the new state; ``scans[i]`` where given and not None, the controller's ``info`` with
    ``record_info``, and a collision monitor's zone where the controller has one. A track
    whose command is not finite ends ``error`` and does not move. ``x``: the tracks' states
    (N, 3), gathered here where None."""
    if len(tracks) == 1 and x is None:  # one robot: its model's one-robot paths, no stacking
        tr = tracks[0]
        u1 = np.asarray(u, dtype=float)[0]
        if not np.isfinite(u1).all():
            tr.end("error", f"controller returned a non-finite or ill-shaped command {u1!r}")
            return
        dyn = tr.agent.dynamics
        uc1 = dyn.clip(u1)
        ct1 = (
            float(compute_time) if np.ndim(compute_time) == 0 else float(np.ravel(compute_time)[0])
        )
        _record(
            tr,
            uc1,
            np.array(dyn.to_unicycle(tr.x, uc1)),
            ct1,
            dyn.step(tr.x, uc1, dt),
            None if scans is None else scans[0],
            record_info,
        )
        return
    dyn = tracks[0].agent.dynamics
    u = np.asarray(u, dtype=float)
    bad = ~np.isfinite(u).all(axis=1)
    if x is None:
        x = np.array([tr.x for tr in tracks])
    uc = dyn.clip(u)
    vw = (
        uc.copy()
        if type(dyn) is Unicycle
        else np.array([dyn.to_unicycle(xk, uk) for xk, uk in zip(x, uc)]).reshape(-1, 2)
    )
    x1 = integrate(dyn, x, uc, dt)
    if np.ndim(compute_time) == 0:
        ct = [float(compute_time)] * len(tracks)
    else:
        ct = np.asarray(compute_time, dtype=float).tolist()
    for k, tr in enumerate(tracks):
        if bad[k]:
            tr.end("error", f"controller returned a non-finite or ill-shaped command {u[k]!r}")
            continue
        _record(tr, uc[k], vw[k], ct[k], x1[k], None if scans is None else scans[k], record_info)


def _record(
    tr: Track,
    uc: np.ndarray,
    vw: np.ndarray,
    ct: float,
    x1: np.ndarray,
    scan: Any,
    record_info: bool,
) -> None:
    """Append one step to ``tr``'s records: the saturated input ``uc``, the velocity ``vw``,
    the compute time ``ct``, the scan where given, the controller's info and a collision
    monitor's action; then the new state ``x1``."""
    c = tr.agent.controller
    tr.us.append(uc)
    tr.vw = vw
    tr.vws.append(vw)
    tr.ct.append(ct)
    if scan is not None:
        tr.scans.append(scan)
    if record_info:
        tr.infos.append(c.info)  # made afresh by each compute: no copy
    act = getattr(c, "intervention", None)  # a class attribute of every Controller
    if act is not None:
        tr.interventions.append(act)
    tr.x_before = tr.x
    tr.x = x1
    tr.xs.append(x1)


__all__ = ["command", "command_batch", "integrate", "step"]
