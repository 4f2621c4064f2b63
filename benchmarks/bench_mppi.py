"""MPPI step time at Navigation2's documented configuration (K = 2000 samples, T = 56 steps of
0.05 s), beside a baseline that rolls out and scores the samples one by one in a Python loop
(same arithmetic, no vectorisation over samples). Target: median ≤ 15 ms per step on one core.
The step scores the rollouts by one gather from the per-cell cost fields (see mppi.py).

Then, in the same run, the step with its defaults on BARN worlds (``--worlds``, tuning worlds
of ``bench_barn_outcomes.parts``; the challenge robot, lidar only, as ``sidestep bench barn``
runs it) split into its parts (issue 28): the cost-to-go (the replan, ``_cost_to_go``), the
obstacle-distance grid (``Costmap.distance``, the EDT), the moving-obstacle tracks (the
trackers' ``update``: perception), the costmap's marking (``Costmap.update``), the cost fields
(``_fields``), the rollouts and their costs (the step's sampling, rollouts and scoring, the
update's average, the ancillary sequences, ``info``'s rollouts and cost terms), and the rest of
``compute``; each part's own time (a part called inside
another is not counted twice), median and p95 over the steps (0 where a part did not run), and
the steps it ran in. Target: the whole step's p95 ≤ 50 ms (half the 100 ms control period).

    PYTHONPATH=src python benchmarks/bench_mppi.py [--steps 40] [--worlds 2,14,22,34]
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


PARTS = {
    "cost-to-go (replan)": [("", "_cost_to_go")],
    "obstacle-distance grid": [("costmap", "distance")],
    "tracks (perception)": [("tracker", "update"), ("_tracker", "update")],
    "costmap marking": [("costmap", "update")],
    "cost fields": [("", "_fields")],
    "rollouts and costs": [
        ("", n)
        for n in (
            "sampled",  # the step's sampling, rollouts and scoring (the noise within)
            "noise",
            "_positions",
            "_scores",
            "weighted_noise",
            "rollout",
            "ancillary",
            "cost_terms",
        )
    ],
}
BUDGET_MS = 50.0


class Parts:
    """Each part's own time per step (ms): timers round the controller's methods, on the
    instance; a part called inside another is counted in the inner one only."""

    def __init__(self) -> None:
        self.steps: list[dict[str, float]] = []
        self.cpu: list[float] = []  # the thread's CPU time of each compute (ms)
        self.stack: list[list[float]] = []  # per open timer: [start, time of inner parts]

    def wrap(self, owner: object, attr: str, part: str) -> None:
        inner = getattr(owner, attr)

        def timed(*args, **kwargs):  # type: ignore[no-untyped-def]
            if part == "rest":
                self.steps.append({})
                c0 = time.thread_time()
            self.stack.append([time.perf_counter(), 0.0])
            try:
                return inner(*args, **kwargs)
            finally:
                if part == "rest":
                    self.cpu.append((time.thread_time() - c0) * 1e3)
                t0, nested = self.stack.pop()
                took = time.perf_counter() - t0
                own = self.steps[-1]
                own[part] = own.get(part, 0.0) + (took - nested) * 1e3
                if self.stack:
                    self.stack[-1][1] += took

        setattr(owner, attr, timed)

    def attach(self, agent) -> None:  # type: ignore[no-untyped-def]
        c = agent.controller
        law = getattr(c, "controller", c)  # the law inside the arrival wrapper
        for part, where in PARTS.items():
            for holder, attr in where:
                owner = getattr(law, holder, None) if holder else law
                if owner is not None and hasattr(owner, attr):
                    self.wrap(owner, attr, part)
        self.wrap(c, "compute", "rest")


def barn_parts(worlds: set[int]) -> tuple[dict[str, dict[str, float]], dict[str, float]]:
    """The default mppi on the BARN ``worlds``: each part's median, p95 (ms) and steps run, and
    the whole step's median and p95 (wall) and CPU p95, with the runs' outcomes."""
    from sidestep.bench.execute import simulator
    from sidestep.bench.suites import plan

    tasks = plan(["barn"], ["mppi"], worlds=worlds).tasks
    warm, _ = simulator(tasks[0])
    for _ in range(3):  # compiled kernels loaded: start-up, not a step
        warm.step()
    parts = Parts()
    reached = 0
    for task in tasks:
        sim, _ = simulator(task)
        parts.attach(sim.agents[0])
        while not sim.done:
            sim.step()
        reached += sim.tracks[0].status == "reached"
    names = ["rest", *PARTS]
    table = {}
    for n in names:
        v = np.array([s.get(n, 0.0) for s in parts.steps])
        table[n] = {
            "median_ms": float(np.median(v)),
            "p95_ms": float(np.percentile(v, 95)),
            "steps": int(np.count_nonzero(v)),
        }
    t = np.array([sum(s.values()) for s in parts.steps])  # compute's wall time
    whole = {
        "median_ms": float(np.median(t)),
        "p95_ms": float(np.percentile(t, 95)),
        "cpu_median_ms": float(np.median(parts.cpu)),
        "cpu_p95_ms": float(np.percentile(parts.cpu, 95)),
        "steps": len(t),
        "runs": len(tasks),
        "reached": reached,
    }
    return table, whole


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--worlds", default="2,14,22,34", help="BARN world ids for the split")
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
    worlds = {int(w) for w in a.worlds.split(",")}
    split, whole = barn_parts(worlds)
    print(
        f"\nmppi defaults on BARN worlds {a.worlds}: {whole['steps']} steps of {whole['runs']} "
        f"runs ({whole['reached']} reached); the synthetic K=2000, T=56 step above: median "
        f"{med:.1f} ms, p95 {p95:.1f}"
    )
    print(
        format_table(
            [
                {"part": n, "median ms": v["median_ms"], "p95 ms": v["p95_ms"], "steps": v["steps"]}
                for n, v in split.items()
            ]
            + [
                {
                    "part": "whole step (wall)",
                    "median ms": whole["median_ms"],
                    "p95 ms": whole["p95_ms"],
                    "steps": whole["steps"],
                },
                {
                    "part": "whole step (CPU)",
                    "median ms": whole["cpu_median_ms"],
                    "p95 ms": whole["cpu_p95_ms"],
                    "steps": whole["steps"],
                },
            ]
        )
    )
    top = max((n for n in split if n != "rest"), key=lambda n: split[n]["p95_ms"])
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
            ),
            row(
                f"`mppi` step on BARN (defaults, worlds {a.worlds}), p95",
                f"{whole['p95_ms']:.1f} ms (CPU {whole['cpu_p95_ms']:.1f}), median "
                f"{whole['median_ms']:.1f}",
                f"synthetic K = 2000, T = 56: p95 {p95:.1f} ms; dearest part at p95: {top} "
                f"{split[top]['p95_ms']:.1f} ms",
                f"<= {BUDGET_MS:.0f} ms",
                p95_ms=whole["p95_ms"],
                cpu_p95_ms=whole["cpu_p95_ms"],
                median_ms=whole["median_ms"],
            ),
        ],
        f"python benchmarks/bench_mppi.py --worlds {a.worlds}",
        load0,
        parts=split,
        barn=whole,
    )


if __name__ == "__main__":
    main()
