"""One dynamic-window step, vectorised, beside a loop-per-trajectory version in the same run.

The loop version is how the common Python reference implementation works: for every (v, ω)
pair it rolls the unicycle forward step by step over the horizon and takes the distance from
each predicted pose to every obstacle point. The fast path (``sidestep`` ``dwa``) computes the
distance to collision along every arc in closed form, vectorised over all pairs and all points
(the pairs whose arc meets a point found by bisection in the sorted curvatures).
Also timed: ``global_dwa``'s NF1 wavefront on a 200 × 200 grid.

    PYTHONPATH=src python benchmarks/bench_dwa.py
"""

from __future__ import annotations

import os
import time

import numpy as np
from _results import record, row  # benchmarks/_results.py (the script's own folder)

from sidestep import Circle, Obstacle, RangeFinder, World, rectangle
from sidestep.controllers import Observation, make
from sidestep.planning import OccupancyGrid, nf1
from sidestep.robot.dynamics import RobotModel, Unicycle
from sidestep.world.geometry import wrap_angle

N_V, N_W, HORIZON, BEAMS = 20, 40, 2.0, 360


def room() -> World:
    """A closed 8 × 6 m room with discs: every one of the 360 beams hits something."""
    walls = [
        rectangle((0, 3.1), (8.4, 0.2)),
        rectangle((0, -3.1), (8.4, 0.2)),
        rectangle((4.1, 0), (0.2, 6.4)),
        rectangle((-4.1, 0), (0.2, 6.4)),
    ]
    rng = np.random.default_rng(3)
    discs = [
        Circle((float(x), float(y)), 0.25)
        for x, y in rng.uniform([-3, -2.5], [3, 2.5], (15, 2))
        if np.hypot(x, y) > 0.8
    ]
    return World(tuple(Obstacle(s, 0.05) for s in walls + discs))


def loop_step(
    obs: Observation, robot: RobotModel, goal: np.ndarray, dt_pred: float = 0.1
) -> tuple[float, float]:
    """The loop-per-trajectory dynamic window: same window, same objective terms."""
    dyn = robot.dynamics
    va, wa = obs.velocity
    v_lo, v_hi = (
        max(0.0, va - dyn.max_accel * obs.dt),
        min(dyn.max_speed, va + dyn.max_accel * obs.dt),
    )
    w_lo = max(-dyn.max_omega, wa - dyn.max_angular_accel * obs.dt)
    w_hi = min(dyn.max_omega, wa + dyn.max_angular_accel * obs.dt)
    ob = obs.scan.points(obs.pose)
    r = robot.radius + 0.08
    best, choice = -np.inf, (0.0, 0.0)
    for v in np.linspace(v_lo, v_hi, N_V):
        for w in np.linspace(w_lo, w_hi, N_W):
            x = obs.pose.copy()
            traj = [x.copy()]
            for _ in range(int(round(HORIZON / dt_pred))):
                x = x.copy()
                x[2] += w * dt_pred
                x[0] += v * np.cos(x[2]) * dt_pred
                x[1] += v * np.sin(x[2]) * dt_pred
                traj.append(x)
            traj = np.array(traj)
            d = np.hypot(traj[:, None, 0] - ob[None, :, 0], traj[:, None, 1] - ob[None, :, 1])
            if np.any(d <= r):
                k = int(np.argmax(np.any(d <= r, axis=1)))
                dist = v * dt_pred * k
            else:
                dist = 2.0
            if v * obs.dt + v * v / (2 * dyn.max_accel) > dist:
                continue
            e = traj[-1]
            heading = np.pi - abs(wrap_angle(np.arctan2(goal[1] - e[1], goal[0] - e[0]) - e[2]))
            g = 0.5 * heading / np.pi + 1.0 * dist / 2.0 + 0.5 * v / dyn.max_speed
            if g > best:
                best, choice = g, (v, w)
    return choice


def median_time(f, repeat: int) -> float:
    f()
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def main() -> None:
    load0 = os.getloadavg()
    world = room()
    pose = np.array([-0.2, 0.1, 0.3])
    goal = np.array([3.0, 2.0])
    scan = RangeFinder(n_beams=BEAMS, max_range=8.0).measure(world, pose)
    obs = Observation(
        t=0.0, pose=pose, velocity=np.array([0.6, 0.3]), goal=goal, dt=0.05, scan=scan
    )
    robot = RobotModel(Unicycle(), radius=0.15)
    dwa = make("dwa", n_v=N_V, n_omega=N_W, horizon=HORIZON, dist_cap=2.0)
    dwa.reset(goal, robot)
    fast = median_time(lambda: dwa.compute(obs), 200)
    dwa_all = make("dwa", n_v=N_V, n_omega=N_W, horizon=HORIZON, dist_cap=8.0)
    dwa_all.reset(goal, robot)
    fast_all = median_time(lambda: dwa_all.compute(obs), 200)
    dwa_static = make(
        "dwa", n_v=N_V, n_omega=N_W, horizon=HORIZON, dist_cap=2.0, track_moving=False
    )
    dwa_static.reset(goal, robot)
    fast_static = median_time(lambda: dwa_static.compute(obs), 200)
    slow = median_time(lambda: loop_step(obs, robot, goal), 5)

    grid = OccupancyGrid.from_world(world, 0.04, (-4, -3, 4, 3), inflate=0.15)
    big = OccupancyGrid(np.zeros((200, 200), bool), 0.04, (-4.0, -4.0))
    big.occupied[:150, :150] = np.pad(grid.occupied, ((0, 0), (0, 0)))[:150, :150]
    t_nf1 = median_time(lambda: nf1(big, (3.9, 3.9)), 20)
    t_nf1_nc = median_time(lambda: nf1(big, (3.9, 3.9), corner_cutting=False), 20)

    print(
        f"dwa step: {N_V} x {N_W} (v, w) pairs, {HORIZON:g} s horizon, {BEAMS} beams "
        f"({int(scan.hit.sum())} hits); median of repeated calls"
    )
    print(f"{'version':<34}{'median (ms)':>12}{'ratio':>10}")
    print(f"{'loop per trajectory (baseline)':<34}{slow * 1e3:>12.2f}{1.0:>10.1f}")
    print(f"{'sidestep dwa (dist cap 2 m)':<34}{fast * 1e3:>12.3f}{slow / fast:>10.1f}")
    print(
        f"{'sidestep dwa (cap 2 m, no tracking)':<34}{fast_static * 1e3:>12.3f}{slow / fast_static:>10.1f}"
    )
    print(
        f"{'sidestep dwa (cap 8 m: all points)':<34}{fast_all * 1e3:>12.3f}{slow / fast_all:>10.1f}"
    )
    print(
        f"\nglobal_dwa NF1 wavefront, 200 x 200 grid ({int(big.occupied.sum())} occupied cells): "
        f"{t_nf1 * 1e3:.2f} ms median; without corner cutting (global_dwa's): "
        f"{t_nf1_nc * 1e3:.2f} ms"
    )
    record(
        "dwa",
        [
            row(
                f"`dwa` step, {N_V} x {N_W} pairs, {HORIZON:g} s, {BEAMS} beams",
                f"{fast * 1e3:.2f} ms ({fast_static * 1e3:.2f} ms without moving-obstacle tracking)",
                f"{slow / fast:.0f}x a loop per trajectory",
                "<= 1 ms, >= 20x",
                ms=fast * 1e3,
                static_ms=fast_static * 1e3,
                ratio=slow / fast,
            ),
            row(
                "NF1 on a 200 x 200 grid",
                f"{t_nf1 * 1e3:.1f} ms ({t_nf1_nc * 1e3:.1f} ms without corner cutting)",
                ms=t_nf1 * 1e3,
                no_corner_cutting_ms=t_nf1_nc * 1e3,
            ),
        ],
        "python benchmarks/bench_dwa.py",
        load0,
    )


if __name__ == "__main__":
    main()
