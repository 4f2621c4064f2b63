"""The ``sidestep`` command line.

    sidestep scenarios
    sidestep controllers [NAME]
    sidestep run SCENARIO_OR_FILE [--controller NAME] [--set key=value ...] [--seed N]
                 [--plot FILE] [--animate FILE] [--map world] [--json]

Bad input (an unknown scenario, controller or parameter, an invalid scenario file) prints one
line naming what is wrong and exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Sequence

from .errors import ParameterError, SidestepError


def _value(text: str) -> Any:
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_sets(items: Sequence[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split ``key=value`` overrides into controller parameters and ``sim.*`` settings."""
    params: dict[str, Any] = {}
    sim: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise ParameterError(f"--set {item!r}: expected key=value")
        key, text = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ParameterError(f"--set {item!r}: empty key")
        if key.startswith("sim."):
            sim[key[4:]] = _value(text)
        else:
            params[key.removeprefix("controller.")] = _value(text)
    return params, sim


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if hasattr(v, "tolist"):
        return _jsonable(v.tolist())
    return v


def cmd_scenarios(args: argparse.Namespace) -> int:
    from .scenarios import builtin

    items = builtin()
    width = max(len(n) for n in items)
    for name, desc in items.items():
        print(f"{name.ljust(width)}  {desc}")
    return 0


def cmd_controllers(args: argparse.Namespace) -> int:
    from .controllers import controller_class, describe, names

    chosen = [args.name] if args.name else names()
    for n in chosen:
        cls = controller_class(n)
        needs = ", ".join(sorted(cls.requires)) or "pose only"
        print(f"{n}: {cls.summary or (cls.__doc__ or '').strip().splitlines()[0]}  [reads: {needs}]")
        for pname, default, doc in describe(n):
            print(f"    {pname} = {default!r}  {doc}")
        if len(chosen) > 1:
            print()
    return 0


METRIC_COLUMNS = ["agent", "controller", "status", "time_to_goal", "path_length",
                  "path_length_ratio", "min_clearance", "control_effort", "smoothness", "compute_ms_median",
                  "compute_ms_p95"]


def cmd_run(args: argparse.Namespace) -> int:
    from .metrics import format_table
    from .scenarios import load

    if args.plot or args.animate:  # a bad file name fails now, not after the whole run
        from .plot import check_animation_path, check_figure_path

        if args.plot:
            check_figure_path(args.plot, "--plot")
        if args.animate:
            check_animation_path(args.animate, "--animate")
    scenario = load(args.scenario)
    params, sim = parse_sets(args.set or [])
    sim.setdefault("path_ratio", True)
    if args.plot or args.animate:
        sim.setdefault("record_scans", True)
    simulator = scenario.simulator(args.controller, params, args.seed, sim, prior_map=args.map)
    episodes = simulator.run()
    if args.json:
        out = {
            "scenario": scenario.name,
            "seed": args.seed,
            "episodes": [
                {"agent": e.agent, "controller": e.controller, "params": e.params} | e.metrics()
                for e in episodes
            ],
        }
        if len(episodes) == 1:
            out |= out["episodes"][0]
        print(json.dumps(_jsonable(out), indent=2))
    else:
        rows = []
        for e in episodes:
            m = e.metrics()
            rows.append({"agent": e.agent, "controller": e.controller, **m})
        print(f"scenario {scenario.name} (seed {args.seed}): {scenario.description}")
        print(format_table(rows, METRIC_COLUMNS))
        for e in episodes:
            print(f"  {e.agent}: {e.status} — {e.reason}")
    if args.plot:
        from . import plot

        eps = episodes if len(episodes) > 1 else episodes[0]
        mid = [float(episodes[0].t[-1]) / 2] if args.rays else []
        fig = plot.figure(eps, simulator.world, rays_at=mid,
                          title=f"{scenario.name}: {episodes[0].controller}")
        path = plot.save(fig, args.plot)
        if not args.json:
            print(f"plot written to {path}")
    if args.animate:
        from . import plot

        path = plot.animate(episodes, simulator.world, args.animate)
        if not args.json:
            print(f"animation written to {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="sidestep", description="Collision avoidance for mobile robots.")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("scenarios", help="list the built-in scenarios")
    s.set_defaults(func=cmd_scenarios)

    c = sub.add_parser("controllers", help="list controllers and their parameters")
    c.add_argument("name", nargs="?", help="one controller")
    c.set_defaults(func=cmd_controllers)

    r = sub.add_parser("run", help="run a scenario and print its metrics")
    r.add_argument("scenario", help="a built-in scenario name or a YAML file")
    r.add_argument("--controller", "-c", help="controller for every agent (default: the scenario's)")
    r.add_argument("--set", "-s", action="append", metavar="KEY=VALUE",
                   help="a controller parameter, or sim.KEY for a simulation setting (repeatable)")
    r.add_argument("--seed", type=int, default=0, help="random seed of the run (default 0)")
    r.add_argument("--plot", metavar="FILE", help="write the trajectory and inputs to FILE (png, pdf, svg)")
    r.add_argument("--no-rays", dest="rays", action="store_false", help="do not draw sensor rays")
    r.add_argument("--animate", metavar="FILE", help="write an animation (.gif, or .mp4 with ffmpeg)")
    r.add_argument("--map", choices=["world"], default=None,
                   help="give every agent the static world as its prior map (bubble_band, map-based mpc)")
    r.add_argument("--json", action="store_true", help="print JSON instead of a table")
    r.set_defaults(func=cmd_run)

    try:
        from .bench import add_cli
    except ModuleNotFoundError as e:
        if e.name != f"{__package__}.bench":
            raise
    else:
        add_cli(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except SidestepError as e:
        print(f"sidestep: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sidestep: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
