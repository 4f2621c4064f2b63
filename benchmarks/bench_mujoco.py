"""The ideal loop against the MuJoCo plant on BARN: each controller's success, collisions, time
to the goal, least clearance and wall time per run on the kinematic robot and on the Jackal as a
differential drive on MuJoCo's physics (``--plant mujoco``; docs/plant.md), from the same run
of this script, on tuning worlds.

    python benchmarks/bench_mujoco.py [--controllers dwa,mppi] [--worlds IDS] [--every 8]
        [--out DIR] [--jobs 1]

The default worlds are every 8th of the BARN training file's tuning worlds (``sidestep.tune.
split.world_u(f"barn:barn_{id:03d}") >= 0.5``: 16 of 126); nothing is chosen on them here, and
no held-out world is run. Each plant is one ``sidestep bench barn`` run into ``--out``/PLANT
(resumable). The rows go to ``benchmarks/results/mujoco.json`` and the README's performance
table (``python benchmarks/table.py --write``). Wall times are this shared machine's: read
them as the ratio of the two plants in one run, not as figures of their own.
"""

from __future__ import annotations

import argparse
import os
import statistics
from pathlib import Path

from _results import record, row  # benchmarks/_results.py (the script's own folder)
from bench_plant import bench  # one `sidestep bench barn` run into a folder, its records


def tuning_worlds(every: int) -> list[int]:
    """Every ``every``-th tuning world of the shipped BARN file."""
    from importlib import resources

    from sidestep.tune.split import world_u
    from sidestep.world.barn import load_barn

    data = load_barn(str(resources.files("sidestep.data").joinpath("barn_train.npz")))
    ids = [int(w) for w in data.world_id if world_u(f"barn:barn_{int(w):03d}") >= 0.5]
    return ids[::every]


def summary(rs: list[dict]) -> dict[str, float]:
    n = len(rs)
    st = [r["status"] for r in rs]
    times = [r["time_to_goal"] for r in rs if r["status"] == "reached"]
    clear = [r["min_clearance"] for r in rs if r.get("min_clearance") is not None]
    wall = [r["wall_s"] for r in rs if r.get("wall_s") is not None]
    nan = float("nan")
    return {
        "runs": n,
        "success": st.count("reached") / n if n else nan,
        "collision": st.count("collided") / n if n else nan,
        "stuck": st.count("stuck") / n if n else nan,
        "time_median": statistics.median(times) if times else nan,
        "clearance_median": statistics.median(clear) if clear else nan,
        "clearance_least": min(clear) if clear else nan,
        "wall_median": statistics.median(wall) if wall else nan,
    }


def paired_time(ideal: list[dict], mj: list[dict]) -> tuple[float, float, float]:
    """The median, least and greatest ratio of MuJoCo's time to the goal over the ideal
    loop's, on the worlds both reached."""
    t0 = {r["scenario"]: r["time_to_goal"] for r in ideal if r["status"] == "reached"}
    ratios = [
        r["time_to_goal"] / t0[r["scenario"]]
        for r in mj
        if r["status"] == "reached" and r["scenario"] in t0
    ]
    if not ratios:
        return (float("nan"),) * 3
    return statistics.median(ratios), min(ratios), max(ratios)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", default="dwa,mppi")
    ap.add_argument("--worlds", default=None, help="world ids (default: every --every-th)")
    ap.add_argument("--every", type=int, default=8)
    ap.add_argument("--out", default="bench-results/mujoco")
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    worlds = a.worlds or ",".join(str(w) for w in tuning_worlds(a.every))
    load0 = os.getloadavg()
    out = Path(a.out)
    runs = {
        plant: bench(out / plant, a.controllers, worlds, a.jobs, extra)
        for plant, extra in {"ideal": [], "mujoco": ["--plant", "mujoco"]}.items()
    }
    n = len(worlds.split(","))
    print(f"BARN, {n} tuning worlds ({worlds}); load {os.getloadavg()[0]:.2f} on {os.cpu_count()}")
    head = f"{'controller':10s} {'plant':7s} {'success':>7s} {'collide':>7s} {'stuck':>6s}"
    print(head + f" {'T med s':>8s} {'clear med':>9s} {'least':>6s} {'wall med s':>10s}")
    rows, full = [], []
    for c in a.controllers.split(","):
        s = {p: summary([r for r in rs if r["controller"] == c]) for p, rs in runs.items()}
        ratio, lo, hi = paired_time(
            [r for r in runs["ideal"] if r["controller"] == c],
            [r for r in runs["mujoco"] if r["controller"] == c],
        )
        wall_ratio = s["mujoco"]["wall_median"] / s["ideal"]["wall_median"]
        for p, v in s.items():
            full.append({"controller": c, "plant": p, **v})
            print(
                f"{c:10s} {p:7s} {v['success']:7.2f} {v['collision']:7.2f} {v['stuck']:6.2f} "
                f"{v['time_median']:8.1f} {v['clearance_median']:9.3f} "
                f"{v['clearance_least']:6.3f} {v['wall_median']:10.2f}"
            )
        print(
            f"{c:10s} mujoco/ideal: time to goal ×{ratio:.3f} (paired; ×{lo:.2f}–×{hi:.2f} "
            f"by world), wall ×{wall_ratio:.2f}"
        )
        m, i = s["mujoco"], s["ideal"]
        rows.append(
            row(
                f"`{c}` on {n} BARN tuning worlds, the MuJoCo plant (docs/plant.md)",
                f"success {m['success']:.2f}, collision {m['collision']:.2f}, time to goal "
                f"{m['time_median']:.1f} s (×{ratio:.3f} paired), least clearance "
                f"{m['clearance_least']:.3f} m, wall {m['wall_median']:.2f} s a run",
                f"the ideal loop: success {i['success']:.2f}, collision {i['collision']:.2f}, "
                f"{i['time_median']:.1f} s, least clearance {i['clearance_least']:.3f} m, wall "
                f"{i['wall_median']:.2f} s a run",
                **{f"mujoco_{k}": v for k, v in m.items()},
                **{f"ideal_{k}": v for k, v in i.items()},
                time_ratio=ratio,
                time_ratio_least=lo,
                time_ratio_greatest=hi,
                wall_ratio=wall_ratio,
            )
        )
    cmd = (
        "python benchmarks/bench_mujoco.py"
        + (f" --controllers {a.controllers}" if a.controllers != "dwa,mppi" else "")
        + (f" --worlds {a.worlds}" if a.worlds else "")
        + (f" --every {a.every}" if a.every != 8 and not a.worlds else "")
    )
    record(
        "mujoco",
        rows,
        cmd,
        load0,
        note=f"worlds {worlds} (tuning: world_u >= 0.5); one run per world; wall times on this "
        "shared machine (compare the plants' ratio)",
        table=full,
    )


if __name__ == "__main__":
    main()
