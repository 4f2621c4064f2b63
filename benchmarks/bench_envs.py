"""Steps per second of ``sidestep/Navigate-v0`` at N = 32 worlds: :class:`NavigateVectorEnv`
(one batched step, one ray cast for every robot) beside :class:`gymnasium.vector.SyncVectorEnv`
over 32 single environments made by ``gymnasium.make`` (the baseline, same run, same seeds, the
same uniformly random actions, autoreset included). Target: a ratio ≥ 5.

The two are measured in alternating rounds (medians over the rounds), so that a busy machine
slows both alike; each round runs ``STEPS`` vector steps from a reset. Both run the same
episodes: the first observations of every round are checked equal.

    python benchmarks/bench_envs.py [--envs 32] [--steps 200] [--rounds 5] [--forest 0.15]

Rates on the wall clock and on the process's CPU time (a shared machine's waits are in the
first only). The figures go to ``benchmarks/results/envs.json`` (``_results.record``), the
README's performance table's row.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import gymnasium
from _results import record, row
from _timing import table

import sidestep.envs


def rate(
    env: gymnasium.vector.VectorEnv, actions: np.ndarray, seed: int
) -> tuple[float, float, np.ndarray]:
    """Robot-steps per second of ``env`` over ``actions`` (steps, N, 2) from ``reset(seed)``, of
    wall-clock and of CPU time, and the first observations."""
    obs, _ = env.reset(seed=seed)
    first = obs.copy()
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        env.step(a)
    n = actions.shape[0] * actions.shape[1]
    return n / (time.perf_counter() - t0), n / (time.process_time() - c0), first


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--envs", type=int, default=32)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--forest", type=float, default=0.15, help="forest density (discs per m²)")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    n = a.envs
    vector = sidestep.envs.NavigateVectorEnv(n, forest=a.forest)
    sync = gymnasium.vector.SyncVectorEnv(
        [lambda: gymnasium.make("sidestep/Navigate-v0", forest=a.forest) for _ in range(n)]
    )
    rng = np.random.default_rng(0)
    rv, rs, cv, cs = [], [], [], []
    for k in range(a.rounds):
        actions = rng.uniform(-1, 1, (a.steps, n, 2)).astype(np.float32)
        v, vc, fv = rate(vector, actions, seed=1000 * k)
        s, sc, fs = rate(sync, actions, seed=1000 * k)
        if not np.array_equal(fv, fs):
            raise SystemExit("the two environments started different episodes")
        rv.append(v)
        rs.append(s)
        cv.append(vc)
        cs.append(sc)
    v, s = float(np.median(rv)), float(np.median(rs))
    vc, sc = float(np.median(cv)), float(np.median(cs))
    print(
        f"sidestep/Navigate-v0, forest {a.forest:g} discs/m², {n} worlds, {a.steps} steps x "
        f"{a.rounds} rounds, random actions, autoreset (medians)"
    )
    print(
        table(
            [("SyncVectorEnv (baseline)", s, 1.0), ("NavigateVectorEnv", v, v / s)],
            ("environment", "robot-steps/s", "ratio"),
        )
    )
    print(f"ratio {v / s:.2f} (target >= 5); of CPU time {vc:,.0f} vs {sc:,.0f}: {vc / sc:.2f}")
    met = {k: "met" if r >= 5 else "NOT met" for k, r in (("wall", v / s), ("cpu", vc / sc))}
    args = "".join(
        f" --{k} {getattr(a, k):g}"
        for k, d in (("envs", 32), ("steps", 200), ("rounds", 5), ("forest", 0.15))
        if getattr(a, k) != d
    )
    record(
        "envs",
        [
            row(
                f"`NavigateVectorEnv`, {n} worlds (forest {a.forest:g}), random actions, autoreset",
                f"{v:,.0f} robot-steps/s wall clock, {vc:,.0f} of CPU time",
                f"`SyncVectorEnv` over {n} `gymnasium.make` environments {s:,.0f} wall, {sc:,.0f} CPU: "
                f"{v / s:.1f}x / {vc / sc:.1f}x",
                f">= 5x: {met['wall']} on wall clock, {met['cpu']} on CPU time",
                steps_per_s=v,
                cpu_steps_per_s=vc,
                sync_steps_per_s=s,
                sync_cpu_steps_per_s=sc,
                ratio=v / s,
                ratio_cpu=vc / sc,
            )
        ],
        "python benchmarks/bench_envs.py" + args,
        load0,
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
