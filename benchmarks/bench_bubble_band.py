"""Benchmark: one bubble-band update (100 bubbles, a 360-beam scan), median time.

The fast path is ``BubbleBand.update`` after ``_update_scan``: the scan rasterised into a window
and its distance transform, then radii, forces, deformation, insertion and deletion vectorised
over bubbles. The baseline is the same relaxation written as plain Python loops over bubbles
and beams (distances to every return computed one by one), measured in the same run.

    python benchmarks/bench_bubble_band.py
"""

from __future__ import annotations

import math
import os
import time

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

from sidestep.controllers import Observation, make
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.sensors.range import RangeFinder
from sidestep.world.geometry import Circle, rectangle
from sidestep.world.obstacles import Obstacle, World

N_BUBBLES, N_BEAMS, REPEAT = 100, 360, 200


def setup():
    known = World(
        tuple(
            Obstacle(rectangle(c, s), 0.1)
            for c, s in (
                ((-1.5, -1.0), (0.8, 1.0)),
                ((0.8, 1.1), (0.8, 1.0)),
                ((2.4, -1.0), (0.6, 1.0)),
            )
        )
    )
    true = World(known.obstacles + (Obstacle(Circle((-3.0, 0.45), 0.25), 0.1),))
    ctrl = make("bubble_band", rho_max=0.1)  # small bubbles keep 100 of them on a 10 m band
    goal = np.array([4.5, 0.0])
    ctrl.reset(goal, RobotModel(Unicycle(), 0.15))
    pose = np.array([-4.5, 0.0, 0.0])
    # agent_id 0: measure() with its default -1 would treat every static disc as its own body
    scan = RangeFinder(N_BEAMS, max_range=1.5).measure(true, pose, agent_id=0)
    obs = Observation(0.0, pose, np.zeros(2), goal, 0.05, scan, None, known)
    ctrl._build_map(known, pose)
    ctrl._update_scan(obs)
    x = np.linspace(-4.5, 4.5, N_BUBBLES)
    band = np.stack([x, 0.05 * np.sin(x)], axis=1)
    band[-1] = goal
    return ctrl, obs, band, scan


def fast(ctrl, obs, band) -> float:
    t0 = time.perf_counter()
    ctrl._update_scan(obs)
    ctrl.band = band.copy()
    ctrl.update(obs.pose[:2])
    return time.perf_counter() - t0


def loop_baseline(ctrl, obs, band, scan) -> float:
    """The relaxation (radii, contraction and repulsion, bubble moves) as Python loops."""
    p = ctrl.params
    pose = obs.pose
    hits = [
        (pose[0] + r * math.cos(pose[2] + a), pose[1] + r * math.sin(pose[2] + a))
        for a, r, h in zip(scan.angles, scan.ranges, scan.hit)
        if h
    ]
    d_map = ctrl.field.map_distance
    t0 = time.perf_counter()

    def rho(x: float, y: float) -> float:
        d = float(d_map(np.array([x, y])))
        for hx, hy in hits:
            d = min(d, math.hypot(x - hx, y - hy))
        return min(d - ctrl.body_radius, p.rho_max)

    b = [tuple(q) for q in band]
    for _ in range(p.iterations):
        r = [rho(x, y) for x, y in b]
        new = list(b)
        for i in range(1, len(b) - 1):
            (x0, y0), (x, y), (x1, y1) = b[i - 1], b[i], b[i + 1]
            l0, l1 = math.hypot(x0 - x, y0 - y) or 1.0, math.hypot(x1 - x, y1 - y) or 1.0
            fx = p.k_c * ((x0 - x) / l0 + (x1 - x) / l1)
            fy = p.k_c * ((y0 - y) / l0 + (y1 - y) / l1)
            if r[i] < p.rho_0:
                h = p.resolution
                gx = (rho(x + h, y) - rho(x - h, y)) / (2 * h)
                gy = (rho(x, y + h) - rho(x, y - h)) / (2 * h)
                fx += p.k_r * (p.rho_0 - r[i]) * gx
                fy += p.k_r * (p.rho_0 - r[i]) * gy
            nx, ny = x + p.alpha * r[i] * fx, y + p.alpha * r[i] * fy
            if rho(nx, ny) > p.rho_min:
                new[i] = (nx, ny)
        b = new
    return time.perf_counter() - t0


def main() -> None:
    load0 = os.getloadavg()
    ctrl, obs, band, scan = setup()
    t_fast = [fast(ctrl, obs, band) for _ in range(REPEAT)]
    t_loop = [loop_baseline(ctrl, obs, band, scan) for _ in range(max(3, REPEAT // 40))]
    mf, ml = float(np.median(t_fast)) * 1e3, float(np.median(t_loop)) * 1e3
    print(
        f"bubble band update: {N_BUBBLES} bubbles, {N_BEAMS}-beam scan, {int(scan.hit.sum())} returns"
    )
    print(f"{'version':<44}{'median (ms)':>12}{'ratio':>8}")
    print(f"{'vectorised (distance field + numpy)':<44}{mf:>12.3f}{1.0:>8.1f}")
    print(f"{'plain Python loops (relaxation only)':<44}{ml:>12.3f}{ml / mf:>8.1f}")
    print(f"target <= 2 ms: {'met' if mf <= 2.0 else 'NOT met'}")
    record(
        "bubble_band",
        [
            row(
                f"bubble band update, {N_BUBBLES} bubbles, {N_BEAMS} beams",
                f"{mf:.2f} ms",
                f"{ml / mf:.0f}x plain loops",
                "<= 2 ms",
                ms=mf,
                loop_ms=ml,
            )
        ],
        "python benchmarks/bench_bubble_band.py",
        load0,
    )


if __name__ == "__main__":
    main()
