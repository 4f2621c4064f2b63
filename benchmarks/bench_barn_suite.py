"""The whole BARN training suite with every controller (``sidestep bench barn -c all``),
extrapolated from a sample of its worlds: each controller's mean CPU time per world (the run's
process time, ``cpu_s`` of the records, which a shared machine's waits do not inflate) times
the suite's worlds, over the worker processes (one per core). Target: at most 30 minutes.

    PYTHONPATH=src python benchmarks/bench_barn_suite.py [--worlds 1,31,...] [--from DIR]

The figures go to ``benchmarks/results/barn_suite.json`` (``_results.record``), the README's
performance table's row.

Without ``--from`` the sample is run first, one run at a time (``--jobs 1``), into ``--out``,
after an untimed pass of every controller over the sample's first world (so that numba's
on-disk cache holds the compiled kernels, as it does after a suite's first run; a fresh
checkout compiles them once, which the records would otherwise count); with ``--from``, the
records already in DIR/runs.jsonl are read. The figure leaves out what a pool
adds (process start, imports, loading compiled kernels once per worker) and assumes the cores
are otherwise idle: it is an extrapolation, said as one.

``--exclude NAMES`` leaves controllers out of the sample (one whose runs would not end in the
time a benchmark has); each one left out is timed instead on the sample's first world for
``--probe-steps`` steps (CPU time per step, after one untimed step), and the row says that the
figure is for the others and what a step of each left-out one costs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

SAMPLE = "1,31,61,91,121,151,181,211,241,271"  # every 25th world of barn_train.npz
TARGET_MIN = 30.0


def probe(name: str, world: int, steps: int, data: str | None) -> float:
    """Median CPU seconds of a step of ``name`` on BARN world ``world`` (after one step)."""
    import time

    from sidestep.bench.suites import _barn, barn_scenario, resolve_barn

    path = str(resolve_barn(data))
    index = [int(i) for i in _barn(path).world_id].index(world)
    sim = barn_scenario(path, index).simulator(name, {}, seed=0)
    sim.step()
    times = []
    for _ in range(steps):
        if sim.done:
            break
        c0 = time.process_time()
        sim.step()
        times.append(time.process_time() - c0)
    return float(np.median(times)) if times else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", default=SAMPLE, help="BARN world ids of the sample")
    ap.add_argument(
        "--from", dest="src", default=None, help="read DIR/runs.jsonl instead of running"
    )
    ap.add_argument("--out", default="bench-results/barn-sample", help="where the sample is run")
    ap.add_argument("--data", default=None, help="BARN .npz file")
    ap.add_argument("--suite-worlds", type=int, default=250, help="worlds in the whole suite")
    ap.add_argument("--cores", type=int, default=os.cpu_count() or 1, help="worker processes")
    ap.add_argument("--exclude", default="", help="controllers left out of the sample (a,b)")
    ap.add_argument("--probe-steps", type=int, default=3, help="steps timed of each left out")
    a = ap.parse_args()
    load0 = os.getloadavg()
    src = Path(a.src or a.out)
    from sidestep.controllers import names

    excluded = [c for c in a.exclude.split(",") if c]
    unknown = sorted(set(excluded) - set(names()))
    if unknown:
        raise SystemExit(f"--exclude: no controller named {unknown[0]!r}")
    chosen = ",".join(c for c in names() if c not in excluded) if excluded else "all"
    if a.src is None:

        def bench(worlds: str, out: Path) -> None:
            cmd = [
                sys.executable,
                "-m",
                "sidestep",
                "bench",
                "barn",
                "-c",
                chosen,
                "--worlds",
                worlds,
                "--jobs",
                "1",
                "--no-plots",
                "-q",
                "-o",
                str(out),
            ]
            subprocess.run(cmd + (["--data", a.data] if a.data else []), check=True)

        # `sidestep bench` resumes: a rerun into the same folders runs only what is missing
        bench(a.worlds.split(",")[0], src.with_name(src.name + "-warmup"))
        bench(a.worlds, src)
    recs = [
        json.loads(line) for line in (src / "runs.jsonl").read_text().splitlines() if line.strip()
    ]
    by: dict[str, list[dict]] = defaultdict(list)
    for r in recs:
        by[r["controller"]].append(r)
    rows, total = [], 0.0
    for c, rs in sorted(by.items(), key=lambda kv: -np.mean([r.get("cpu_s", 0.0) for r in kv[1]])):
        cpu = np.array([r.get("cpu_s", np.nan) for r in rs], dtype=float)
        wall = np.array([r.get("wall_s", np.nan) for r in rs], dtype=float)
        per_world = float(np.nanmean(cpu))
        total += per_world
        rows.append(
            (
                c,
                len(rs),
                per_world,
                float(np.nanmax(cpu)),
                float(np.nanmean(wall)),
                per_world * a.suite_worlds / 60,
                sum(r["status"] == "error" for r in rs),
            )
        )
    print(
        f"BARN sample: {len(recs)} runs from {src}/runs.jsonl; load average "
        f"{os.getloadavg()[0]:.2f} on {os.cpu_count()} cores"
    )
    print(
        f"{'controller':16s} {'runs':>4s} {'cpu s/world':>11s} {'max':>6s} {'wall s':>7s} "
        f"{'suite cpu min':>13s} {'errors':>6s}"
    )
    for c, n, m, mx, w, suite, err in rows:
        print(f"{c:16s} {n:4d} {m:11.2f} {mx:6.1f} {w:7.1f} {suite:13.1f} {err:6d}")
    minutes = total * a.suite_worlds / a.cores / 60
    label = f"all but {a.exclude}" if excluded else "all controllers"
    print(
        f"\n{label}: {total:.1f} CPU s per world; {a.suite_worlds} worlds on {a.cores} "
        f"workers: {minutes:.1f} min (extrapolated), target <= {TARGET_MIN:.0f} min: "
        f"{'met' if minutes <= TARGET_MIN else 'NOT met'} ({TARGET_MIN / minutes:.2f}x margin)"
    )
    first = int(a.worlds.split(",")[0])
    probes = {c: probe(c, first, a.probe_steps, a.data) for c in excluded}
    for c, t in probes.items():
        print(
            f"left out: {c}, {t:.2f} CPU s a step on BARN world {first} (median of {a.probe_steps})"
        )
    wall_total = sum(r[4] for r in rows)
    slowest = rows[0]
    met = "met" if minutes <= TARGET_MIN else "NOT met"
    n_worlds = max(len(rs) for rs in by.values())  # runs of a controller: one per world
    command = (
        "python benchmarks/bench_barn_suite.py"
        + (f" --worlds {a.worlds}" if a.worlds != SAMPLE else "")
        + (f" --exclude {a.exclude}" if excluded else "")
    )
    left_out = "; ".join(
        f"`{c}` left out: {t:.2f} CPU s a step on world {first} (median of "
        f"{a.probe_steps} steps), so the suite with it is not met"
        for c, t in probes.items()
    )
    which = f"every controller but {', '.join(excluded)}" if excluded else "every controller"
    record(
        "barn_suite",
        [
            row(
                f"BARN training suite ({a.suite_worlds} worlds) x {which} ({len(rows)}), "
                f"extrapolated from {n_worlds} sampled worlds",
                f"{minutes:.1f} min on {a.cores} workers, from CPU time ({total:.1f} CPU s per world; "
                f"the sample's wall clock under load: {wall_total:.1f} s per world)",
                f"none but the target: {TARGET_MIN / minutes:.2f}x margin; slowest controller "
                f"`{slowest[0]}` {slowest[2]:.2f} CPU s per world",
                f"<= {TARGET_MIN:.0f} min: {met}"
                + (f" for these {len(rows)}" if excluded else "")
                + " (CPU time; an extrapolation: pool start, imports and a busy machine are not in it)"
                + (f"; {left_out}" if excluded else ""),
                minutes=minutes,
                cpu_s_per_world=total,
                wall_s_per_world=wall_total,
                ratio=TARGET_MIN / minutes,
                **{f"cpu_s_{r[0]}": r[2] for r in rows},
                **{f"step_cpu_s_{c}": t for c, t in probes.items()},
            )
        ],
        command,
        load0 if a.src is None else None,
        "" if a.src is None else f"read from the records in {src}/runs.jsonl (not run now)",
    )


if __name__ == "__main__":
    main()
