"""Throughput of ``sidestep bench`` on the whole BARN training split with ``potential_field``.

    python benchmarks/bench_barn_throughput.py [--data FILE] [--repeat N] [--worlds IDS]

Runs the full command (planning, every run, records, summary; no figures) as a subprocess,
first on the local process pool over every core (the default), then in one process
(``--jobs 1``, the baseline), and prints the median wall time of each, the ratio, the
throughput, and the peak resident memory of the whole process tree (parent and workers
together, sampled every 20 ms from /proc). Targets: ≤ 60 s and ≤ 1 GB. The CPU time of the
process tree (``os.times`` of the waited children) is printed beside the wall clock. The
figures go to ``benchmarks/results/barn_throughput.json`` (``_results.record``), the README's
performance table's row.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _results import record, row  # benchmarks/_results.py (the script's own folder)

ROOT = Path(__file__).resolve().parents[1]
TARGET_S, TARGET_MB = 60.0, 1024.0


def _tree(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        out.append(p)
        try:
            for task in os.listdir(f"/proc/{p}/task"):
                with open(f"/proc/{p}/task/{task}/children") as f:
                    todo += [int(c) for c in f.read().split()]
        except OSError:
            continue
    return out


def _rss_mb(pids: list[int]) -> float:
    total = 0
    for p in pids:
        try:
            with open(f"/proc/{p}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1])
        except OSError:
            continue
    return total / 1024


def bench_once(data: str, jobs: int | None, worlds: str | None) -> tuple[float, float, int, float]:
    """(wall s, peak tree RSS MB, runs, CPU s of the process tree) of one full command."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [
            sys.executable,
            "-m",
            "sidestep.cli",
            "bench",
            "barn",
            "--data",
            data,
            "-c",
            "potential_field",
            "--out",
            out,
            "--no-plots",
            "-q",
        ]
        if jobs:
            cmd += ["--jobs", str(jobs)]
        if worlds:
            cmd += ["--worlds", worlds]
        env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
        t0, c0 = time.perf_counter(), os.times()
        proc = subprocess.Popen(cmd, env=env)
        peak = 0.0
        while proc.poll() is None:
            peak = max(peak, _rss_mb(_tree(proc.pid)))
            time.sleep(0.02)
        wall, c1 = time.perf_counter() - t0, os.times()
        cpu = c1.children_user + c1.children_system - c0.children_user - c0.children_system
        if proc.returncode != 0:
            raise SystemExit(f"bench failed with status {proc.returncode}")
        with open(Path(out) / "runs.jsonl") as f:
            runs = sum(1 for _ in f)
    return wall, peak, runs, cpu


def main() -> None:
    sys.path.insert(0, str(ROOT / "src"))
    from sidestep.bench.suites import resolve_barn

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", help="BARN .npz (default: as sidestep bench resolves it)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each mode (median reported)")
    ap.add_argument("--worlds", help="a subset of world ids (default: all)")
    args = ap.parse_args()
    load0 = os.getloadavg()
    data = str(resolve_barn(args.data))
    cores = os.cpu_count() or 1
    rows = []
    for label, jobs in ((f"process pool ({cores} workers)", None), ("one process (baseline)", 1)):
        res = [bench_once(data, jobs, args.worlds) for _ in range(args.repeat)]
        walls = sorted(r[0] for r in res)
        cpus = sorted(r[3] for r in res)
        rows.append(
            (label, walls[len(walls) // 2], max(r[1] for r in res), res[0][2], cpus[len(cpus) // 2])
        )
    base = rows[1][1]
    print(
        f"\nBARN throughput, potential_field, {rows[0][3]} runs, {cores} cores, "
        f"median of {args.repeat}"
    )
    print(
        f"{'mode':<30} {'wall (s)':>9} {'CPU (s)':>8} {'runs/s':>8} {'peak RSS (MB)':>14} "
        f"{'vs baseline':>12}"
    )
    for label, wall, peak, runs, cpu in rows:
        print(
            f"{label:<30} {wall:9.1f} {cpu:8.1f} {runs / wall:8.1f} {peak:14.0f} {base / wall:11.2f}x"
        )
    wall, peak, cpu = rows[0][1], rows[0][2], rows[0][4]
    print(
        f"\ntarget: wall ≤ {TARGET_S:.0f} s: {'met' if wall <= TARGET_S else 'NOT met'} ({wall:.1f} s); "
        f"peak RSS ≤ {TARGET_MB:.0f} MB: {'met' if peak <= TARGET_MB else 'NOT met'} ({peak:.0f} MB)"
    )
    n = rows[0][3]
    cmd = "python benchmarks/bench_barn_throughput.py" + "".join(
        f" --{k} {v}"
        for k, v in (("repeat", args.repeat if args.repeat != 1 else None), ("worlds", args.worlds))
        if v
    )
    record(
        "barn_throughput",
        [
            row(
                f"`sidestep bench barn -c potential_field`, {n} runs (the whole command: planning, "
                "runs, records, summary)",
                f"{wall:.1f} s wall clock on {cores} workers ({cpu:.1f} s CPU time of the process tree), "
                f"{peak:.0f} MB peak",
                f"one process (`--jobs 1`) {base:.1f} s wall, {rows[1][4]:.1f} s CPU: {base / wall:.2f}x",
                f"<= {TARGET_S:.0f} s, <= {TARGET_MB / 1024:.0f} GB: {'met' if wall <= TARGET_S else 'NOT met'} "
                f"on wall clock, {'met' if peak <= TARGET_MB else 'NOT met'} on memory",
                wall_s=wall,
                cpu_s=cpu,
                peak_mb=peak,
                baseline_wall_s=base,
                baseline_cpu_s=rows[1][4],
                ratio=base / wall,
                runs=float(n),
            )
        ],
        cmd,
        load0,
    )


if __name__ == "__main__":
    main()
