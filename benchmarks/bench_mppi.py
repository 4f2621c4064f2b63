"""MPPI step time at Navigation2's documented configuration (K = 2000 samples, T = 56 steps of
0.05 s), beside a baseline that rolls out and scores the samples one by one in a Python loop
(same arithmetic, no vectorisation over samples). Target: median ≤ 15 ms per step on one core.
The step scores the rollouts by one gather from the per-cell cost fields (see mppi.py).

    PYTHONPATH=src python benchmarks/bench_mppi.py [--steps 40]
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
if hasattr(os, "sched_setaffinity"):  # one core
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import numpy as np
from _results import record, row

import sidestep
from sidestep.controllers.base import Observation
from sidestep.sim.metrics import format_table


def looped_scores(c, pose: np.ndarray, u: np.ndarray, eps: np.ndarray) -> np.ndarray:
    """The baseline: one sample at a time."""
    out = np.empty(len(u))
    for k in range(len(u)):
        traj = c.rollout(pose, u[k : k + 1])
        out[k] = c.scores(traj, u[k : k + 1], eps[k : k + 1])[0][0]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=40)
    a = ap.parse_args()
    load0 = os.getloadavg()
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mppi", params={"samples": 2000, "time_steps": 56}, seed=0)
    c = sim.agents[0].controller
    for _ in range(5):
        sim.step()
    times = []
    for _ in range(a.steps):
        if sim.done:
            break
        sim.step()
        times.append(sim.tracks[0].ct[-1])
    step_ms = np.array(times) * 1e3
    # the baseline on the same state: rollout + scoring of K samples in a loop
    tr = sim.tracks[0]
    scan = sim.agents[0].sensors["scan"].measure(sim.world, tr.x, sim.t)
    obs = Observation(
        t=sim.t,
        pose=tr.x.copy(),
        velocity=tr.vw.copy(),
        goal=sim.agents[0].goal,
        dt=0.05,
        scan=scan,
    )
    p = c.params
    eps = c.rng.standard_normal((p.samples, p.time_steps, 2)) * np.asarray(p.std)
    u = np.clip(c.u_nom + eps, [0, -2], [1, 2])
    c.u_prev = obs.velocity
    vec = []
    for _ in range(10):
        t0 = time.perf_counter()
        uc = np.moveaxis(u, -1, 0)  # the controller's own path: float32 rollout, channel first
        x, y, _ = c._positions(obs.pose, uc[0], uc[1])
        S_vec = c._scores(x, y, uc, uc - c.u_nom.T[:, None, :])[0]
        vec.append(time.perf_counter() - t0)
    vec_ms = float(np.median(vec)) * 1e3
    t0 = time.perf_counter()
    S_loop = looped_scores(c, obs.pose, u, u - c.u_nom)
    loop_ms = (time.perf_counter() - t0) * 1e3
    # float32 rollouts can put a state into the neighbouring cell of a float64 one: nearly all agree
    assert np.mean(np.isclose(S_vec, S_loop, rtol=1e-3)) > 0.98
    rows = [
        {
            "what": "mppi step (K=2000, T=56), median",
            "ms": float(np.median(step_ms)),
            "p95 ms": float(np.percentile(step_ms, 95)),
            "target ms": 15.0,
            "meets": bool(np.median(step_ms) <= 15),
        },
        {
            "what": "rollout + scoring, vectorised (median of 10)",
            "ms": vec_ms,
            "p95 ms": float("nan"),
            "target ms": float("nan"),
            "meets": "",
        },
        {
            "what": "rollout + scoring, loop over samples",
            "ms": loop_ms,
            "p95 ms": float("nan"),
            "target ms": float("nan"),
            "meets": f"ratio {loop_ms / vec_ms:.0f}x",
        },
    ]
    print(format_table(rows))
    med, p95 = float(np.median(step_ms)), float(np.percentile(step_ms, 95))
    record(
        "mppi",
        [
            row(
                "`mppi` step, K = 2000, T = 56",
                f"{med:.1f} ms (p95 {p95:.1f})",
                f"rollout + scoring {loop_ms / vec_ms:.0f}x a loop over samples",
                "<= 15 ms",
                ms=med,
                p95_ms=p95,
                ratio=loop_ms / vec_ms,
            )
        ],
        "python benchmarks/bench_mppi.py",
        load0,
    )


if __name__ == "__main__":
    main()
