"""One run: build its simulator, run it, turn each episode into a record.

:func:`execute` never raises: whatever fails inside a run (a scenario that no longer loads, a
controller that cannot be built, the simulator) becomes an ``error`` record with its reason.
"""

from __future__ import annotations

import math
import time
import traceback
from pathlib import Path
from typing import Any

import numpy as np

from ..core.params import as_dict
from .suites import (
    MAX_PATH_POINTS,
    Task,
    _barn,
    _scenario,
    barn_scenario,
    forest_scenario,
)


def simulator(task: Task) -> tuple[Any, dict[str, Any]]:
    """The :class:`~sidestep.sim.loop.Simulator` of ``task`` and what its records add (BARN: the
    world id and its optimal time OT)."""
    extra: dict[str, Any] = {}
    if task.suite == "barn":
        sc = barn_scenario(task.source, task.index, tuple(sorted(dict(task.robot).items())))
        bd = _barn(task.source)
        extra = {"world_id": int(bd.world_id[task.index]),
                 "optimal_time": float(bd.optimal_time_s[task.index])}
    elif task.suite == "forest":
        sc = forest_scenario(float(task.source))
    else:
        sc = _scenario(task.source)
    sim = {"record_scans": False, **task.sim, "record_info": False}
    if task.record:  # a recording needs every scan and controller.info
        sim |= {"record_scans": True, "record_info": True}
    # in a benchmark no controller knows the obstacles in advance (unless the scenario gives a
    # map): one that plans on a map starts from an empty one and maps them with its scan
    return sc.simulator(task.controller, task.params, task.seed, sim, prior_map="empty",
                        safety=task.safety), extra


def world_of(task: Task) -> Any:
    """The :class:`~sidestep.world.obstacles.World` that ``task`` runs in (for figures)."""
    if task.suite == "barn":
        return _barn(task.source).world(task.index)
    sc = forest_scenario(float(task.source)) if task.suite == "forest" else _scenario(task.source)
    return sc.world(task.seed)


def _finite(v: Any) -> Any:
    if isinstance(v, (np.floating, float)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, (np.bool_,)):
        return bool(v)
    if isinstance(v, dict):
        return {k: _finite(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_finite(x) for x in v]
    if isinstance(v, np.ndarray):
        return _finite(v.tolist())
    return v


def _path(x: np.ndarray) -> list[list[float]]:
    stride = max(1, math.ceil(len(x) / MAX_PATH_POINTS))
    idx = list(range(0, len(x), stride))
    if idx[-1] != len(x) - 1:
        idx.append(len(x) - 1)
    return np.round(x[idx, :2], 3).tolist()


def _base(task: Task) -> dict[str, Any]:
    return {
        "id": task.id, "suite": task.suite, "scenario": task.scenario,
        "controller": task.controller, "seed": task.seed,
    }


def execute(task: Task) -> list[dict[str, Any]]:
    """Run ``task``; one record per agent. Never raises: a failure is an ``error`` record
    with its reason."""
    from ..world.barn import score

    try:
        t0, c0 = time.perf_counter(), time.process_time()
        sim, extra = simulator(task)
        episodes = sim.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    except Exception as e:  # noqa: BLE001 - any failure of one run is recorded, not raised
        tb = traceback.extract_tb(e.__traceback__)
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        return [{
            **_base(task), "agent": "", "agent_index": 0, "n_agents": 1,
            "params": as_dict(task.params), "status": "error",
            "reason": f"{type(e).__name__}: {e}{where}", "reached": False,
        }]
    out = []
    for i, ep in enumerate(episodes):
        m = ep.metrics()
        rec = {**_base(task), "agent": ep.agent, "agent_index": i, "n_agents": len(episodes),
               "params": ep.params, **m, "goal": ep.goal, "goal_tolerance": ep.goal_tolerance,
               "wall_s": wall, "cpu_s": cpu}
        if task.suite == "barn":
            ot = extra["optimal_time"]
            rec.update(extra, score_k2=score(ep.reached, m["time_to_goal"], ot, 2),
                       score_k4=score(ep.reached, m["time_to_goal"], ot, 4))
        rec["path"] = _path(ep.x)
        out.append(_finite(rec))
    if task.record:
        from ..logs.record import record_task

        where = record_task(task, sim, episodes)
        for r in out:
            r["recording"] = where
    return out


def error_record(task: Task, reason: str) -> dict[str, Any]:
    """The record of a run whose worker died."""
    return {**_base(task), "agent": "", "agent_index": 0, "n_agents": 1,
            "params": as_dict(task.params), "status": "error", "reason": reason, "reached": False}


__all__ = ["execute", "error_record", "simulator", "world_of"]
