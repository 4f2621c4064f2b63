"""The benchmark: suites of scenarios × controllers × seeds, run locally or on a Dask cluster,
recorded run by run, summarised as a paper's results section would show them.

    sidestep bench barn --controllers goal,potential_field --out results/barn

>>> from sidestep.bench import plan, run, report
>>> p = plan(["builtin"], ["potential_field"], seeds=1)
>>> records = run(p, "out/bench")                                 # doctest: +SKIP
>>> overall, per_suite = report(records, p, "out/bench", ["potential_field"])  # doctest: +SKIP

Records (``OUT/runs.jsonl``, one JSON line per episode): ``id`` (a hash of everything that
defines the run), ``suite``, ``scenario``, ``controller``, ``params`` (every parameter, defaults
included), ``seed``, ``status``, ``reason``, the episode metrics of
:func:`sidestep.sim.episode.episode_metrics`, on BARN ``world_id``, ``optimal_time``, ``score_k2``
and ``score_k4``, the ``path`` (at most 200 points, mm precision) for the trajectory figures, and ``wall_s`` and
``cpu_s``, the run's wall-clock time and its process's CPU time (s).
The same command gives the same records, controller timings aside
(:data:`~sidestep.bench.suites.TIMING_KEYS`).

Layer: an adapter above logs. May import: every layer up to scenarios, data, plot, logs.
"""

from __future__ import annotations

import os
import signal
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .execute import execute
from .registry import SUITES, Planner, Suite
from .store import Store, read_records
from .suites import (
    TIMING_KEYS,
    BarnRobot,
    Plan,
    Settings,
    Task,
    parse_controllers,
    parse_settings,
    parse_worlds,
    plan,
)
from .summary import COLUMNS, group_tables, markdown, summarize, tables, write_csv


def run(
    p: Plan,
    out: str | Path,
    jobs: int | None = None,
    cluster: str | None = None,
    progress: bool | None = None,
    retry_errors: bool = False,
) -> list[dict[str, Any]]:
    """Run the tasks of ``p`` not yet in ``OUT/runs.jsonl`` (each written as it ends) and
    return the records of every task of ``p``, in plan order.

    ``jobs``: worker processes (default: every core; 1 runs here); ``cluster``: a Dask
    scheduler address instead; ``progress``: the stderr bar (default: when stderr is a tty).
    """
    from .runner import Progress, run_dask, run_pool, run_serial

    ids = [t.id for t in p.tasks]
    with Store(out) as store:
        if retry_errors:
            store.drop(r["id"] for r in store.records(ids) if r.get("status") == "error")
        todo = [t for t in p.tasks if t.id not in store]
        bar = Progress(len(p.tasks), len(p.tasks) - len(todo), progress)

        def on_result(task: Task, records: list[dict[str, Any]]) -> None:
            store.add(records)
            bar.update(records)

        previous = signal.getsignal(signal.SIGTERM)
        if _main_thread():
            signal.signal(signal.SIGTERM, _interrupt)
        try:
            n = jobs or os.cpu_count() or 1
            if cluster:
                run_dask(todo, on_result, cluster)
            elif n == 1 or len(todo) <= 1:
                run_serial(todo, on_result)
            else:
                run_pool(todo, on_result, min(n, len(todo)))
        finally:
            if _main_thread():
                signal.signal(signal.SIGTERM, previous)
            bar.close()
        return store.records(ids)


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def choose_worlds(records: Sequence[dict[str, Any]], n: int = 4) -> list[str]:
    """The ``n`` scenarios on which the controllers' outcomes differ most (plan order breaks
    ties): the most telling rows of a trajectory grid."""
    order: dict[str, set[str]] = {}
    for r in records:
        order.setdefault(r["scenario"], set()).add(r.get("status", ""))
    ranked = sorted(enumerate(order.items()), key=lambda kv: (-len(kv[1][1]), kv[0]))
    return [name for _, (name, _) in ranked[:n]]


def report(
    records: Sequence[dict[str, Any]],
    p: Plan,
    out: str | Path,
    controllers: Sequence[str],
    command: str = "",
    plots: bool = True,
    plot_worlds: Sequence[str] | None = None,
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Write ``summary.csv`` (one row per controller), ``summary_by_suite.csv``,
    ``summary_by_group.csv`` (where a suite groups its worlds: DynaBARN's levels),
    ``summary.md`` and, with ``plots``, ``success.png``, ``time_to_goal.png`` and
    ``trajectories.png``; return the two tables."""
    out = Path(out)
    overall, per_suite = tables(records, controllers)
    groups = group_tables(records, controllers)
    write_csv(overall, out / "summary.csv", COLUMNS)
    write_csv(per_suite, out / "summary_by_suite.csv", ["suite", *COLUMNS])
    if groups:
        write_csv(groups, out / "summary_by_group.csv", ["suite", "group", *COLUMNS])
    figures: list[str] = []
    if plots and records:
        figures = write_plots(records, p, out, controllers, plot_worlds)
    (out / "summary.md").write_text(
        markdown(overall, per_suite, command, p.problems, figures, groups), encoding="utf-8"
    )
    return overall, per_suite


def trajectory_rows(
    records: Sequence[dict[str, Any]], p: Plan, names: Sequence[str]
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """The records and worlds of a trajectory grid: per scenario, the world of its lowest seed
    and the runs made in it."""
    from ..core.errors import SidestepError
    from .execute import world_of

    first: dict[str, Task] = {}
    for t in sorted(p.tasks, key=lambda t: t.seed):
        first.setdefault(t.scenario, t)
    for n in names:
        if n not in first:
            raise SidestepError(f"--plot-worlds: {n!r} is not a scenario of this bench")
    drawn = [
        r for r in records if r["scenario"] in names and r["seed"] == first[r["scenario"]].seed
    ]
    return drawn, {n: world_of(first[n]) for n in names}


def write_plots(
    records: Sequence[dict[str, Any]],
    p: Plan,
    out: Path,
    controllers: Sequence[str],
    plot_worlds: Sequence[str] | None = None,
) -> list[str]:
    from .. import plot
    from ..plot.bench import plot_success, plot_times, plot_trajectory_grid

    paths = []
    ax = plot_success(records, controllers)
    paths.append(plot.save(ax.figure, out / "success.png"))
    ax = plot_times(records, controllers)
    paths.append(plot.save(ax.figure, out / "time_to_goal.png"))
    names = list(plot_worlds) if plot_worlds else choose_worlds(records)
    drawn, worlds = trajectory_rows(records, p, names)
    fig = plot_trajectory_grid(drawn, worlds, controllers)
    paths.append(plot.save(fig, out / "trajectories.png"))
    return [str(x) for x in paths]


__all__ = [
    "SUITES",
    "TIMING_KEYS",
    "BarnRobot",
    "Plan",
    "Planner",
    "Settings",
    "Store",
    "Suite",
    "Task",
    "choose_worlds",
    "execute",
    "parse_controllers",
    "parse_settings",
    "parse_worlds",
    "plan",
    "read_records",
    "report",
    "run",
    "summarize",
    "tables",
    "trajectory_rows",
]
