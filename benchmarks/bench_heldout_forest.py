"""Every controller on the built-in ``forest`` scenario, on the seeds the defaults were chosen on
and on seeds that no default was chosen on.

The defaults of ``dwa``, ``global_dwa``, ``cvm`` and ``mppi`` were set while watching forest seeds
0–19 (the seeds the tests and the README's forest claims use), so their rates there are
in-sample. Seeds 1000 and up were never used to choose anything: their rates are held out. Both
sets run with the same command, the same scenario file and default parameters, one run per
(controller, seed), through the benchmark machinery (``sidestep.bench``: resumable records in
``OUT/runs.jsonl``; the same command again only reads them). Equivalent commands:

    sidestep bench src/sidestep/scenarios/forest.yaml -c all --seeds 20 --jobs 1
    sidestep bench src/sidestep/scenarios/forest.yaml -c all --seeds 100 --seed-start 1000 --jobs 1

As in every benchmark, ``bubble_band`` gets an empty prior map (it builds its band from the scan).

    PYTHONPATH=src python benchmarks/bench_heldout_forest.py [--heldout 1000:1100] [--jobs 1]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from sidestep.bench import parse_controllers, plan, run
from sidestep.scenarios import load

# controllers whose defaults (or design choices) were chosen on forest seeds 0–19
TUNED_ON_INSAMPLE = ("dwa", "global_dwa", "cvm", "mppi")
STATUSES = ("reached", "collided", "stuck", "unreachable", "timeout", "error")


def seed_range(text: str) -> range:
    a, b = (int(x) for x in text.split(":"))
    if not 0 <= a < b:
        raise SystemExit(f"bad seed range {text!r}: expected START:STOP with START < STOP")
    return range(a, b)


def tasks_for(path: str, controllers: list[str], seeds: range) -> list:
    p = plan([path], controllers, seeds=len(seeds))
    return [dataclasses.replace(t, seed=t.seed + seeds.start) for t in p.tasks], p


def rates(records: list[dict], controller: str) -> dict[str, float]:
    rs = [r for r in records if r["controller"] == controller]
    n = len(rs)
    return {s: sum(r["status"] == s for r in rs) / n for s in STATUSES} | {"runs": n}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument(
        "--insample", default="0:20", help="seeds START:STOP the defaults were chosen on"
    )
    ap.add_argument("--heldout", default="1000:1100", help="seeds START:STOP never used to choose")
    ap.add_argument("-c", "--controllers", default="all")
    ap.add_argument("--out", default="results/heldout_forest", help="records folder")
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    ins, held = seed_range(a.insample), seed_range(a.heldout)
    if set(ins) & set(held):
        raise SystemExit("the in-sample and held-out seeds overlap")
    controllers = parse_controllers(a.controllers)
    path = load("forest").source
    t_in, p = tasks_for(path, controllers, ins)
    t_out, _ = tasks_for(path, controllers, held)
    # seed by seed, every controller on each, so that an interrupted sweep has a full table
    # for the seeds it finished (rerun with a shorter --heldout, or resume)
    p.tasks = sorted(t_in, key=lambda t: t.seed) + sorted(t_out, key=lambda t: t.seed)
    records = run(p, a.out, a.jobs, progress=False)
    rec_in = [r for r in records if r["seed"] in ins]
    rec_out = [r for r in records if r["seed"] in held]

    print(
        f"forest ({Path(path).name}), default parameters, one run per seed; "
        f"in-sample seeds {ins.start}–{ins.stop - 1}, held-out seeds {held.start}–{held.stop - 1}"
    )
    print(f"* defaults chosen on the in-sample seeds: {', '.join(TUNED_ON_INSAMPLE)}")
    print()
    head = [
        "controller",
        f"in-sample success (n={len(ins)})",
        "collision",
        "stuck",
        "unreachable",
        f"held-out success (n={len(held)})",
        "collision",
        "stuck",
        "unreachable",
    ]
    print("| " + " | ".join(head) + " |")
    print("| --- |" + " ---: |" * (len(head) - 1))
    for c in controllers:
        i, o = rates(rec_in, c), rates(rec_out, c)
        name = f"`{c}`" + (" *" if c in TUNED_ON_INSAMPLE else "")
        cells = [
            i["reached"],
            i["collided"],
            i["stuck"],
            i["unreachable"],
            o["reached"],
            o["collided"],
            o["stuck"],
            o["unreachable"],
        ]
        print(f"| {name} | " + " | ".join(f"{x:.2f}" for x in cells) + " |")
    # the rest (timeout, error) is listed run by run
    odd = [r for r in records if r["status"] in ("timeout", "error")]
    for r in odd:
        print(f"note: {r['controller']} seed {r['seed']}: {r['status']}: {r['reason']}")


if __name__ == "__main__":
    main()
