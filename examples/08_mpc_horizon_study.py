"""Horizon study of the potential-field MPC: success and time to goal against N.

The paper (Mitjans 2014) shows that N = 6 escapes the traps of the potential field and leaves
"the same results with a smaller horizon" to future work. This script runs ``mpc`` with
N = 1 … 15 on the two trap scenarios, ``u_trap`` and ``forest`` (several seeds), with the
paper's terminal cost m = 0 and with a terminal cost w_N‖x_N − x_t‖², writes a Markdown table
(success rate, median time to goal, the smallest N that succeeds) and a plot.

    PYTHONPATH=src python examples/08_mpc_horizon_study.py                 # quick
    PYTHONPATH=src python examples/08_mpc_horizon_study.py --full          # N = 1…15, 20 seeds
    PYTHONPATH=src python examples/08_mpc_horizon_study.py --full --solver ddp   # the fast solver
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

import sidestep

SCENARIOS = ("pf_trap_wall", "pf_trap_symmetric", "u_trap", "forest")


def tasks(
    horizons: list[int],
    seeds: int,
    terminal_weights: list[float],
    scenarios: tuple[str, ...] = SCENARIOS,
    solver: str | None = None,
) -> list:
    """One bench task per (scenario, terminal weight, N, seed); the traps are deterministic
    (seed 0 only), the forest is drawn anew from every seed."""
    from sidestep.bench import Settings, plan

    out = []
    for name in scenarios:
        source = sidestep.load(name).source
        for w_n in terminal_weights:
            for n in horizons:
                params = {"horizon": n, "terminal_weight": w_n}
                if solver:
                    params["solver"] = solver
                settings = Settings(params={"mpc": params})
                out += plan([source], ["mpc"], settings, seeds if name == "forest" else 1).tasks
    return out


def study(
    horizons: list[int],
    seeds: int,
    terminal_weights: list[float],
    scenarios: tuple[str, ...] = SCENARIOS,
    out: Path | None = None,
    jobs: int | None = 1,
    solver: str | None = None,
) -> list[dict]:
    """One row per (scenario, terminal weight, N): success rate and median time to goal.

    The runs go through the bench runner: each is written to ``out/runs.jsonl`` as it ends,
    so that an interrupted study resumes where it stopped; ``jobs`` worker processes."""
    import tempfile

    from sidestep.bench import Plan, run

    plan = Plan(tasks(horizons, seeds, terminal_weights, scenarios, solver), [])
    with tempfile.TemporaryDirectory() as tmp:
        records = run(plan, out or tmp, jobs)
    rows = []
    for name in scenarios:
        for w_n in terminal_weights:
            for n in horizons:
                eps = [
                    r
                    for r in records
                    if r["scenario"] == name
                    and r["params"]["horizon"] == n
                    and r["params"]["terminal_weight"] == w_n
                ]
                times = [r["time_to_goal"] for r in eps if r["reached"]]
                rows.append(
                    {
                        "scenario": name,
                        "terminal_weight": w_n,
                        "N": n,
                        "success": float(np.mean([r["reached"] for r in eps])),
                        "time_to_goal": float(np.median(times)) if times else float("nan"),
                        "collided": int(sum(r["status"] == "collided" for r in eps)),
                        "errors": int(sum(r["status"] == "error" for r in eps)),
                        "runs": len(eps),
                    }
                )
    return rows


def smallest_n(rows: list[dict], threshold: float = 1.0) -> dict[tuple[str, float], int | None]:
    """The smallest N whose success rate reaches ``threshold``, per (scenario, terminal weight)."""
    out: dict[tuple[str, float], int | None] = {}
    for r in rows:
        key = (r["scenario"], r["terminal_weight"])
        out.setdefault(key, None)
        if out[key] is None and r["success"] >= threshold:
            out[key] = r["N"]
    return out


def table(rows: list[dict]) -> str:
    lines = [
        "| scenario | m | N | success | median time to goal (s) | collided | errors | runs |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        m = "0" if r["terminal_weight"] == 0 else f"{r['terminal_weight']:g}‖x_N − x_t‖²"
        t = "–" if np.isnan(r["time_to_goal"]) else f"{r['time_to_goal']:.2f}"
        lines.append(
            f"| {r['scenario']} | {m} | {r['N']} | {r['success']:.2f} | {t} | {r['collided']} "
            f"| {r['errors']} | {r['runs']} |"
        )
    lines += ["", "| scenario | m | smallest N that always succeeds |", "| --- | --- | --- |"]
    for (name, w_n), n in smallest_n(rows).items():
        m = "0" if w_n == 0 else f"{w_n:g}‖x_N − x_t‖²"
        lines.append(f"| {name} | {m} | {'none' if n is None else n} |")
    return "\n".join(lines)


def plot(rows: list[dict], path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sidestep.plot import save

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    keys = sorted({(r["scenario"], r["terminal_weight"]) for r in rows})
    for i, (name, w_n) in enumerate(keys):
        rs = [r for r in rows if (r["scenario"], r["terminal_weight"]) == (name, w_n)]
        ls = "-" if w_n == 0 else "--"
        label = f"{name}, m = {'0' if w_n == 0 else f'{w_n:g}‖x_N − x_t‖²'}"
        c = f"C{SCENARIOS.index(name) if name in SCENARIOS else i}"
        axes[0].plot(
            [r["N"] for r in rs], [r["success"] for r in rs], ls, marker="o", color=c, label=label
        )
        axes[1].plot([r["N"] for r in rs], [r["time_to_goal"] for r in rs], ls, marker="o", color=c)
    axes[0].set_ylabel("success rate")
    axes[1].set_ylabel("median time to goal (s)")
    for a in axes:
        a.set_xlabel("horizon N")
        a.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    return save(fig, path)


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="N = 1…15 and 20 forest seeds")
    ap.add_argument("--horizons", type=int, nargs="*", default=[1, 6])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--terminal-weights", type=float, nargs="*", default=[0.0, 5.0])
    ap.add_argument("--scenarios", nargs="*", default=list(SCENARIOS))
    ap.add_argument("--out", type=Path, default=Path("out/mpc_horizon_study"))
    ap.add_argument(
        "--jobs", "-j", type=int, default=None, help="worker processes (default: every core)"
    )
    ap.add_argument("--solver", default=None, help="the mpc's solver (default: its default)")
    a = ap.parse_args(argv)
    horizons, seeds = (list(range(1, 16)), 20) if a.full else (a.horizons, a.seeds)
    rows = study(horizons, seeds, a.terminal_weights, tuple(a.scenarios), a.out, a.jobs, a.solver)
    a.out.mkdir(parents=True, exist_ok=True)
    text = table(rows)
    (a.out / "table.md").write_text(text + "\n", encoding="utf-8")
    plot(rows, a.out / "study.png")
    print(text)
    return rows


if __name__ == "__main__":
    # SIDESTEP_QUICK: the test suite's short run (one horizon on one trap)
    quick = ["--horizons", "6", "--scenarios", "pf_trap_wall", "--terminal-weights", "0"]
    main(quick if os.environ.get("SIDESTEP_QUICK") and len(sys.argv) == 1 else None)
