"""Every controller in the ideal loop against the real plant it is meant to hold up under, on
BARN (issue 27, part 3): the loss of success from the ideal loop to the named condition, per
part of the worlds, and the verdict on the targets.

    python benchmarks/bench_real.py [--out DIR] [--jobs 1] [--data FILE] [--no-run] [--write-docs]
                                    [--only CONDITION[;CONDITION]]

The condition is the preset ``jackal_late`` (src/sidestep/sim/presets/jackal_late.yaml): the
``jackal`` preset's actuators (τ = 50 ms, 20 m/s², 25 rad/s²), pose noise (2 cm, 1°) and pose
delay (25 ms), jitter and 40 Hz sweeping lidar, with one control period of command latency
(0.1 s) and compute not charged — charged compute on a shared machine measures the machine's
load, not the method. The shipped ``jackal`` preset (10 ms latency, compute charged) is run as
it is for ``dwa`` and ``mppi``, and so is ``jackal_late`` with their latency compensation off
(what the prediction buys); ``dwa`` also under ``jackal_late`` with a lidar without range
noise (what the noise costs it). The plant's actuators at the bench robot's own limits (2 m/s²,
4 rad/s², robot/dynamics.py's ``max_accel``, ``max_angular_accel``; the issue's measurement)
instead of the Jackal's 20 m/s², 25 rad/s²: ``dwa`` and ``mppi``, and ``mppi`` with its
acceleration limits off (``respect_accel: false``, the limit-blind sampling of before), and the
same off under ``jackal_late`` itself (whose 20 m/s², 25 rad/s² mppi holds by default).

Every controller runs with its defaults (the MPC with ``solver: ddp``, as
benchmarks/bench_barn_outcomes.py) in the ideal loop on 40 worlds (``W40``): 20 tuning worlds
(``sidestep.tune.split.world_u(f"barn:barn_{id:03d}") >= 0.5``, every sixth) and 20 reporting
worlds (u < 0.5, every sixth; nothing is chosen on them); under the plant on 20 of them
(``W20``, 10 of each part: the plant's runs cost several times the ideal loop's CPU), ``dwa``
and ``mppi`` on the 40. One run per world and condition, each compared with the ideal run on
the same world; each condition is ``sidestep bench barn`` runs into ``--out``/NAME
(resumable). ``--data`` runs the same comparison on other BARN worlds (a
file of the same form; its worlds are split by the same rule).

Targets (issue 27): the best controller (the highest ideal-loop success on the tuning worlds of
``W40``, ties broken by fewer collisions, then the mean BARN score with k = 4)
loses at most 0.02 success and has no collision under the condition; ``dwa`` loses at most
0.05. The rows go to ``benchmarks/results/real.json`` and the README's performance table
(``python benchmarks/table.py --write``); ``--write-docs`` puts every controller's row in
docs/plant.md (tests/test_perf_table.py checks it).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

CONDITION = "jackal_late"
TARGETS = {"best": 0.02, "dwa": 0.05}
W20 = "1,2,27,34,52,73,74,94,106,130,131,152,163,188,189,214,221,241,250,267"
W40 = (
    "1,2,13,19,27,34,43,46,52,63,73,74,82,94,97,106,113,119,130,131,141,152,153,163,173,175,"
    "188,189,199,207,214,221,229,236,241,250,255,267,269,280"
)
OFF = ["--set", "dwa.latency_compensation=false", "--set", "mppi.latency_compensation=false"]
# the bench robot's own acceleration limits (robot/dynamics.py), enforced by the plant
OWN = ["--set", "plant.max_accel=2", "--set", "plant.max_angular_accel=4"]
BLIND = ["--set", "mppi.respect_accel=false"]  # mppi's samples not rate-limited
# condition -> its plant options and the (controllers, worlds) it runs
CONDITIONS: dict[str, tuple[list[str], list[tuple[str, str]]]] = {
    "ideal": ([], [("all", W40)]),
    CONDITION: (["--plant", CONDITION], [("dwa,mppi", W40), ("all", W20)]),
    f"{CONDITION}, no compensation": (["--plant", CONDITION, *OFF], [("dwa,mppi", W40)]),
    "jackal (as shipped)": (["--plant", "jackal"], [("dwa,mppi", W20)]),
    # what costs dwa most: the lidar's range noise (σ 15 mm), not the latency
    f"{CONDITION}, no range noise": (
        ["--plant", CONDITION, "--set", "plant.scan_noise=0"],
        [("dwa", W20)],
    ),
    # issue 27's measurement: the plant holds the robot's own limits; mppi with and without them
    f"{CONDITION}, own limits": (["--plant", CONDITION, *OWN], [("dwa,mppi", W20)]),
    f"{CONDITION}, own limits, limit-blind": (
        ["--plant", CONDITION, *OWN, *BLIND],
        [("mppi", W20)],
    ),
    f"{CONDITION}, limit-blind": (["--plant", CONDITION, *BLIND], [("mppi", W20)]),
}
FOLDERS = {
    "ideal": "ideal",
    CONDITION: CONDITION,
    f"{CONDITION}, no compensation": f"{CONDITION}_off",
    "jackal (as shipped)": "jackal",
    f"{CONDITION}, no range noise": f"{CONDITION}_exact_ranges",
    f"{CONDITION}, own limits": f"{CONDITION}_own_limits",
    f"{CONDITION}, own limits, limit-blind": f"{CONDITION}_own_limits_blind",
    f"{CONDITION}, limit-blind": f"{CONDITION}_blind",
}


def bench(
    out: Path, runs: list[tuple[str, str]], extra: list[str], a: argparse.Namespace, go: bool
) -> list:
    for controllers, worlds in runs if go else ():
        cmd = [sys.executable, "-m", "sidestep", "bench", "barn", "-c", controllers]
        cmd += ["--worlds", worlds, "-j", str(a.jobs), "--no-plots", "-q", "--out", str(out)]
        if controllers == "all" or "mpc" in controllers.split(","):
            cmd += ["--set", "mpc.solver=ddp"]
        cmd += extra + (["--data", a.data] if a.data else [])
        subprocess.run(cmd, check=True)
    from sidestep.bench import read_records

    if not (out / "runs.jsonl").exists():
        return []
    # one record per controller, world, seed and agent: the latest, so that a folder resumed after
    # a change of a controller's parameters (a new run id) counts the runs of the new ones only
    key = ("controller", "scenario", "seed", "agent_index")
    return list({tuple(r.get(k) for k in key): r for r in read_records(out)}.values())


def summary(rs: list[dict]) -> dict[str, float]:
    n = len(rs)
    st = [r["status"] for r in rs]
    reached = [r for r in rs if r["status"] == "reached"]
    clear = [r["min_clearance"] for r in reached if r.get("min_clearance") is not None]
    times = [r["time_to_goal"] for r in reached]
    frac = (lambda k: st.count(k) / n) if n else (lambda k: float("nan"))
    return {
        "runs": n,
        "success": frac("reached"),
        "collision": frac("collided"),
        "stuck": frac("stuck"),
        "min_clearance": float(np.min(clear)) if clear else float("nan"),
        "mean_time": float(np.mean(times)) if times else float("nan"),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="bench-results/real")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--data", default=None, help="BARN .npz file (default: the shipped one)")
    ap.add_argument(
        "--no-run", action="store_true", help="read the folders as they are (a run under way)"
    )
    ap.add_argument("--write-docs", action="store_true", help="also write docs/plant.md's table")
    ap.add_argument(
        "--only",
        default=None,
        help="run only these conditions (names separated by ';'); the others' folders are read "
        "as they are",
    )
    a = ap.parse_args()
    only = None if a.only is None else {c.strip() for c in a.only.split(";")}
    unknown = (only or set()) - set(CONDITIONS)
    if unknown:
        ap.error(f"--only: no condition {', '.join(sorted(unknown))} ({'; '.join(CONDITIONS)})")
    load0 = os.getloadavg()
    out = Path(a.out)
    records = {
        name: bench(
            out / FOLDERS[name], runs, extra, a, not a.no_run and (only is None or name in only)
        )
        for name, (extra, runs) in CONDITIONS.items()
    }
    from bench_barn_outcomes import parts  # the tuner's split of the worlds

    world_ids = sorted({r["world_id"] for rs in records.values() for r in rs})
    split = {k: v for k, v in parts(world_ids).items() if k != "all"}
    controllers = list(dict.fromkeys(r["controller"] for r in records["ideal"]))
    full: list[dict] = []
    for c in controllers:
        ideal = {r["world_id"]: r for r in records["ideal"] if r["controller"] == c}
        for part, worlds in split.items():
            for name, rs in records.items():
                mine = [r for r in rs if r["controller"] == c and r["world_id"] in worlds]
                mine = [r for r in mine if r["world_id"] in ideal]  # paired with the ideal runs
                if not mine or name == "ideal":
                    continue
                s, b = summary(mine), summary([ideal[r["world_id"]] for r in mine])
                full.append(
                    {"controller": c, "part": part, "condition": name, **s}
                    | {"ideal_success": b["success"], "ideal_collision": b["collision"]}
                    | {"loss": b["success"] - s["success"]}
                )

    def at(c: str, part: str, name: str) -> dict:
        return next(
            r for r in full if (r["controller"], r["part"], r["condition"]) == (c, part, name)
        )

    w40 = {int(w) for w in W40.split(",")} & split["tuning"]

    def ideal_on_tuning(c: str) -> tuple[float, float, float]:
        rs = [r for r in records["ideal"] if r["controller"] == c and r["world_id"] in w40]
        s = summary(rs)
        score = float(np.mean([r.get("score_k4") or 0.0 for r in rs])) if rs else 0.0
        return s["success"], -s["collision"], score  # ties: the BARN score (k = 4)

    best = max(controllers, key=ideal_on_tuning)
    print(
        f"BARN ({a.data or 'shipped training worlds'}); load {os.getloadavg()[0]:.2f} on "
        f"{os.cpu_count()} cores; best in the ideal loop on the tuning worlds: {best}"
    )
    print(
        f"{'controller':16s} {'part':9s} {'condition':30s} {'runs':>4s} {'success':>7s} "
        f"{'collide':>7s} {'stuck':>6s} {'loss':>6s} {'clear cm':>8s}"
    )
    for r in full:
        print(
            f"{r['controller']:16s} {r['part']:9s} {r['condition']:30s} {r['runs']:4d} "
            f"{r['success']:7.3f} {r['collision']:7.3f} {r['stuck']:6.3f} {r['loss']:6.3f} "
            f"{r['min_clearance'] * 100:8.1f}"
        )
    rows = []
    for who, c in (("best", best), ("dwa", "dwa")):
        for part in split:
            s = at(c, part, CONDITION)
            met = s["loss"] <= TARGETS[who] + 1e-12 and (who != "best" or s["collision"] == 0)
            rows.append(
                row(
                    f"`{c}` on {s['runs']} BARN {part} worlds, ideal loop against the real plant "
                    f"`{CONDITION}` (docs/plant.md)",
                    f"success {s['success']:.3f} (loss {s['loss']:.3f}), collision "
                    f"{s['collision']:.3f}, stuck {s['stuck']:.3f}",
                    f"the ideal loop: success {s['ideal_success']:.3f}, collision "
                    f"{s['ideal_collision']:.3f}",
                    f"loss <= {TARGETS[who]}"
                    + (", no collision" if who == "best" else "")
                    + f": {'met' if met else 'NOT met'}",
                    **{k: v for k, v in s.items() if isinstance(v, float)},
                )
            )
    cmd = "python benchmarks/bench_real.py" + (f" --data {a.data}" if a.data else "")
    record(
        "real",
        rows,
        cmd,
        load0,
        note="tuning/reporting worlds: sidestep.tune.split's u(w) >= 0.5 / < 0.5 (nothing chosen "
        f"on the reporting ones); one run per world; the best controller is {best}, the highest "
        "ideal-loop success on the tuning worlds; every controller's rows: docs/plant.md",
        table=full,
        best=best,
    )
    if a.write_docs:
        write_docs(full, cmd, best)


BEGIN, END = "<!-- plant-real:begin -->", "<!-- plant-real:end -->"
DOCS = Path(__file__).resolve().parents[1] / "docs" / "plant.md"


def render_docs(full: list[dict], command: str, best: str) -> str:
    """docs/plant.md's table: every controller, part and condition (from the results file)."""
    lines = [
        f"Written by `{command}` (`benchmarks/results/real.json`); the best controller (the "
        f"highest ideal-loop success on the tuning worlds): `{best}`.",
        "",
        "| controller | worlds | condition | runs | ideal success | success | loss | "
        "ideal collision | collision | stuck | least clearance (cm) |",
        "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in full:
        clear = r["min_clearance"]
        lines.append(
            f"| `{r['controller']}` | {r['part']} | {r['condition']} | {r['runs']} | "
            f"{r['ideal_success']:.3f} | {r['success']:.3f} | {r['loss']:.3f} | "
            f"{r['ideal_collision']:.3f} | {r['collision']:.3f} | {r['stuck']:.3f} | "
            + (f"{clear * 100:.1f} |" if np.isfinite(clear) else "– |")
        )
    return "\n".join(lines) + "\n"


def docs_section(text: str) -> str:
    i, j = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[i:j].strip("\n") + "\n"


def write_docs(full: list[dict], command: str, best: str, docs: Path = DOCS) -> None:
    text = docs.read_text(encoding="utf-8")
    i, j = text.index(BEGIN) + len(BEGIN), text.index(END)
    docs.write_text(text[:i] + "\n" + render_docs(full, command, best) + text[j:], encoding="utf-8")


if __name__ == "__main__":
    main()
