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
from .registry import suite_of
from .tasks import MAX_PATH_POINTS, Task


def simulator(task: Task) -> tuple[Any, Any]:
    """The :class:`~sidestep.sim.loop.Simulator` of ``task`` and its suite (which says what
    its records add)."""
    suite = suite_of(task.suite)
    sc = suite.scenario(task)
    sim = {"record_scans": False, **task.sim, "record_info": False}
    if task.record:  # a recording needs every scan and controller.info
        sim |= {"record_scans": True, "record_info": True}
    # in a benchmark no controller knows the obstacles in advance (unless the scenario gives a
    # map): one that plans on a map starts from an empty one and maps them with its scan
    return sc.simulator(
        task.controller, task.params, task.seed, sim, prior_map="empty", safety=task.safety
    ), suite


def world_of(task: Task) -> Any:
    """The :class:`~sidestep.world.obstacles.World` that ``task`` runs in (for figures)."""
    return suite_of(task.suite).world(task)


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
        "id": task.id,
        "suite": task.suite,
        "scenario": task.scenario,
        "controller": task.controller,
        "seed": task.seed,
    }


def execute(task: Task) -> list[dict[str, Any]]:
    """Run ``task``; one record per agent. Never raises: a failure is an ``error`` record
    with its reason."""
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        sim, suite = simulator(task)
        episodes = sim.run()
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        metrics = [ep.metrics() for ep in episodes]
        extras = [suite.record(task, ep, m) for ep, m in zip(episodes, metrics)]
    except Exception as e:
        tb = traceback.extract_tb(e.__traceback__)
        where = f" ({Path(tb[-1].filename).name}:{tb[-1].lineno})" if tb else ""
        return [
            {
                **_base(task),
                "agent": "",
                "agent_index": 0,
                "n_agents": 1,
                "params": as_dict(task.params),
                "status": "error",
                "reason": f"{type(e).__name__}: {e}{where}",
                "reached": False,
            }
        ]
    out = []
    for i, (ep, m, extra) in enumerate(zip(episodes, metrics, extras)):
        rec = {
            **_base(task),
            "agent": ep.agent,
            "agent_index": i,
            "n_agents": len(episodes),
            "params": ep.params,
            **m,
            "goal": ep.goal,
            "goal_tolerance": ep.goal_tolerance,
            "wall_s": wall,
            "cpu_s": cpu,
        }
        rec.update(extra)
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
    return {
        **_base(task),
        "agent": "",
        "agent_index": 0,
        "n_agents": 1,
        "params": as_dict(task.params),
        "status": "error",
        "reason": reason,
        "reached": False,
    }


__all__ = ["error_record", "execute", "simulator", "world_of"]
