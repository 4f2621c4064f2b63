"""Training and validation worlds, chunks of worlds, and the objective of a trial.

**The split.** A world is a BARN world or a scenario (all its seeds together), or one forest of
the ``forest`` suite (a density and a seed: each seed draws another forest). World ``w`` gets
the number u(w) = the first 8 hex digits of SHA-1(``"sidestep.tune/" + key(w)``) / 16⁸ ∈ [0, 1),
with key ``barn:barn_007``, ``builtin:corridor``, ``forest:forest_d0.15/seed3``, and goes to the
validation part when u(w) < ``holdout`` (default 0.3), else to the training part. The rule reads
nothing but the world's name, so a world keeps its part whatever else is chosen with it; with
two worlds or more, an empty part takes the world of the other part nearest to the cut.

**Chunks.** The training worlds, in decreasing u (a fixed pseudo-random order), are cut into
``chunks`` near-equal runs of worlds; a trial runs them one after the other and reports the
objective over the worlds so far after each, the steps at which a pruner may stop it.

**The objective.** ``score_k4`` (default) or ``score_k2``: the BARN Challenge score, averaged
over each world's runs, then over the worlds (:func:`sidestep.bench.summary.barn_score`);
``success``: the fraction of runs that reached the goal. Higher is better. Ties are broken by
time: of two trials with the same objective, the one with the shorter mean time to goal (over
its successful runs) is the better.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..bench.suites import Task
from ..bench.summary import barn_score
from ..core.errors import ParameterError

OBJECTIVES = ("score_k4", "score_k2", "success")
DEFAULT_HOLDOUT = 0.3


def world_key(task: Task) -> str:
    """The name of the world ``task`` runs in (forests: one per seed)."""
    if task.suite == "forest":
        return f"forest:{task.scenario}/seed{task.seed}"
    return f"{task.suite}:{task.scenario}"


def world_u(key: str) -> float:
    """u(w) ∈ [0, 1): the fixed number that places world ``key`` (see the module's docstring)."""
    h = hashlib.sha1(f"sidestep.tune/{key}".encode()).hexdigest()[:8]
    return int(h, 16) / 16**8


@dataclass(frozen=True)
class Split:
    """The tasks of a plan in two parts; ``chunks`` cuts the training part."""

    train: list[Task]
    valid: list[Task]
    chunks: list[list[Task]]

    def worlds(self, part: str) -> list[str]:
        tasks = self.train if part == "train" else self.valid
        return list(dict.fromkeys(world_key(t) for t in tasks))


def split(tasks: Sequence[Task], holdout: float = DEFAULT_HOLDOUT, chunks: int = 4) -> Split:
    """Training and validation tasks of ``tasks`` by the fixed rule, the training part cut into
    at most ``chunks`` chunks of whole worlds."""
    if not 0.0 <= holdout < 1.0:
        raise ParameterError(f"--holdout {holdout!r}: must be in [0, 1)")
    if chunks < 1:
        raise ParameterError("--chunks must be at least 1")
    u = {k: world_u(k) for k in dict.fromkeys(world_key(t) for t in tasks)}
    valid = {k for k, x in u.items() if x < holdout}
    if holdout > 0 and len(u) >= 2:
        if not valid:
            valid = {min(u, key=lambda k: u[k])}
        elif len(valid) == len(u):
            valid.discard(max(u, key=lambda k: u[k]))
    train_worlds = sorted((k for k in u if k not in valid), key=lambda k: -u[k])
    if not train_worlds:
        raise ParameterError(
            "the suites hold no training world: choose more worlds, or a smaller --holdout"
        )
    n = min(chunks, len(train_worlds))
    cuts = np.array_split(np.arange(len(train_worlds)), n)
    chunk_of = {train_worlds[i]: c for c, idx in enumerate(cuts) for i in idx}
    parts: list[list[Task]] = [[] for _ in range(n)]
    for t in tasks:
        k = world_key(t)
        if k not in valid:
            parts[chunk_of[k]].append(t)
    train = [t for c in parts for t in c]
    return Split(train, [t for t in tasks if world_key(t) in valid], parts)


def check_objective(objective: str, tasks: Sequence[Task]) -> None:
    """A score objective needs BARN worlds only (the other suites have no optimal time)."""
    if objective not in OBJECTIVES:
        raise ParameterError(f"--objective {objective!r}: expected one of {', '.join(OBJECTIVES)}")
    if objective.startswith("score"):
        other = sorted({t.suite for t in tasks} - {"barn"})
        if other:
            raise ParameterError(
                f"--objective {objective}: the BARN score exists on BARN worlds only, and the "
                f"suites include {other[0]!r} worlds; use --objective success"
            )


def objective_value(records: Sequence[dict[str, Any]], objective: str) -> float:
    """The objective over ``records`` (higher is better)."""
    if not records:
        return float("nan")
    if objective == "success":
        return float(np.mean([r.get("status") == "reached" for r in records]))
    return barn_score(records, objective)


def mean_time(records: Sequence[dict[str, Any]]) -> float:
    """Mean time to goal (s) over the successful runs; +inf when none succeeded."""
    given = [r.get("time_to_goal") for r in records if r.get("status") == "reached"]
    t = [float(x) for x in given if x is not None and math.isfinite(float(x))]
    return float(np.mean(t)) if t else math.inf


def compute_ms(records: Sequence[dict[str, Any]]) -> float:
    """Median over runs of each run's median controller time per step (ms)."""
    given = [r.get("compute_ms_median") for r in records]
    v = [float(x) for x in given if x is not None]
    return float(np.median(v)) if v else math.nan


__all__ = [
    "DEFAULT_HOLDOUT",
    "OBJECTIVES",
    "Split",
    "check_objective",
    "compute_ms",
    "mean_time",
    "objective_value",
    "split",
    "world_key",
    "world_u",
]
