"""``sidestep replay`` and the ``--record`` options of ``run`` and ``bench``.

sidestep replay BAG --controller NAME [--set [robot.]KEY=VALUE ...] [--params FILE]
                [--scan TOPIC] [--odom TOPIC] [--cmd TOPIC] [--goal X,Y] [--out DIR]
                [--scan-offset X,Y,YAW] [--scans-at T,T,...] [--no-plot] [--json]
sidestep run SCENARIO ... --record FILE [--record-format foxglove|ros2]
sidestep bench SUITE ... --record DIR [--record-format foxglove|ros2]
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..core.errors import ParameterError


def _floats(text: str, option: str, n: int | None = None) -> list[float]:
    try:
        out = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        out = []
    if not out or (n is not None and len(out) != n) or not all(math.isfinite(v) for v in out):
        want = f"{n} numbers" if n else "numbers"
        raise ParameterError(f"{option} {text!r}: expected {want} separated by commas")
    return out


def add_parser(sub: Any) -> None:
    p = sub.add_parser(
        "replay",
        help="run a controller open loop on a robot's bag (ROS 2, ROS 1 or a sidestep recording)",
        description="Give a controller each recorded scan with the odometry interpolated to its "
        "stamp, and set its commands beside the recorded ones: OUT/replay.csv, "
        "OUT/replay.png and a summary.",
    )
    p.add_argument(
        "bag",
        help="a rosbag2 folder (sqlite3 or MCAP storage) or its .mcap/.db3 file, "
        "a ROS 1 .bag file, or a Foxglove .mcap that sidestep recorded",
    )
    p.add_argument("--controller", "-c", required=True, help="the controller to replay")
    p.add_argument(
        "--set",
        "-s",
        action="append",
        metavar="[robot.]KEY=VALUE",
        help="a controller parameter (KEY or NAME.KEY) or a robot setting (robot.radius, "
        "robot.model, robot.max_speed, ...); repeatable",
    )
    p.add_argument(
        "--params", "-p", metavar="FILE", help="a YAML file of overrides (KEY: VALUE, robot: {...})"
    )
    p.add_argument("--scan", default="/scan", help="sensor_msgs/LaserScan topic (default /scan)")
    p.add_argument("--odom", default="/odom", help="nav_msgs/Odometry topic (default /odom)")
    p.add_argument(
        "--cmd",
        default="/cmd_vel",
        help="recorded geometry_msgs/Twist or TwistStamped topic (default /cmd_vel; '' for none)",
    )
    p.add_argument("--goal", metavar="X,Y", help="the goal (default: the bag's /goal_pose)")
    p.add_argument(
        "--scan-offset",
        metavar="X,Y,YAW",
        help="the scan frame in the base frame (m, m, rad; default: from /tf_static, else none)",
    )
    p.add_argument(
        "--out", "-o", default="replay-results", help="output folder (default replay-results)"
    )
    p.add_argument("--scans-at", metavar="T,T,...", help="times (s, bag time) of the scans drawn")
    p.add_argument("--no-plot", dest="plot", action="store_false", help="write no figure")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=cmd_replay)


def cmd_replay(args: argparse.Namespace) -> int:
    from ..controllers.base import controller_class
    from ..core.params import overrides_from
    from ..logs.replay import replay, write_outputs

    ov = overrides_from(args.set, args.params)
    ov.check([None, "controller", args.controller, "robot"])
    ov.validated(
        controller_class(args.controller).Params(),
        [None, "controller", args.controller],
        what=f"controller {args.controller!r}: parameter ",
    )
    goal = _floats(args.goal, "--goal", 2) if args.goal else None
    scans_at = _floats(args.scans_at, "--scans-at") if args.scans_at else None
    offset = _floats(args.scan_offset, "--scan-offset", 3) if args.scan_offset else None
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out {args.out!r}: exists and is not a folder")
    result = replay(
        args.bag,
        args.controller,
        ov.controller(args.controller),
        goal=goal,
        robot=ov.get("robot"),
        scan=args.scan,
        odom=args.odom,
        cmd=args.cmd,
        scan_offset=offset,
    )
    paths = write_outputs(result, out, figure=args.plot, scans_at=scans_at)
    s = result.summary()
    if args.json:
        print(
            json.dumps(
                {
                    k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                    for k, v in s.items()
                },
                indent=2,
            )
        )
        return 0
    print(
        f"{args.bag}: {s['scans']} scans over {s['duration_s']:.1f} s replayed through "
        f"{args.controller} in {result.wall_time:.2f} s ({s['real_time_factor']:.0f}× real time)"
        + (f"; {s['skipped']} outside the odometry skipped" if s["skipped"] else "")
    )
    if s["with_recorded_command"]:
        for name, unit in (("v", "m/s"), ("omega", "rad/s")):
            print(
                f"  {name:<5}  RMS difference {s[f'{name}_rms_diff']:.4g} {unit}, largest "
                f"{s[f'{name}_max_diff']:.4g} {unit}, correlation {s[f'{name}_corr']:.4f}"
            )
    else:
        print("  no recorded command to compare with")
    print(
        f"  compute time: median {s['compute_ms_median']:.3f} ms, p95 {s['compute_ms_p95']:.3f} ms"
    )
    if result.ended:
        print(f"  stopped early: {result.ended}")
    if result.bag.note:
        print(f"  {result.bag.note}")
    print("written: " + ", ".join(str(p) for p in paths))
    return 0


# ------------------------------------------------------------------------------- recording
def add_record_options(p: Any, what: str = "FILE") -> None:
    """``--record`` and ``--record-format`` on a parser (``run``: a file; ``bench``: a folder)."""
    from ..logs.record import FORMATS

    help_ = (
        (
            "write the run to FILE: an MCAP for Foxglove, or with --record-format ros2 a rosbag2 "
            "folder that sidestep replay reads"
        )
        if what == "FILE"
        else "write every run to a file in DIR (named scenario-controller-seed-id)"
    )
    p.add_argument("--record", metavar=what, help=help_)
    p.add_argument(
        "--record-format",
        choices=FORMATS,
        default="foxglove",
        help="foxglove (default): Foxglove schemas; ros2: standard ROS 2 messages",
    )


def check_record_path(path: str, fmt: str, option: str = "--record") -> Path:
    """Refuse, before a run, a path that cannot take a recording."""
    p = Path(path)
    if not p.parent.is_dir():
        raise ParameterError(f"{option} {path!r}: the folder {str(p.parent)!r} does not exist")
    if p.is_dir() and not (p / "metadata.yaml").exists():
        raise ParameterError(f"{option} {path!r}: is a folder that is not a rosbag2")
    if fmt == "foxglove" and p.suffix.lower() != ".mcap":
        raise ParameterError(f"{option} {path!r}: a Foxglove recording is an .mcap file")
    return p


def record_run(path: str, fmt: str, simulator: Any, episodes: Sequence[Any]) -> Path:
    """Write the run of ``simulator`` (its ``episodes``) to ``path``."""
    from ..logs.record import record_episodes

    robots = [a.model for a in simulator.agents]
    return record_episodes(path, episodes, simulator.world, robots, fmt)  # type: ignore[arg-type]


__all__ = ["add_parser", "add_record_options", "check_record_path", "cmd_replay", "record_run"]
