"""``global_dwa`` on BARN worlds: the controller's time per step with its NF1 kept up to date
incrementally (``nf1_update: incremental``, the default: a compiled wavefront and repairs
behind the newly sensed cells) beside the whole numpy wavefront redone at each update
(``nf1_update: full``, how the navigation function was computed before), in the same run, on
the same worlds, with the paths checked equal. Target: a median step of at most 20 ms.

    PYTHONPATH=src python benchmarks/bench_nf1.py [--worlds 0,100,200] [--steps 400]
        [--json benchmarks/results/nf1.json]

Per step: the controller's ``compute`` time as the simulator records it (``Episode.compute_time``:
sensing and collision checks are not in it), and its CPU time (the thread's: on a shared machine
the wall clock also counts the waits for a core). Per update: the time of one NF1 update (a whole
wave or a repair). Medians over every step of every world.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from sidestep.bench.suites import barn_scenario, resolve_barn
from sidestep.metrics import format_table
from sidestep.planning import OccupancyGrid, nf1

MODES = ("incremental", "full")


def episode(path: str, index: int, mode: str, steps: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Step times (ms), NF1 update times (ms), the path (K, 3) and the steps' CPU times (ms)
    of one run."""
    sim = barn_scenario(path, index).simulator("global_dwa", {"nf1_update": mode}, seed=0)
    ctl = sim.agents[0].controller
    compute, cpu = ctl.compute, []

    def counted(obs: object) -> object:
        c0 = time.thread_time()
        out = compute(obs)
        cpu.append(time.thread_time() - c0)
        return out

    ctl.compute = counted
    planner = sim.agents[0].controller.planner  # made by reset(), when the simulator was
    update = planner.update
    updates: list[float] = []

    def timed(*args: object, **kwargs: object) -> object:
        t0 = time.perf_counter()
        out = update(*args, **kwargs)
        updates.append(time.perf_counter() - t0)
        return out

    planner.update = timed
    for _ in range(steps):
        if sim.done:
            break
        sim.step()
    tr = sim.tracks[0]
    return np.array(tr.ct) * 1e3, np.array(updates) * 1e3, np.array(tr.xs), np.array(cpu) * 1e3


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--worlds", default="0,100,200", help="BARN world positions in the file")
    ap.add_argument("--steps", type=int, default=400, help="at most this many steps a run")
    ap.add_argument("--data", default=None, help="BARN .npz (default: sidestep's lookup)")
    ap.add_argument("--json", default=None, help="write the figures to this JSON file")
    a = ap.parse_args()
    path = str(resolve_barn(a.data))
    worlds = [int(w) for w in a.worlds.split(",")]
    grid = OccupancyGrid.empty((0, 0, 1, 1), 0.1)
    nf1(grid, (0.5, 0.5))  # load (or compile, on a first run) the numba kernels before timing
    rows, steps, updates, cpus = [], {m: [] for m in MODES}, {m: [] for m in MODES}, {m: [] for m in MODES}
    for w in worlds:
        got = {m: episode(path, w, m, a.steps) for m in MODES}
        same = np.array_equal(got["incremental"][2], got["full"][2])
        for m in MODES:
            steps[m].append(got[m][0])
            updates[m].append(got[m][1])
            cpus[m].append(got[m][3])
        inc, full = got["incremental"], got["full"]
        rows.append({
            "world": w, "steps": len(inc[0]), "same path": "yes" if same else "NO",
            "step ms: incremental": float(np.median(inc[0])), "full": float(np.median(full[0])),
            "step cpu ms: incremental": float(np.median(inc[3])), "full  ": float(np.median(full[3])),
            "p95 incremental": float(np.percentile(inc[0], 95)),
            "p95 full": float(np.percentile(full[0], 95)),
            "update ms: incremental": float(np.median(inc[1])), "full ": float(np.median(full[1])),
        })
    s = {m: np.concatenate(steps[m]) for m in MODES}
    u = {m: np.concatenate(updates[m]) for m in MODES}
    fig, base = float(np.median(s["incremental"])), float(np.median(s["full"]))
    c = {m: np.concatenate(cpus[m]) for m in MODES}
    fig_cpu, base_cpu = float(np.median(c["incremental"])), float(np.median(c["full"]))
    load = os.getloadavg()
    print(f"global_dwa on BARN worlds {a.worlds} ({Path(path).name}), controller time per step; "
          f"load average {load[0]:.2f} on {os.cpu_count()} cores")
    print(format_table(rows))
    print(f"\nmedian step: {fig:.2f} ms incremental vs {base:.2f} ms full ({base / fig:.1f}x); "
          f"p95 {np.percentile(s['incremental'], 95):.1f} vs {np.percentile(s['full'], 95):.1f} ms; "
          f"mean {s['incremental'].mean():.1f} vs {s['full'].mean():.1f} ms "
          f"({s['full'].mean() / s['incremental'].mean():.0f}x)")
    print(f"median NF1 update: {np.median(u['incremental']):.2f} ms vs "
          f"{np.median(u['full']):.1f} ms ({np.median(u['full']) / np.median(u['incremental']):.0f}x)")
    print(f"median step, CPU time: {fig_cpu:.2f} ms incremental vs {base_cpu:.2f} ms full "
          f"({base_cpu / fig_cpu:.1f}x); mean {c['incremental'].mean():.1f} vs "
          f"{c['full'].mean():.1f} ms ({c['full'].mean() / c['incremental'].mean():.0f}x)")
    print(f"target: median step <= 20 ms: wall clock {'met' if fig <= 20 else 'NOT met'}, "
          f"CPU time {'met' if fig_cpu <= 20 else 'NOT met'}; "
          f"paths equal on every world: {all(r['same path'] == 'yes' for r in rows)}")
    if a.json:
        out = {
            "name": "global_dwa step on BARN (incremental NF1)", "unit": "ms",
            "figure": fig, "baseline": base, "ratio": base / fig,
            "baseline_what": "nf1_update: full (the whole numpy wavefront at each update)",
            "p95": float(np.percentile(s["incremental"], 95)),
            "p95_baseline": float(np.percentile(s["full"], 95)),
            "mean": float(s["incremental"].mean()), "mean_baseline": float(s["full"].mean()),
            "nf1_update_ms": float(np.median(u["incremental"])),
            "nf1_update_ms_baseline": float(np.median(u["full"])),
            "figure_cpu": fig_cpu, "baseline_cpu": base_cpu, "ratio_cpu": base_cpu / fig_cpu,
            "mean_cpu": float(c["incremental"].mean()), "mean_cpu_baseline": float(c["full"].mean()),
            "target": "median step <= 20 ms", "met": fig <= 20, "met_cpu": fig_cpu <= 20,
            "same_paths": all(r["same path"] == "yes" for r in rows), "worlds": worlds,
            "command": f"PYTHONPATH=src python benchmarks/bench_nf1.py --worlds {a.worlds} "
                       f"--steps {a.steps}",
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "loadavg": list(load), "cpus": os.cpu_count(), "machine": platform.machine(),
        }
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
