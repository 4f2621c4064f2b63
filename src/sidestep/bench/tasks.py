"""What a benchmark runs: a :class:`Task` (one run), the :class:`Settings` a command line fixes
for every task, and a :class:`Plan` (the tasks of a command)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from ..core.params import as_dict

# wall_s, cpu_s: the whole run, wall-clock and CPU time of its process (s)
TIMING_KEYS = ("compute_ms_median", "compute_ms_p95", "wall_s", "cpu_s")
MAX_PATH_POINTS = 200


@dataclass(frozen=True)
class Settings:
    """What a command line fixes for every task: overrides and suite options."""

    params: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    sim: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    safety: Mapping[str, Any] | None = None  # a collision monitor's parameters; None: off


@dataclass(frozen=True)
class Task:
    """One run: ``scenario`` of ``suite`` (a registered suite's name, or the
    ``package.module:Class`` it was named by; ``source`` locates it, ``digest`` pins its content,
    ``index`` is the BARN world's position in its file) driven by ``controller`` with its
    validated ``params`` from ``seed``; ``sim``/``robot`` override settings."""

    suite: str
    scenario: str
    source: str
    digest: str
    controller: str
    params: Any  # the controller's validated Params
    seed: int
    index: int = -1
    sim: Mapping[str, Any] = field(default_factory=dict)
    robot: Mapping[str, Any] = field(default_factory=dict)
    record: str = field(default="", compare=False)  # a folder to record the run in (not in id)
    record_format: str = field(default="foxglove", compare=False)
    safety: Mapping[str, Any] | None = None  # the collision monitor's parameters; None: off

    @property
    def id(self) -> str:
        key = {
            "suite": self.suite,
            "scenario": self.scenario,
            "digest": self.digest,
            "index": self.index,
            "controller": self.controller,
            "params": as_dict(self.params),
            "seed": self.seed,
            "sim": dict(self.sim),
            "robot": dict(self.robot),
        }
        if self.safety is not None:  # runs without a monitor keep the ids they had
            key["safety"] = dict(self.safety)
        text = json.dumps(key, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:16]


@dataclass
class Plan:
    """The tasks of a command, and the scenario files that could not be loaded."""

    tasks: list[Task]
    problems: list[tuple[str, str]]
    barn_path: str | None = None


__all__ = ["MAX_PATH_POINTS", "TIMING_KEYS", "Plan", "Settings", "Task"]
