"""Bag replay speed and recording overhead, each beside its baseline measured in the same run.

1. Replay: a 720-beam, 20 Hz bag of a dwa run through the forest (made here: the run recorded
   as a rosbag2 with MCAP storage) replayed through ``dwa``, the bag read included. Baseline:
   the bag's own duration (real time); the issue asks for at least 20× faster.
2. Recording: the same run simulated as ``sidestep run`` does (scans kept), against the run
   simulated with ``controller.info`` kept and then recorded (Foxglove MCAP; rosbag2),
   alternated. The libraries are imported once before timing, as in a benchmark worker after
   its first run; that one-time import is printed on its own. The issue asks for at most 20 %
   more wall time.

Wall time and CPU time (``time.process_time``: what it costs on a core of its own when the
machine is shared) are both printed, medians of the repeats.

    PYTHONPATH=src python benchmarks/bench_replay.py [--repeats 5]

The figures go to ``benchmarks/results/replay.json`` (``_results.record``), the README's
performance table's rows.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

SCENARIO = """\
name: forest_720
description: "The forest with a 720-beam, 4 m lidar at 20 Hz"
world:
  margin: 0.05
  random_discs:
    - {count: 18, radius: [0.15, 0.3], region: [-2.5, -2.0, 2.5, 2.0], clearance: 0.4, min_gap: 0.5}
agents:
  - start: [-4.0, 0.0, 0.0]
    goal: [4.0, 0.0]
    radius: 0.15
    sensors:
      scan: {n_beams: 720, max_range: 4.0}
sim: {dt: 0.05, t_max: 60}
"""


def _median(fn, repeats: int) -> tuple[float, float, object]:
    """Median wall and CPU seconds (this process, every thread) of ``fn()``, and its result."""
    wall, cpu, out = [], [], None
    for _ in range(repeats):
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)), float(np.median(cpu)), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    load0 = os.getloadavg()

    import sidestep
    from sidestep.logs import record_episodes, replay

    t0 = time.perf_counter()
    import foxglove  # noqa: F401
    from rosbags.highlevel import AnyReader  # noqa: F401
    from rosbags.rosbag2 import Writer  # noqa: F401
    from rosbags.typesys import Stores, get_typestore

    get_typestore(Stores.ROS2_JAZZY), get_typestore(Stores.ROS2_HUMBLE)
    t_import = time.perf_counter() - t0

    tmp = Path(tempfile.mkdtemp(prefix="bench_replay_"))
    try:
        (tmp / "forest_720.yaml").write_text(SCENARIO)
        sc = sidestep.load(str(tmp / "forest_720.yaml"))

        def run(info: bool):
            sim = sc.simulator("dwa", {}, 0, {"record_scans": True, "record_info": info})
            return sim, sim.run()

        def recorded(fmt: str) -> np.ndarray:
            """Wall and CPU time of the run with info kept and recorded, and of the writing."""
            c0, t0 = time.process_time(), time.perf_counter()
            sim, eps = run(True)
            c1, t1 = time.process_time(), time.perf_counter()
            out = tmp / ("r.mcap" if fmt == "foxglove" else "r_bag")
            shutil.rmtree(out, ignore_errors=True) if out.is_dir() else out.unlink(missing_ok=True)
            record_episodes(out, eps, sim.world, [a.model for a in sim.agents], fmt)
            c2, t2 = time.process_time(), time.perf_counter()
            return np.array([t2 - t0, t2 - t1, c2 - c0, c2 - c1])

        run(False)  # warm-up: caches, first-call costs
        sim, eps = run(False)
        ep = eps[0]
        bag = tmp / "bag"
        record_episodes(bag, eps, sim.world, [sim.agents[0].model], "ros2")
        duration = float(ep.t[len(ep.u) - 1])
        print(
            f"the bag: {len(ep.u)} scans of {ep.scans[0].ranges.size} beams at {1 / ep.dt:.0f} Hz, "
            f"{duration:.1f} s of a dwa run ({ep.status})"
        )

        replay(bag, "dwa")  # warm-up
        t_replay, c_replay, r = _median(lambda: replay(bag, "dwa"), args.repeats)
        s = r.summary()
        t_ctrl = float(r.compute_time.sum())
        print("\n1. replay through dwa (reading the bag included), median of", args.repeats)
        print(f"   baseline, real time:          {duration:8.3f} s")
        print(
            f"   replay:                       {t_replay:8.3f} s   = {duration / t_replay:5.1f}× real time "
            f"(target ≥ 20×); CPU time {c_replay:.3f} s = {duration / c_replay:5.1f}×"
        )
        print(
            f"   of which dwa.compute alone:   {t_ctrl:8.3f} s   = {duration / t_ctrl:5.1f}× real time "
            f"(median {s['compute_ms_median']:.2f} ms, p95 {s['compute_ms_p95']:.2f} ms per scan)"
        )
        print(
            f"   commands agree with the recorded ones to {max(s['v_max_diff'], s['omega_max_diff']):.2g}"
        )

        print(
            "\n2. recording overhead on the same run, baseline and recorded runs alternated, "
            f"median of {args.repeats}"
        )
        samples: dict[str, list] = {"run": [], "foxglove": [], "ros2": []}
        for fmt in ("foxglove", "ros2"):
            recorded(fmt)  # warm-up
        for _ in range(args.repeats):
            c0, t0 = time.process_time(), time.perf_counter()
            run(False)
            samples["run"].append(np.array([time.perf_counter() - t0, time.process_time() - c0]))
            for fmt in ("foxglove", "ros2"):
                samples[fmt].append(recorded(fmt))
        t_run, c_run = np.median(samples["run"], axis=0)
        over = {}
        print(
            f"   baseline, run (scans kept, as sidestep run): wall {t_run:6.3f} s, CPU {c_run:6.3f} s"
        )
        for fmt in ("foxglove", "ros2"):
            total, write, c_total, c_write = np.median(samples[fmt], axis=0)
            over[fmt] = (
                100 * (total / t_run - 1),
                100 * (c_total / c_run - 1),
                100 * write / t_run,
                100 * c_write / c_run,
            )
            print(
                f"   run + --record-format {fmt:<9}            wall {total:6.3f} s = "
                f"{100 * (total / t_run - 1):+5.1f} % (target ≤ 20 %), CPU {c_total:6.3f} s = "
                f"{100 * (c_total / c_run - 1):+5.1f} %; the writing alone: wall "
                f"{100 * write / t_run:4.1f} %, CPU {100 * c_write / c_run:4.1f} % of the run"
            )
        print(
            f"   one-time import of the recording libraries (first run of a process): {t_import:.3f} s"
        )

        def met(ok: bool) -> str:
            return "met" if ok else "NOT met"

        xw, xc = duration / t_replay, duration / c_replay
        fx, rb = over["foxglove"], over["ros2"]
        record(
            "replay",
            [
                row(
                    f"bag replay through `dwa` (reading the bag included), {ep.scans[0].ranges.size} beams "
                    f"at {1 / ep.dt:.0f} Hz, a {duration:.1f} s bag",
                    f"{xc:.1f}x real time on CPU time ({c_replay:.2f} s), {xw:.1f}x on wall clock "
                    f"({t_replay:.2f} s)",
                    f"the bag's duration {duration:.1f} s (real time); `dwa.compute` alone {t_ctrl:.2f} s "
                    f"wall, {duration / t_ctrl:.1f}x",
                    f">= 20x real time: {met(xc >= 20)} on CPU time, {met(xw >= 20)} on wall clock",
                    cpu_s=c_replay,
                    wall_s=t_replay,
                    bag_s=duration,
                    ratio_cpu=xc,
                    ratio=xw,
                    compute_s=t_ctrl,
                ),
                row(
                    "recording a run: Foxglove MCAP / rosbag2 (MCAP storage), 720 beams",
                    f"+{fx[0]:.1f} % / +{rb[0]:.1f} % wall clock, +{fx[1]:.1f} % / +{rb[1]:.1f} % CPU "
                    f"time; the writing alone {fx[3]:.1f} % / {rb[3]:.1f} % of the run's CPU time",
                    f"the same run unrecorded: {t_run:.2f} s wall, {c_run:.2f} s CPU (the libraries' "
                    f"one-time import, {t_import:.2f} s, not in it)",
                    f"<= 20 %: {met(max(fx[0], rb[0]) <= 20)} on wall clock, "
                    f"{met(max(fx[1], rb[1]) <= 20)} on CPU time",
                    foxglove_wall_pct=fx[0],
                    foxglove_cpu_pct=fx[1],
                    ros2_wall_pct=rb[0],
                    ros2_cpu_pct=rb[1],
                    run_wall_s=t_run,
                    run_cpu_s=c_run,
                    import_s=t_import,
                ),
            ],
            "python benchmarks/bench_replay.py"
            + (f" --repeats {args.repeats}" if args.repeats != 5 else ""),
            load0,
        )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
