"""MPPI's (and ``spacetime``'s) cost-to-go on DynaBARN: the compiled grid Dijkstra
(``controllers/mpc/_mppi_memory_jit.py``, what ``_cost_to_go`` runs) beside, from the same run and
the same memory, the sparse graph rebuilt from its edges at every call and searched undirected
(the code before it), and the numpy fallback on the graph built once; the three give the same
distances, checked here to the bit.

    python benchmarks/bench_cost_to_go.py [--worlds 2,22,46,52] [--steps 30] [--repeat 15]

For each world, ``spacetime`` is run ``--steps`` control steps from the start (its memory then
holds what it saw), and each form of the cost-to-go is called ``--repeat`` times in turn on one
core; the figures are the medians of the wall times and their ratio to the rebuilt graph's.
Printed only (no results file): the step times themselves are ``bench_steps.py``'s.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
if hasattr(os, "sched_setaffinity"):  # one core
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from sidestep.cli.scenario import run_scenario
from sidestep.controllers.mpc import mppi_memory


def rebuilt(memory) -> np.ndarray:  # type: ignore[no-untyped-def]
    """The cost-to-go as it was computed before: the edges and the sparse matrix built anew at
    every call and searched undirected (scipy symmetrises the graph each time)."""
    p = memory.params
    f = max(int(round(p.plan_resolution / p.resolution)), 1)
    dist = memory._distances()
    nx, ny = -(-dist.shape[0] // f), -(-dist.shape[1] // f)
    block = np.full((nx * f, ny * f), np.inf)
    block[: dist.shape[0], : dist.shape[1]] = dist
    d = block.reshape(nx, f, ny, f).min(axis=(1, 3))
    res = p.resolution * f
    rho = d - memory.robot.radius - p.clearance
    cost = 1.0 + p.inflation_weight * np.clip(1.0 - rho / p.inflation_radius, 0.0, 1.0)
    cost = np.where(rho > 0, cost, p.lethal_cost).ravel()
    ids = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, wts = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        a = ids[max(0, -dx) : nx - max(0, dx), max(0, -dy) : ny - max(0, dy)].ravel()
        b = ids[max(0, dx) : nx + min(0, dx) or None, max(0, dy) : ny + min(0, dy) or None].ravel()
        rows.append(a)
        cols.append(b)
        wts.append(res * np.hypot(dx, dy) * 0.5 * (cost[a] + cost[b]))
    r, c, w = np.concatenate(rows), np.concatenate(cols), np.concatenate(wts)
    g = coo_matrix((w, (r, c)), shape=(nx * ny, nx * ny)).tocsr()
    gi = np.clip(np.floor((memory.goal - memory._origin) / res).astype(int), 0, [nx - 1, ny - 1])
    return dijkstra(g, directed=False, indices=int(ids[gi[0], gi[1]])).reshape(nx, ny)


def fallback(memory) -> np.ndarray:  # type: ignore[no-untyped-def]
    """``_cost_to_go`` with the compiled kernel switched off: the graph built once, scipy."""
    compiled = mppi_memory.compiled
    mppi_memory.compiled = lambda name: None  # type: ignore[assignment]
    try:
        return memory._cost_to_go()
    finally:
        mppi_memory.compiled = compiled


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", default="2,22,46,52")
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--repeat", type=int, default=15)
    a = ap.parse_args()
    print(f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print(f"{'world':8s} {'grid':>9s} {'rebuilt':>8s} {'once':>8s} {'compiled':>8s}  ratios")
    for w in a.worlds.split(","):
        sim = run_scenario(f"dynabarn:{w}").simulator(controller="spacetime")
        memory = sim.agents[0].controller.inner
        for _ in range(a.steps):
            if not sim.done:
                sim.step()
        times: dict[str, list[float]] = {"rebuilt": [], "once": [], "compiled": []}
        for _ in range(a.repeat):
            out = {}
            for name, fn in (
                ("rebuilt", rebuilt),
                ("once", fallback),
                ("compiled", lambda m: m._cost_to_go()),
            ):
                t0 = time.perf_counter()
                out[name] = fn(memory)
                times[name].append((time.perf_counter() - t0) * 1e3)
            assert np.array_equal(out["rebuilt"], out["once"]), "the graph built once differs"
            assert np.array_equal(out["rebuilt"], out["compiled"]), "the compiled form differs"
        med = {k: float(np.median(v)) for k, v in times.items()}
        shape = "x".join(map(str, out["compiled"].shape))
        print(
            f"dynabarn:{w:<3s} {shape:>9s} {med['rebuilt']:6.1f}ms {med['once']:6.1f}ms "
            f"{med['compiled']:6.1f}ms  once {med['once'] / med['rebuilt']:.2f}x, compiled "
            f"{med['compiled'] / med['rebuilt']:.2f}x (same distances)",
            flush=True,
        )


if __name__ == "__main__":
    main()
