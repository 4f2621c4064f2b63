"""The same episodes timed on this checkout and on an earlier revision, in one run.

A layout change must not slow anything: each (controller, scenario) episode below runs in a
child process that imports sidestep from this checkout (``new``) or from a ``git worktree`` of
``--base`` (``old``), the two alternating round by round so that the machine's load falls on
both alike. Each child warms up once (imports, compiled kernels), then times ``--reps``
episodes; the figure is the median over every round's episodes, and the ratio new/old of the
medians. Only public API that both revisions have is used (``sidestep.load(name).run``), and
the scenarios and controllers are those both revisions know. The episodes' outcomes are
compared too: the same status and steps on both sides.

    python benchmarks/bench_revisions.py --base fbb5ef5          # the layout's parent
    python benchmarks/bench_revisions.py --base fbb5ef5 --rounds 5 --reps 3

Target: no ratio above 1.05. Writes ``results/revisions.json`` (``--only`` runs write nothing).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _results import record, row

CASES = [  # (controller, scenario, extra parameters)
    ("potential_field", "crossing", {}),
    ("dwa", "corridor", {}),
    ("global_dwa", "corridor", {}),
    ("vfh_plus", "forest", {}),
    ("bubble_band", "crossing", {}),
    ("bug2", "u_trap", {}),
    ("mppi", "forest", {"samples": 500}),
    ("mpc", "crossing", {"horizon": 5}),
]

CHILD = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import sidestep
controller, scenario, params, reps = sys.argv[2], sys.argv[3], json.loads(sys.argv[4]), int(sys.argv[5])
sc = sidestep.load(scenario)
def once():
    t0 = time.perf_counter()
    eps = sc.run(controller=controller, params=params, seed=0)
    return time.perf_counter() - t0, [(e.status, len(e.t)) for e in eps]
once()
out = [once() for _ in range(reps)]
print(json.dumps({"times": [t for t, _ in out], "outcome": out[0][1]}))
"""


def _child(src: Path, case: tuple, reps: int) -> dict:
    controller, scenario, params = case
    env = dict(os.environ, SIDESTEP_JIT="0", PYTHONWARNINGS="ignore")
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            CHILD,
            str(src),
            controller,
            scenario,
            json.dumps(params),
            str(reps),
        ],
        capture_output=True,
        text=True,
        env=env,
        check=False,
    )
    if proc.returncode != 0:
        raise SystemExit(f"{controller} on {scenario} ({src}): {proc.stderr.strip()[-400:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--base", default="fbb5ef5", help="the earlier revision (default: %(default)s)")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--only", default="", help="comma-separated controllers to time")
    args = ap.parse_args()
    cases = [c for c in CASES if not args.only or c[0] in args.only.split(",")]
    load_start = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        old = Path(tmp) / "old"
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(old), args.base],
            check=True,
        )
        try:
            rows = []
            for case in cases:
                times: dict[str, list[float]] = {"old": [], "new": []}
                outcome: dict[str, list] = {}
                for r in range(args.rounds):
                    order = [("old", old / "src"), ("new", ROOT / "src")]
                    for side, src in order if r % 2 == 0 else order[::-1]:
                        res = _child(src, case, args.reps)
                        times[side] += res["times"]
                        outcome[side] = res["outcome"]
                m_old, m_new = float(np.median(times["old"])), float(np.median(times["new"]))
                rows.append(
                    {
                        "controller": case[0],
                        "scenario": case[1],
                        "old_s": round(m_old, 4),
                        "new_s": round(m_new, 4),
                        "ratio": round(m_new / m_old, 3),
                        "same_outcome": outcome["old"] == outcome["new"],
                    }
                )
                r_ = rows[-1]
                print(
                    f"{r_['controller']:16s} {r_['scenario']:10s} old {m_old * 1e3:8.1f} ms  "
                    f"new {m_new * 1e3:8.1f} ms  ratio {r_['ratio']:.3f}  "
                    f"same outcome: {r_['same_outcome']}",
                    flush=True,
                )
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(old)], check=False
            )
    worst = max(rows, key=lambda r: r["ratio"])
    alike = all(r["same_outcome"] for r in rows)
    print(
        f"largest ratio new/old: {worst['ratio']:.3f} (target <= 1.05); base {args.base}, "
        f"{args.rounds} rounds x {args.reps} episodes, medians"
    )
    command = (
        f"python benchmarks/bench_revisions.py --base {args.base} --rounds {args.rounds} "
        f"--reps {args.reps}"
    )
    if args.only:
        return
    record(
        "revisions",
        [
            row(
                f"the layers against {args.base}: {len(rows)} controllers' episodes",
                f"slowest {worst['ratio']:.3f}x ({worst['controller']})",
                f"{args.base} in the same run",
                "<= 1.05x, the same outcomes" + ("" if alike else " (outcomes differ)"),
                largest_ratio=worst["ratio"],
            )
        ],
        command,
        load_start,
        note="medians over alternating rounds; a ratio is new/old",
        base=args.base,
        episodes=rows,
    )


if __name__ == "__main__":
    main()
