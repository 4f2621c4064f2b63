"""``global_dwa`` on BARN worlds: the controller's time per step with its NF1 kept up to date
incrementally (``nf1_update: incremental``, the default: a compiled wavefront and repairs
behind the newly sensed cells) beside the whole numpy wavefront redone at each update
(``nf1_update: full``, how the navigation function was computed before), in the same run, on
the same worlds, with the paths checked equal. Target: a median step of at most 20 ms.

    PYTHONPATH=src python benchmarks/bench_nf1.py [--worlds 0,100,200] [--steps 400]

The figures go to ``benchmarks/results/nf1.json`` (``_results.record``), the README's
performance table's row.

Per step: the controller's ``compute`` time as the simulator records it (``Episode.compute_time``:
sensing and collision checks are not in it), and its CPU time (the thread's: on a shared machine
the wall clock also counts the waits for a core). Per update: the time of one NF1 update (a whole
wave or a repair). Medians over every step of every world.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

from sidestep.bench.suites import barn_scenario, resolve_barn
from sidestep.planning import OccupancyGrid, nf1
from sidestep.sim.metrics import format_table

MODES = ("incremental", "full")


def episode(
    path: str, index: int, mode: str, steps: int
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
    a = ap.parse_args()
    load0 = os.getloadavg()
    path = str(resolve_barn(a.data))
    worlds = [int(w) for w in a.worlds.split(",")]
    grid = OccupancyGrid.empty((0, 0, 1, 1), 0.1)
    nf1(grid, (0.5, 0.5))  # load (or compile, on a first run) the numba kernels before timing
    rows, steps, updates, cpus = (
        [],
        {m: [] for m in MODES},
        {m: [] for m in MODES},
        {m: [] for m in MODES},
    )
    for w in worlds:
        got = {m: episode(path, w, m, a.steps) for m in MODES}
        same = np.array_equal(got["incremental"][2], got["full"][2])
        for m in MODES:
            steps[m].append(got[m][0])
            updates[m].append(got[m][1])
            cpus[m].append(got[m][3])
        inc, full = got["incremental"], got["full"]
        rows.append(
            {
                "world": w,
                "steps": len(inc[0]),
                "same path": "yes" if same else "NO",
                "step ms: incremental": float(np.median(inc[0])),
                "full": float(np.median(full[0])),
                "step cpu ms: incremental": float(np.median(inc[3])),
                "full  ": float(np.median(full[3])),
                "p95 incremental": float(np.percentile(inc[0], 95)),
                "p95 full": float(np.percentile(full[0], 95)),
                "update ms: incremental": float(np.median(inc[1])),
                "full ": float(np.median(full[1])),
            }
        )
    s = {m: np.concatenate(steps[m]) for m in MODES}
    u = {m: np.concatenate(updates[m]) for m in MODES}
    fig, base = float(np.median(s["incremental"])), float(np.median(s["full"]))
    c = {m: np.concatenate(cpus[m]) for m in MODES}
    fig_cpu, base_cpu = float(np.median(c["incremental"])), float(np.median(c["full"]))
    load = os.getloadavg()
    print(
        f"global_dwa on BARN worlds {a.worlds} ({Path(path).name}), controller time per step; "
        f"load average {load[0]:.2f} on {os.cpu_count()} cores"
    )
    print(format_table(rows))
    print(
        f"\nmedian step: {fig:.2f} ms incremental vs {base:.2f} ms full ({base / fig:.1f}x); "
        f"p95 {np.percentile(s['incremental'], 95):.1f} vs {np.percentile(s['full'], 95):.1f} ms; "
        f"mean {s['incremental'].mean():.1f} vs {s['full'].mean():.1f} ms "
        f"({s['full'].mean() / s['incremental'].mean():.0f}x)"
    )
    print(
        f"median NF1 update: {np.median(u['incremental']):.2f} ms vs "
        f"{np.median(u['full']):.1f} ms ({np.median(u['full']) / np.median(u['incremental']):.0f}x)"
    )
    print(
        f"median step, CPU time: {fig_cpu:.2f} ms incremental vs {base_cpu:.2f} ms full "
        f"({base_cpu / fig_cpu:.1f}x); mean {c['incremental'].mean():.1f} vs "
        f"{c['full'].mean():.1f} ms ({c['full'].mean() / c['incremental'].mean():.0f}x)"
    )
    print(
        f"target: median step <= 20 ms: wall clock {'met' if fig <= 20 else 'NOT met'}, "
        f"CPU time {'met' if fig_cpu <= 20 else 'NOT met'}; "
        f"paths equal on every world: {all(r['same path'] == 'yes' for r in rows)}"
    )
    met = {k: "met" if v <= 20 else "NOT met" for k, v in (("wall", fig), ("cpu", fig_cpu))}
    same = all(r["same path"] == "yes" for r in rows)
    mean_i, mean_f = float(s["incremental"].mean()), float(s["full"].mean())
    upd_i, upd_f = float(np.median(u["incremental"])), float(np.median(u["full"]))
    args = (f" --worlds {a.worlds}" if a.worlds != "0,100,200" else "") + (
        f" --steps {a.steps}" if a.steps != 400 else ""
    )
    record(
        "nf1",
        [
            row(
                f"`global_dwa` step on BARN worlds {', '.join(map(str, worlds))}, incremental NF1 "
                "(the default), median",
                f"{fig:.1f} ms wall clock, {fig_cpu:.1f} ms CPU time (mean {mean_i:.1f} ms wall)",
                f"`nf1_update: full` (the numpy wave at each update) {base:.1f} ms wall, "
                f"{base_cpu:.1f} ms CPU: {base / fig:.2f}x / {base_cpu / fig_cpu:.2f}x on the median "
                f"step, {mean_f / mean_i:.0f}x on the mean; one NF1 update {upd_i:.2f} vs {upd_f:.0f} ms "
                f"({upd_f / upd_i:.0f}x); same paths: {'yes' if same else 'NO'}",
                f"median step <= 20 ms: {met['wall']} on wall clock, {met['cpu']} on CPU time",
                ms=fig,
                cpu_ms=fig_cpu,
                baseline_ms=base,
                baseline_cpu_ms=base_cpu,
                mean_ms=mean_i,
                mean_baseline_ms=mean_f,
                update_ms=upd_i,
                update_baseline_ms=upd_f,
                p95_ms=float(np.percentile(s["incremental"], 95)),
                p95_baseline_ms=float(np.percentile(s["full"], 95)),
                same_paths=float(same),
            )
        ],
        "python benchmarks/bench_nf1.py" + args,
        load0,
    )


if __name__ == "__main__":
    main()
