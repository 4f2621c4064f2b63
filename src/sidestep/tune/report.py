"""What a tune leaves in OUT: the starting point and the best trial on both parts, the best
parameters as a ``--params`` file, Optuna's figures.

- ``best.yaml``: ``CONTROLLER: {key: value}``, the tuned parameters of the best trial with the
  starting point's ``--set`` / ``--params`` values, read as it is by
  ``sidestep run/bench --params OUT/best.yaml`` (:func:`sidestep.core.params.read_overrides`);
- ``summary.md``: the command, the split, the table of the starting point (the defaults unless
  ``--set`` or ``--params`` changed them) against the best trial on the training and the
  validation worlds, the parameters, the trials;
- ``history.png`` (Optuna's optimisation history), ``importance.png`` (parameter importances,
  Optuna's default evaluator), and ``pareto.png`` with two objectives.

The validation worlds are run only here, once per parameter set, after the trials: the tuner
never sees them.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path
from typing import Any

import yaml

from ..bench.store import Store
from ..bench.summary import markdown_table, summarize
from ..core.params import read_overrides
from .progress import best_trial, finished
from .split import objective_value
from .study import Setup, _defaults, run_tasks, with_params

COLUMNS = [
    "parameters",
    "part",
    "worlds",
    "runs",
    "objective",
    "success",
    "collision",
    "stuck",
    "timeout",
    "mean_time",
    "compute_ms_median",
]


def evaluate(setup: Setup, store: Store, params: dict[str, Any]) -> dict[str, list[dict]]:
    """The records of the parameter set ``params`` (over the starting point) on both parts."""
    return {
        part: run_tasks(with_params(tasks, params, "best"), store, setup.jobs, setup.cluster)
        for part, tasks in (("train", setup.split.train), ("valid", setup.split.valid))
    }


def table(setup: Setup, results: dict[str, dict[str, list[dict]]]) -> list[dict[str, Any]]:
    rows = []
    for who, parts in results.items():
        for part, recs in parts.items():
            row = summarize(recs, setup.controller)
            worlds = len({world_key_of(r) for r in recs})
            rows.append(
                {
                    **row,
                    "parameters": who,
                    "part": part,
                    "worlds": worlds,
                    "objective": objective_value(recs, setup.objective),
                }
            )
    return rows


def world_key_of(record: dict[str, Any]) -> str:
    if record.get("suite") == "forest":
        return f"forest:{record['scenario']}/seed{record['seed']}"
    return f"{record.get('suite')}:{record.get('scenario')}"


def write_best(setup: Setup, trial: Any, path: Path) -> Path:
    """``best.yaml``, checked by reading it back with the ``--params`` reader."""
    values = {**setup.start, **trial.params}
    head = [
        f"# sidestep tune: trial {trial.number}, the best of {setup.trials} finished trials; "
        f"{setup.objective} {trial.values[0]:.4f} on the training worlds",
        f"# {setup.command}",
        f"# use: sidestep bench SUITE -c {setup.controller} --params {path.name}"
        f"  (or sidestep run SCENARIO -c {setup.controller} --params {path.name})",
    ]
    if setup.extra:
        head.append(f"# tuned with these settings too: {setup.extra}")
    text = "\n".join(head) + "\n" + yaml.safe_dump({setup.controller: values}, sort_keys=False)
    path.write_text(text, encoding="utf-8")
    read_overrides(path)
    return path


def figures(study: Any, setup: Setup, out: Path) -> tuple[list[str], list[str]]:
    """Optuna's history and importance plots (matplotlib), the Pareto front with two
    objectives; the files written and the notes of those that could not be drawn."""
    import optuna.visualization.matplotlib as vm

    from .. import plot

    multi = setup.pareto
    target = (lambda t: t.values[0]) if multi else None
    name = setup.objective
    jobs: list[tuple[str, Any]] = [
        (
            "history.png",
            lambda: vm.plot_optimization_history(study, target=target, target_name=name),
        ),
        (
            "importance.png",
            lambda: vm.plot_param_importances(study, target=target, target_name=name),
        ),
    ]
    if multi:
        jobs.append(
            (
                "pareto.png",
                lambda: vm.plot_pareto_front(study, target_names=[name, "compute ms per step"]),
            )
        )
    written, notes = [], []
    for fname, draw in jobs:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ax = draw()
            fig = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
            fig.set_size_inches(7, 4.5)
            fig.tight_layout()
            written.append(str(plot.save(fig, out / fname)))
        except Exception as e:
            notes.append(f"{fname}: not drawn ({type(e).__name__}: {e})")
    return written, notes


def _table(rows: list[dict[str, Any]]) -> str:
    """The results as markdown, the two text columns left-aligned."""
    lines = markdown_table(rows, COLUMNS).splitlines()
    lines[1] = "| --- | --- | " + " | ".join("---:" for _ in COLUMNS[2:]) + " |"
    return "\n".join(lines)


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else "–"
    return str(v)


def markdown(
    setup: Setup,
    study: Any,
    best: Any,
    rows: list[dict[str, Any]],
    start_name: str,
    figs: list[str],
    notes: list[str],
) -> str:
    from collections import Counter

    trials = study.get_trials(deepcopy=False)
    states = Counter(t.state.name.lower() for t in trials if finished(t))
    lost = sum(1 for t in trials if not finished(t) and t.state.name == "FAIL")
    start = {**_defaults(setup.controller), **setup.start}
    params = ["| parameter | searched | " + start_name + " | best |", "| --- | --- | ---: | ---: |"]
    params += [
        f"| `{d.name}` | {d.text()} | {_fmt(start.get(d.name))} | {_fmt(best.params.get(d.name))} |"
        for d in setup.space
    ]
    train, valid = setup.split.worlds("train"), setup.split.worlds("valid")
    parts = [
        f"# sidestep tune: `{setup.controller}`",
        "",
        f"Command: `{setup.command}`",
        "",
        f"Objective: `{setup.objective}` over the training worlds (higher is better; ties broken "
        "by the mean time to goal)"
        + (
            ", with the median compute time per step as a second objective (NSGA-II)"
            if setup.pareto
            else ""
        )
        + ". "
        f"Trials: {sum(states.values())} finished "
        f"({', '.join(f'{v} {k}' for k, v in sorted(states.items()))})"
        + (f", {lost} interrupted and asked again" if lost else "")
        + f"; the best is trial {best.number}.",
        "",
        f"Worlds: {len(train)} training (tuned on, in {len(setup.split.chunks)} chunks for "
        f"pruning), {len(valid)} validation (never seen by the tuner), split by the fixed rule "
        "of `sidestep.tune.split` (SHA-1 of the world's name).",
        "",
        "Rates are fractions of runs, `mean_time` the mean time to goal (s) of the successful "
        "runs, `compute_ms_median` the median controller time per step (ms).",
        "",
        _table(rows),
        "",
        "## Parameters",
        "",
        *params,
        "",
        "The best set is `best.yaml`: `sidestep bench SUITE -c "
        f"{setup.controller} --params best.yaml`.",
        "",
        "## Worlds",
        "",
        "Training: " + ", ".join(k.split(":", 1)[1] for k in train),
        "",
        "Validation: " + (", ".join(k.split(":", 1)[1] for k in valid) or "none"),
    ]
    if setup.pareto:
        front = sorted(study.best_trials, key=lambda t: -t.values[0])
        parts += [
            "",
            "## Pareto front (training worlds)",
            "",
            f"| trial | {setup.objective} | compute ms per step |",
            "| ---: | ---: | ---: |",
        ]
        parts += [f"| {t.number} | {t.values[0]:.4f} | {t.values[1]:.4g} |" for t in front]
    if figs or notes:
        parts += ["", "## Figures", ""] + [f"![{Path(f).stem}]({Path(f).name})" for f in figs]
        parts += [f"- {n}" for n in notes]
    return "\n".join(parts) + "\n"


def write(study: Any, setup: Setup, store: Store, plots: bool = True) -> list[dict[str, Any]]:
    """Evaluate the starting point and the best trial on both parts; write every output."""
    best = best_trial(study)
    if best is None:
        from ..core.errors import SidestepError

        raise SidestepError(
            f"no trial of the tune completed (see {setup.out}/summary of the study)"
        )
    start_name = "start" if setup.start else "defaults"
    results = {start_name: evaluate(setup, store, {}), "best": evaluate(setup, store, best.params)}
    rows = table(setup, results)
    write_best(setup, best, setup.out / "best.yaml")
    figs, notes = figures(study, setup, setup.out) if plots else ([], [])
    text = markdown(setup, study, best, rows, start_name, figs, notes)
    (setup.out / "summary.md").write_text(text, encoding="utf-8")
    return rows


__all__ = ["COLUMNS", "evaluate", "figures", "markdown", "table", "write", "write_best"]
