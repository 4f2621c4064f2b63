"""The Optuna study of a tune: storage, ask and tell, pruning, and resuming (how far it is, and
its best trial: :mod:`.progress`).

One process runs one trial at a time; the trial's runs go through the benchmark's runner
(:mod:`sidestep.bench.runner`: this process, a local process pool, or a Dask cluster) and are
appended to ``OUT/runs.jsonl`` by the benchmark's :class:`~sidestep.bench.store.Store` the
moment each ends. A run is keyed by everything that defines it (the controller's parameters
included), so a trial asked again with the same parameters finds its finished runs there.

**Resuming.** The study lives in a journal file, ``OUT/study.journal`` (Optuna's
``JournalFileBackend``: appended records, a torn last record ignored), or in the database of
``--storage URL`` that several machines may share. Each trial records the host and process that
runs it. When a tune starts, a trial still marked running whose process on this host is gone
(a tune killed by SIGKILL) is marked failed and its parameters are asked again first; a tune
stopped by SIGINT or SIGTERM does the same before it exits. Finished trials — complete, pruned,
or failed because their parameters break a rule of the model — are never run again, and
``--trials N`` counts them: a resumed tune runs only what is missing. Its sampler is seeded
with ``--seed`` moved on by the number of trials already made, so that it does not draw the
first process's parameters again.

**Pruning** (single objective): after each chunk of training worlds a trial reports the
objective over the worlds so far; Optuna's ``MedianPruner`` (default; stops a trial below the
median of the earlier trials at the same step, after 4 complete trials) or
``SuccessiveHalvingPruner`` may stop it there. With two objectives (``--pareto``: the objective
and the median compute time per step) the sampler is NSGA-II and nothing is pruned.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import socket
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ..bench.store import Store
from ..bench.suites import Task
from ..controllers.base import controller_class, override_params
from ..core.errors import ParameterError, SidestepError
from .progress import Progress, best_trial, finished
from .space import Dim, inside
from .split import Split, compute_ms, mean_time, objective_value

JOURNAL = "study.journal"
PRUNERS = ("median", "halving", "none")


@dataclass
class Setup:
    """Everything a tune is made of (the command line, checked)."""

    controller: str
    split: Split
    space: list[Dim]
    start: dict[str, Any]  # the controller's parameters given with --set / --params
    objective: str = "score_k4"
    trials: int = 30
    out: Path = Path("tune-results")
    storage: str | None = None
    seed: int = 0
    jobs: int | None = None
    cluster: str | None = None
    pruner: str = "median"
    pareto: bool = False
    progress: bool | None = None
    command: str = "sidestep tune"
    extra: dict[str, Any] = field(default_factory=dict)  # sim / robot overrides, for the report

    def fingerprint(self) -> str:
        """A hash of what defines the study: two commands that differ in it are two studies."""
        key = {
            "controller": self.controller,
            "objective": self.objective,
            "pareto": self.pareto,
            "space": [(d.name, d.as_dict()) for d in self.space],
            "chunks": [[t.id for t in c] for c in self.split.chunks],
        }
        return hashlib.sha1(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:12]


# ----------------------------------------------------------------------------- the runs
def with_params(tasks: Sequence[Task], values: dict[str, Any], where: str = "trial") -> list[Task]:
    """``tasks`` with ``values`` applied over each one's parameters, validated again."""
    if not values:
        return list(tasks)
    cache: dict[int, Any] = {}
    out = []
    for t in tasks:
        key = id(t.params)
        if key not in cache:
            cls = controller_class(t.controller)
            cache[key] = override_params(cls, t.params, values, where=where)
        out.append(replace(t, params=cache[key]))
    return out


def run_tasks(
    tasks: Sequence[Task], store: Store, jobs: int | None, cluster: str | None
) -> list[dict[str, Any]]:
    """The records of ``tasks``: the bench runner runs those not in ``store`` yet."""
    from ..bench.runner import run_dask, run_pool, run_serial

    todo = [t for t in {t.id: t for t in tasks}.values() if t.id not in store]

    def on_result(task: Task, records: list[dict[str, Any]]) -> None:
        store.add(records)

    n = jobs or os.cpu_count() or 1
    if cluster and todo:
        run_dask(todo, on_result, cluster)
    elif n == 1 or len(todo) <= 1:
        run_serial(todo, on_result)
    else:
        run_pool(todo, on_result, min(n, len(todo)))
    return store.records([t.id for t in tasks])


# ---------------------------------------------------------------------------- the study
def _optuna() -> Any:
    try:
        import optuna
    except ImportError:
        raise SidestepError("sidestep tune needs Optuna: pip install 'sidestep[tune]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def storage_of(setup: Setup) -> Any:
    """``--storage URL`` (any database URL Optuna accepts, or a journal file path), else the
    journal file in OUT."""
    optuna = _optuna()
    from optuna.storages.journal import JournalFileBackend, JournalFileOpenLock

    url = setup.storage
    if url and "://" in url:
        return url
    path = Path(url) if url else setup.out / JOURNAL
    path.parent.mkdir(parents=True, exist_ok=True)
    lock = JournalFileOpenLock(str(path), grace_period=10)
    return optuna.storages.JournalStorage(JournalFileBackend(str(path), lock_obj=lock))


def open_study(setup: Setup) -> Any:
    """The study of ``setup`` (created, or loaded to resume)."""
    optuna = _optuna()
    storage = storage_of(setup)
    name = f"sidestep-tune-{setup.controller}-{setup.fingerprint()}"
    summaries = optuna.get_all_study_summaries(storage, False)
    if setup.storage is None:
        others = [s.study_name for s in summaries if s.study_name != name]
        if others:
            raise ParameterError(
                f"--out {setup.out}: holds the tune {others[0]!r} of another controller, space, "
                "objective or set of worlds; give another --out to start a new one"
            )
    # a resumed tune must not draw again the numbers its first process drew: the sampler's
    # seed moves on with the trials already made (a fresh tune uses --seed as it is)
    made = sum(s.n_trials for s in summaries if s.study_name == name)
    seed = setup.seed + 7919 * made
    if setup.pareto:
        sampler = optuna.samplers.NSGAIISampler(seed=seed)
        kw: dict[str, Any] = {"directions": ["maximize", "minimize"]}
        pruner = optuna.pruners.NopPruner()
    else:
        sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=5)
        kw = {"direction": "maximize"}
        pruner = {
            "median": optuna.pruners.MedianPruner(n_startup_trials=4),
            "halving": optuna.pruners.SuccessiveHalvingPruner(),
            "none": optuna.pruners.NopPruner(),
        }[setup.pruner]
    study = optuna.create_study(
        storage=storage, sampler=sampler, pruner=pruner, study_name=name, load_if_exists=True, **kw
    )
    if not study.user_attrs:
        study.set_user_attr("controller", setup.controller)
        study.set_user_attr("objective", setup.objective)
        study.set_user_attr("space", {d.name: d.as_dict() for d in setup.space})
    return study


def distributions(dims: Sequence[Dim]) -> dict[str, Any]:
    from optuna.distributions import (
        CategoricalDistribution,
        FloatDistribution,
        IntDistribution,
    )

    out: dict[str, Any] = {}
    for d in dims:
        if d.kind == "choice":
            out[d.name] = CategoricalDistribution(list(d.choices))
        else:
            low, high = d.low, d.high
            assert low is not None and high is not None, "a number's range is set (parse_dim)"
            if d.kind == "int":
                out[d.name] = IntDistribution(int(low), int(high), log=d.log, step=int(d.step or 1))
            else:
                out[d.name] = FloatDistribution(float(low), float(high), log=d.log, step=d.step)
    return out


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def recover(study: Any) -> list[int]:
    """Trials left running by a tune of this host that is gone: marked failed, their parameters
    asked again first. Returns their numbers."""
    from optuna.trial import TrialState

    host = socket.gethostname()
    lost = []
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        h, _, pid = str(t.user_attrs.get("worker", "")).rpartition(":")
        if h == host and pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
            interrupt(study, t.number, t.params)
            lost.append(t.number)
    return lost


def interrupt(study: Any, number: int, params: dict[str, Any]) -> None:
    """Trial ``number`` stopped before its end: failed, and its parameters queued again (its
    finished runs are in the store, so none is run twice)."""
    from optuna.trial import TrialState

    if study.get_trials(deepcopy=False)[number].state != TrialState.RUNNING:
        return  # already told: nothing was lost
    study.enqueue_trial(params, user_attrs={"resumes": number}, skip_if_exists=False)
    study.tell(number, state=TrialState.FAIL)


# --------------------------------------------------------------------------- one trial
def run_trial(
    study: Any,
    trial: Any,
    setup: Setup,
    store: Store,
    on_chunk: Callable[[int], None] = lambda i: None,
) -> None:
    """Run ``trial`` chunk by chunk, report, maybe prune, and tell the study its end."""
    from optuna.trial import TrialState

    try:
        chunks = [with_params(c, trial.params) for c in setup.split.chunks]
    except ParameterError as e:
        trial.set_user_attr("invalid", str(e))
        study.tell(trial, state=TrialState.FAIL)
        return
    records: list[dict[str, Any]] = []
    for i, chunk in enumerate(chunks):
        on_chunk(i)
        records += run_tasks(chunk, store, setup.jobs, setup.cluster)
        value = objective_value(records, setup.objective)
        if not setup.pareto and i < len(chunks) - 1 and math.isfinite(value):
            trial.report(value, i)
            if trial.should_prune():
                trial.set_user_attr("worlds_run", i + 1)
                study.tell(trial, state=TrialState.PRUNED)
                return
    value = objective_value(records, setup.objective)
    t_mean, ms = mean_time(records), compute_ms(records)
    trial.set_user_attr("mean_time", t_mean if math.isfinite(t_mean) else None)
    trial.set_user_attr("compute_ms", ms if math.isfinite(ms) else None)
    trial.set_user_attr("success", objective_value(records, "success"))
    if not math.isfinite(value):
        trial.set_user_attr("invalid", "no run recorded a value")
        study.tell(trial, state=TrialState.FAIL)
    elif setup.pareto:
        study.tell(trial, [value, ms if math.isfinite(ms) else 1e9])
    else:
        study.tell(trial, value)


def optimize(setup: Setup, store: Store) -> Any:
    """Run trials until ``setup.trials`` are finished (counting those of earlier runs of the
    same tune and of other machines on the same storage); return the study."""
    study = open_study(setup)
    recover(study)
    if not study.get_trials(deepcopy=False):
        start = inside(setup.space, {**_defaults(setup.controller), **setup.start})
        if len(start) == len(setup.space):
            study.enqueue_trial(start, user_attrs={"start": True})
    dists = distributions(setup.space)
    bar = Progress(setup, setup.progress)
    worker = f"{socket.gethostname()}:{os.getpid()}"
    try:
        while sum(finished(t) for t in study.get_trials(deepcopy=False)) < setup.trials:
            trial = study.ask(dists)
            trial.set_user_attr("worker", worker)
            try:
                run_trial(
                    study, trial, setup, store, functools.partial(bar.show, study, trial.number)
                )
            except BaseException:
                interrupt(study, trial.number, trial.params)
                raise
            bar.show(study)
    finally:
        bar.close()
    return study


def _defaults(controller: str) -> dict[str, Any]:
    from ..core.params import as_dict

    return as_dict(controller_class(controller).Params())


__all__ = [  # Progress, best_trial and finished are .progress', importable here too
    "JOURNAL",
    "PRUNERS",
    "Progress",
    "Setup",
    "best_trial",
    "distributions",
    "finished",
    "interrupt",
    "open_study",
    "optimize",
    "recover",
    "run_tasks",
    "run_trial",
    "storage_of",
    "with_params",
]
