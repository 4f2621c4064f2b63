"""Speed of the VFH family: one VFH+ step with a 360-beam scan, one VFH* step with n_g = 3, and
the histogram update (grid update + enlarged polar histogram) beside a plain-Python-loop version
measured in the same run. Targets: VFH+ ≤ 0.5 ms, VFH* (n_g = 3) ≤ 5 ms, one core.

    PYTHONPATH=src python benchmarks/bench_vfh.py
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

import sidestep
from sidestep.controllers import Observation, make
from sidestep.controllers.vfh.grid import HistogramGrid
from sidestep.controllers.vfh.histogram import enlarged_histogram
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder, Scan

N_BEAMS = 360


def median_ms(f: Callable[[], object], repeat: int) -> float:
    f()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def observation(scenario: str, pose: list[float], max_range: float) -> Observation:
    sc = sidestep.load(scenario)
    world = sc.world(0)
    x = np.array(pose)
    scan = RangeFinder(N_BEAMS, max_range=max_range).measure(world.geometry(0.0), x, agent_id=0)
    return Observation(0.0, x, np.array([0.8, 0.0]), sc.agents[0].goal.copy(), 0.05, scan)


def warmed(name: str, obs: Observation, **params: object) -> object:
    c = make(name, **params)
    c.reset(obs.goal, RobotModel(Unicycle(), radius=0.15))
    for _ in range(6):  # fill the certainty values
        c.compute(obs)
    return c


# ------------------------------------------------------------------- the plain-loop baseline
def loop_update(grid: HistogramGrid, pose: np.ndarray, scan: Scan) -> None:
    """HistogramGrid.update, one beam and one sample at a time."""
    grid.recentre(pose[:2])
    cs, n = grid.cell_size, grid.size
    gx, gy = (pose[0] - grid.origin[0]) / cs, (pose[1] - grid.origin[1]) / cs
    step = 0.7 * cs
    samples = np.arange(0.5 * step, scan.max_range, step).tolist()
    crossed: set[tuple[int, int]] = set()  # each cell changes once per scan
    for a, r in zip(scan.angles.tolist(), scan.ranges.tolist()):
        c, s = math.cos(pose[2] + a) / cs, math.sin(pose[2] + a) / cs
        for d in samples:
            if d >= r - cs:
                break
            fx, fy = gx + c * d, gy + s * d
            if 0 <= fx < n and 0 <= fy < n:
                crossed.add((int(fx), int(fy)))
    for i, k in crossed:
        grid.cv[i, k] = max(grid.cv[i, k] - grid.decrement, 0.0)
    returns: set[tuple[int, int]] = set()
    for a, r, hit in zip(scan.angles.tolist(), scan.ranges.tolist(), scan.hit.tolist()):
        if hit:
            fx = gx + math.cos(pose[2] + a) / cs * r
            fy = gy + math.sin(pose[2] + a) / cs * r
            if 0 <= fx < n and 0 <= fy < n:
                returns.add((int(fx), int(fy)))
    for i, k in returns:
        grid.cv[i, k] = min(grid.cv[i, k] + grid.increment, grid.c_max)


def loop_histogram(
    grid: HistogramGrid, xy: np.ndarray, radius: float, n: int, r_rs: float, a: float, b: float
) -> np.ndarray:
    """The enlarged primary histogram, one cell and one sector at a time."""
    h = [0.0] * n
    cs = grid.cell_size
    alpha = 2 * math.pi / n
    for i in range(grid.size):
        for k in range(grid.size):
            c = grid.cv[i, k]
            if c <= 0:
                continue
            dx = grid.origin[0] + (i + 0.5) * cs - xy[0]
            dy = grid.origin[1] + (k + 0.5) * cs - xy[1]
            d = math.hypot(dx, dy)
            if d > radius:
                continue
            beta = math.atan2(dy, dx)
            gamma = math.pi if d <= r_rs else math.asin(r_rs / d)
            m = c * c * max(a - b * d * d, 0.0)
            for s in range(n):
                diff = (s * alpha - beta + math.pi) % (2 * math.pi) - math.pi
                if abs(diff) <= gamma + 1e-9:
                    h[s] += m
    return np.array(h)


def main() -> None:
    load0 = os.getloadavg()
    rows = []
    obs = observation("mitjans_multi", [-2.4, 0.2, 0.1], 1.5)
    plus = warmed("vfh_plus", obs)
    rows.append(("vfh_plus step, 360 beams", median_ms(lambda: plus.compute(obs), 300), None, 0.5))

    obs_star = observation("vfh_dead_end", [-1.2, 0.0, 0.0], 2.5)
    star = warmed("vfh_star", obs_star, n_g=3)
    t_star = median_ms(lambda: star.compute(obs_star), 100)
    nodes = len(star.info.tree.xy) - 1
    rows.append((f"vfh_star step, n_g = 3 ({nodes} nodes)", t_star, None, 5.0))

    p = plus.params
    a = 1.0 + p.b * p.window_radius**2
    r_rs = 0.15 + p.safety
    g_fast = plus.grid
    g_loop = HistogramGrid(p.cell_size, p.grid_size, p.increment, p.decrement, p.c_max, 1.0)
    g_loop.cv, g_loop.origin, g_loop._centred = g_fast.cv.copy(), g_fast.origin.copy(), True
    g_loop.recentre_distance = g_fast.recentre_distance

    def fast() -> np.ndarray:
        g_fast.update(obs.pose, obs.scan)
        off, cv = g_fast.active_cells(obs.pose[:2], p.window_radius)
        return enlarged_histogram(off, cv, p.sectors, r_rs, a, p.b)

    def loop() -> np.ndarray:
        loop_update(g_loop, obs.pose, obs.scan)
        return loop_histogram(g_loop, obs.pose[:2], p.window_radius, p.sectors, r_rs, a, p.b)

    assert np.allclose(fast(), loop()), "the loop baseline disagrees with the vectorised update"
    rows.append(
        ("histogram update (grid + H^p), 360 beams", median_ms(fast, 300), median_ms(loop, 5), None)
    )

    print(f"{'case':44s} {'median (ms)':>12s} {'loop (ms)':>10s} {'ratio':>8s} {'target':>8s}")
    for name, t, base, target in rows:
        b = f"{base:10.2f}" if base is not None else f"{'':10s}"
        r = f"{base / t:7.0f}x" if base is not None else f"{'':8s}"
        tg = f"≤{target:.1f} ms" if target is not None else ""
        ok = "" if target is None else ("  ok" if t <= target else "  MISSED")
        print(f"{name:44s} {t:12.3f} {b} {r} {tg:>8s}{ok}")
    (_, t_plus, _, _), (_, t_star, _, _), (_, t_hist, t_loop, _) = rows
    record(
        "vfh",
        [
            row(
                "`vfh_plus` / `vfh_star` (n_g = 3) step, 360 beams",
                f"{t_plus:.2f} ms / {t_star:.2f} ms",
                f"histogram update {t_loop / t_hist:.0f}x a Python loop",
                "<= 0.5 / <= 5 ms",
                vfh_plus_ms=t_plus,
                vfh_star_ms=t_star,
                histogram_ratio=t_loop / t_hist,
            )
        ],
        "python benchmarks/bench_vfh.py",
        load0,
    )


if __name__ == "__main__":
    main()
