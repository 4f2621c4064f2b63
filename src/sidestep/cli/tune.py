"""``sidestep tune``: the command line of the tuner."""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
from pathlib import Path
from typing import Any

from ..core.errors import ParameterError


def add_parser(sub: Any) -> None:
    from ..tune.split import DEFAULT_HOLDOUT, OBJECTIVES
    from ..tune.study import PRUNERS
    from .bench import add_world_options

    t = sub.add_parser(
        "tune",
        help="tune a controller's parameters with Optuna on training worlds, judged on held-out ones",
        description=(
            "Search a controller's parameters with Optuna (ask and tell) on the training part of "
            "the suites' worlds; report the starting point and the best trial on the training "
            "and the validation part (never seen by the tuner). Writes OUT/best.yaml (for "
            "--params), OUT/summary.md, history.png, importance.png; re-running the same command "
            "resumes a stopped tune."
        ),
    )
    t.add_argument("controller", metavar="CONTROLLER", help="the controller to tune")
    t.add_argument(
        "suites",
        nargs="+",
        metavar="SUITE",
        help="builtin, forest, barn, or scenario files / folders of them",
    )
    t.add_argument("--trials", type=int, default=30, help="finished trials to reach (default 30)")
    t.add_argument(
        "--space",
        metavar="FILE",
        help="YAML search space (parameter: [low, high] | {low, high, log, step} | "
        "{choices: [...]}); default: the parameters the controller marks tunable",
    )
    t.add_argument(
        "--objective",
        default="score_k4",
        choices=OBJECTIVES,
        help="maximised over the training worlds: the BARN score (k = 4 or 2) or the "
        "success rate (default score_k4; ties broken by time to goal)",
    )
    t.add_argument(
        "--pareto",
        action="store_true",
        help="two objectives, the objective and the compute time per step (NSGA-II; no pruning)",
    )
    t.add_argument(
        "--out", "-o", default="tune-results", help="results folder (default tune-results)"
    )
    where = t.add_mutually_exclusive_group()
    where.add_argument(
        "--jobs",
        "-j",
        type=int,
        help="worker processes for a trial's runs (default: every core; 1: here)",
    )
    where.add_argument("--cluster", metavar="ADDRESS", help="run on the Dask scheduler at ADDRESS")
    t.add_argument(
        "--storage",
        metavar="URL",
        help="Optuna storage: a database URL (sqlite:///x.db, postgresql://...) shared "
        "by many machines, or a journal file (default OUT/study.journal)",
    )
    t.add_argument("--seed", type=int, default=0, help="seed of the sampler (default 0)")
    t.add_argument(
        "--holdout",
        type=float,
        default=DEFAULT_HOLDOUT,
        help=f"fraction of the worlds held out for validation (default {DEFAULT_HOLDOUT})",
    )
    t.add_argument(
        "--chunks",
        type=int,
        default=4,
        help="chunks of training worlds, the steps of pruning (default 4)",
    )
    t.add_argument("--pruner", default="median", choices=PRUNERS, help="pruner (default median)")
    t.add_argument(
        "--set",
        "-s",
        action="append",
        default=[],
        metavar="[TARGET.]KEY=VALUE",
        help="the starting point: a controller parameter (KEY), sim.KEY or robot.KEY "
        "(repeatable; over --params)",
    )
    t.add_argument("--params", "-p", metavar="FILE", help="the starting point as a YAML file")
    add_world_options(t)
    t.add_argument("--no-plots", dest="plots", action="store_false", help="write no figures")
    t.add_argument("--quiet", "-q", action="store_true", help="no progress line and no table")
    t.set_defaults(func=cmd_tune)


def setup_of(args: argparse.Namespace) -> Any:
    """The checked :class:`~sidestep.tune.study.Setup` of the command line."""
    from ..bench import parse_settings
    from ..controllers.base import controller_class
    from ..tune.space import space_of
    from ..tune.split import check_objective, split
    from ..tune.study import Setup
    from .bench import plan_worlds

    for opt, v, least in (
        ("--trials", args.trials, 1),
        ("--jobs", args.jobs, 1),
        ("--chunks", args.chunks, 1),
        ("--seed", args.seed, 0),
    ):
        if v is not None and v < least:
            raise ParameterError(f"{opt} must be at least {least}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        raise ParameterError(f"--out {args.out!r}: exists and is not a folder")
    controller_class(args.controller)
    space = space_of(args.controller, args.space)
    settings = parse_settings(args.set, [args.controller], args.params)
    if settings.robot and "barn" not in args.suites:
        raise ParameterError("--set robot.*: the robot settings apply to the barn suite only")
    p = plan_worlds(args, [args.controller], settings)
    check_objective(args.objective, p.tasks)
    parts = split(p.tasks, args.holdout, args.chunks)
    argv = sys.argv[2:] if len(sys.argv) > 1 and sys.argv[1] == "tune" else None
    command = "sidestep tune " + " ".join(shlex.quote(a) for a in argv) if argv else "sidestep tune"
    extra = {k: dict(v) for k, v in (("sim", settings.sim), ("robot", settings.robot)) if v}
    return Setup(
        args.controller,
        parts,
        space,
        dict(settings.params[args.controller]),
        args.objective,
        args.trials,
        Path(args.out),
        args.storage,
        args.seed,
        args.jobs,
        args.cluster,
        args.pruner,
        args.pareto,
        False if args.quiet else None,
        command,
        extra,
    )


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def cmd_tune(args: argparse.Namespace) -> int:
    from ..bench.store import Store
    from ..sim.metrics import format_table
    from ..tune import report
    from ..tune.study import optimize

    setup = setup_of(args)
    previous = signal.signal(signal.SIGTERM, _interrupt)  # a kill ends the trial cleanly
    try:
        with Store(setup.out) as store:
            study = optimize(setup, store)
            rows = report.write(study, setup, store, args.plots)
    finally:
        signal.signal(signal.SIGTERM, previous)
    if not args.quiet:
        n_train, n_valid = len(setup.split.worlds("train")), len(setup.split.worlds("valid"))
        print(
            f"{args.controller}: {setup.trials} trials on {n_train} training worlds; "
            f"{n_valid} validation worlds held out, in {setup.out}"
        )
        print(format_table(rows, report.COLUMNS))
        print(
            f"written: {setup.out}/best.yaml, summary.md"
            + (", history.png, importance.png" if args.plots else "")
            + (", pareto.png" if args.plots and args.pareto else "")
        )
    return 0
