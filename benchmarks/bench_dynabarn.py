"""Outcomes on the 30 DynaBARN training worlds beside the omniscient oracle, split into the
worlds defaults were chosen on and the worlds they are reported on (issue 26: success >= 0.95,
>= 0.90 on the hard level, collisions <= 0.03 — or within 0.03 of the oracle's success — and a
mean score at least 0.8 of the oracle's).

    python benchmarks/bench_dynabarn.py [--controllers mppi,mppi@gt,dwa] [--out DIR]
        [--jobs N] [--from DIR]

Runs ``sidestep bench dynabarn --oracle`` (default parameters, the challenge robot, the lidar
only) into ``--out`` (resumable: a rerun runs only what is missing); ``mppi@gt`` is ``mppi``
with ``perception=ground_truth``, and so is any ``NAME@gt`` (the simulator's own states of the moving cylinders: what
planning loses without what tracking loses). Every controller is scored on three sets of
worlds, and on each level within them:

- **tuning**: the worlds whose ``sidestep.tune.split.world_u("dynabarn:<index>")`` is at least
  0.5 (19 of the 30: easy 4–18 but 12, medium 22, 28–34, hard 40, 42, 46, 50–54, 58) — the
  worlds that ``mppi``'s moving-obstacle defaults were chosen on;
- **reporting**: the other 11 (easy 0, 2, 12; medium 20, 24, 26, 36, 38; hard 44, 48, 56),
  not used to choose anything;
- **all**: the 30.

Per set: success, collision, mean score (k = 2: OT / clip(T, 2 OT, 8 OT), 0 for a failure), the
oracle's success and mean score on the same worlds (its arrival time as T), and the score as a
fraction of the oracle's. The rows go to ``benchmarks/results/dynabarn.json`` and the README's
performance table (``python benchmarks/table.py --write``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

DEFAULT = "mppi,mppi@gt,dwa"


def settings(controller: str) -> list[str]:
    """The ``--set`` options of a controller's label: ``NAME@gt`` is NAME with
    ``perception=ground_truth``."""
    return [f"{controller}.perception=ground_truth"] if controller.endswith("@gt") else []


LEVELS = ("easy", "medium", "hard")
OT = 10.0  # the optimal time of the DynaBARN score (s): the straight 20 m at 2 m/s


def parts(world_ids: list[int]) -> dict[str, set[int]]:
    """The tuning and reporting worlds of ``world_ids`` (DynaBARN indexes) by the fixed rule."""
    from sidestep.tune.split import world_u

    tuning = {w for w in world_ids if world_u(f"dynabarn:{w}") >= 0.5}
    return {"tuning": tuning, "reporting": set(world_ids) - tuning, "all": set(world_ids)}


def score(t: float | None, k: float = 2.0) -> float:
    """The BARN score of an arrival after ``t`` s (None: none)."""
    return 0.0 if t is None else OT / float(np.clip(t, k * OT, 8 * OT))


def oracle_answers(out: Path) -> dict[int, dict]:
    """The oracle's answer per world index, from ``OUT/oracle.jsonl``."""
    answers = {}
    for line in (out / "oracle.jsonl").read_text(encoding="utf-8").splitlines():
        if line.strip():
            a = json.loads(line)["answer"]
            answers[int(a["world_id"])] = a
    return answers


def summary(records: list[dict], worlds: set[int], oracle: dict[int, dict]) -> dict[str, float]:
    rs = [r for r in records if r.get("world_id") in worlds]
    n = len(rs)
    status = [r["status"] for r in rs]
    times = [r["time_to_goal"] for r in rs if r["status"] == "reached"]
    orc = [oracle[w] for w in worlds if w in oracle]
    o_score = float(np.mean([score(a.get("arrival_time") if a["solvable"] else None) for a in orc]))
    mean_score = float(np.mean([r["score_k2"] or 0.0 for r in rs])) if n else float("nan")
    return {
        "runs": n,
        "success": status.count("reached") / n if n else float("nan"),
        "collision": status.count("collided") / n if n else float("nan"),
        "timeout": status.count("timeout") / n if n else float("nan"),
        "score_k2": mean_score,
        "mean_time": float(np.mean(times)) if times else float("nan"),
        "oracle_success": float(np.mean([a["solvable"] for a in orc])) if orc else float("nan"),
        "oracle_score_k2": o_score,
        "score_of_oracle": mean_score / o_score if o_score > 0 else float("nan"),
    }


def met(s: dict[str, float], hard: dict[str, float]) -> bool:
    """The issue's target on one set of worlds (``hard``: its hard level)."""
    near = s["success"] >= s["oracle_success"] - 0.03
    return (
        (s["success"] >= 0.95 or near)
        and (hard["success"] >= 0.90 or hard["success"] >= hard["oracle_success"] - 0.03)
        and s["collision"] <= 0.03
        and s["score_of_oracle"] >= 0.8
    )


def describe(s: dict[str, float]) -> str:
    return (
        f"success {s['success']:.2f}, collision {s['collision']:.2f}, timeout {s['timeout']:.2f}; "
        f"score k=2 {s['score_k2']:.3f} = {s['score_of_oracle']:.2f} of the oracle's "
        f"{s['oracle_score_k2']:.3f} (oracle solves {s['oracle_success']:.2f}); "
        f"mean time {s['mean_time']:.2f} s; {s['runs']} worlds"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controllers", default=DEFAULT, help="the first is judged, the rest compared")
    ap.add_argument("--out", default="bench-results/dynabarn", help="the bench's records")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--from", dest="src", default=None, help="read DIR instead of running")
    ap.add_argument("--note", default="", help="appended to the results file's note")
    a = ap.parse_args()
    load0 = os.getloadavg()
    controllers = [c for c in a.controllers.split(",") if c]
    src = Path(a.src or a.out)
    if a.src is None:
        cmd = [sys.executable, "-m", "sidestep", "bench", "dynabarn", "--oracle"]
        cmd += ["-c", ",".join(controllers), "--jobs", str(a.jobs), "--no-plots", "-q"]
        for s in (s for c in controllers for s in settings(c)):
            cmd += ["--set", s]
        subprocess.run(cmd + ["-o", str(src)], check=True)
    from sidestep.bench import read_records

    records = list({r["id"]: r for r in read_records(src)}.values())
    oracle = oracle_answers(src)
    split = parts(sorted(oracle))
    print(f"DynaBARN outcomes from {src}; load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(
        f"{'controller':10s} {'part':10s} {'level':6s} {'worlds':>6s} {'success':>7s} "
        f"{'collide':>7s} {'k=2':>6s} {'oracle':>6s} {'of it':>6s} {'time s':>6s}"
    )
    table: dict[tuple[str, str, str], dict[str, float]] = {}
    for c in controllers:
        rs = [r for r in records if r["controller"] == c]
        for part, worlds in split.items():
            for level in ("all", *LEVELS):
                ws = {w for w in worlds if level == "all" or oracle[w]["level"] == level}
                s = summary(rs, ws, oracle)
                table[c, part, level] = s
                print(
                    f"{c:10s} {part:10s} {level:6s} {s['runs']:6d} {s['success']:7.2f} "
                    f"{s['collision']:7.2f} {s['score_k2']:6.3f} {s['oracle_score_k2']:6.3f} "
                    f"{s['score_of_oracle']:6.2f} {s['mean_time']:6.2f}"
                )
    first = controllers[0]
    rows = []
    what = {
        "tuning": "the 19 worlds its moving-obstacle defaults were chosen on",
        "reporting": "the 11 held-out worlds (nothing chosen on them)",
        "all": "all 30 training worlds",
    }
    for part in split:
        s, hard = table[first, part, "all"], table[first, part, "hard"]
        levels = ", ".join(f"{lv} {table[first, part, lv]['success']:.2f}" for lv in LEVELS)
        base = "; ".join(
            f"`{c}` success {table[c, part, 'all']['success']:.2f} (hard "
            f"{table[c, part, 'hard']['success']:.2f}), collision "
            f"{table[c, part, 'all']['collision']:.2f}, score {table[c, part, 'all']['score_of_oracle']:.2f} "
            "of the oracle's"
            for c in controllers[1:]
        )
        rows.append(
            row(
                f"`{first}` on DynaBARN, {what[part]} (defaults, lidar only)",
                f"{describe(s)}; success by level: {levels}",
                base,
                "success >= 0.95 (hard >= 0.90) or within 0.03 of the oracle's, collision "
                f"<= 0.03, score >= 0.8 of the oracle's: {'met' if met(s, hard) else 'NOT met'}",
                **{k: float(v) for k, v in s.items()},
            )
        )
    full = [{"controller": c, "part": p, "level": lv, **s} for (c, p, lv), s in table.items()]
    cmd = "python benchmarks/bench_dynabarn.py" + (
        f" --controllers {a.controllers}" if a.controllers != DEFAULT else ""
    )
    record(
        "dynabarn",
        rows,
        cmd,
        load0,
        note="tuning/reporting worlds: sidestep.tune.split.world_u('dynabarn:<index>') >= 0.5 / "
        "< 0.5; one run per world; NAME@gt: NAME with perception=ground_truth"
        + (f"; {a.note}" if a.note else ""),
        table=full,
    )


if __name__ == "__main__":
    main()
