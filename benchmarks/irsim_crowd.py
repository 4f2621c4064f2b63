"""IR-SIM's step time on a world given as JSON: run by ``bench_sim.py`` with the Python of an
environment that has ``ir-sim`` installed (``SIDESTEP_IRSIM_PYTHON``); it does not import
sidestep. Robots: IR-SIM's differential drive with its ``dash`` behaviour (straight for the
goal) and a 2-D lidar each; obstacles: the same polygons and circles.

    python irsim_crowd.py world.json STEPS
    → prints {"ms_per_step": wall, "cpu_ms_per_step": CPU time, "version": ..., "robots": ...}
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time


def world_yaml(w: dict) -> dict:
    robots = [
        {
            "kinematics": {"name": "diff"},
            "shape": {"name": "circle", "radius": a["radius"]},
            "state": a["start"],
            "goal": [*a["goal"], 0.0],
            "behavior": {"name": "dash"},
            "vel_max": [a["max_speed"], a["max_omega"]],
            "vel_min": [-a["max_speed"], -a["max_omega"]],
            "sensors": [
                {
                    "type": "lidar2d",
                    "range_min": 0,
                    "range_max": w["lidar"]["max_range"],
                    "angle_range": w["lidar"]["fov"],
                    "number": w["lidar"]["n_beams"],
                }
            ],
        }
        for a in w["agents"]
    ]
    obstacles = [
        {"shape": {"name": "polygon", "vertices": p}, "state": [0, 0, 0]} for p in w["polygons"]
    ]
    obstacles += [
        {"shape": {"name": "circle", "radius": r}, "state": [x, y, 0]} for x, y, r in w["circles"]
    ]
    half = w["half_size"]
    return {
        "world": {
            "height": 2 * half,
            "width": 2 * half,
            "offset": [-half, -half],
            "step_time": w["dt"],
            "sample_time": w["dt"],
            "collision_mode": "stop",
        },
        "robot": robots,
        "obstacle": obstacles,
    }


def main() -> None:
    os.environ.setdefault("MPLBACKEND", "Agg")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    import irsim
    import yaml

    with open(sys.argv[1]) as f:
        w = json.load(f)
    steps = int(sys.argv[2])
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        yaml.safe_dump(world_yaml(w), f)
    env = irsim.make(f.name, display=False, log_level="ERROR")
    env.step()  # warm-up
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(steps):
        env.step()
    ms = (time.perf_counter() - t0) / steps * 1e3
    cpu_ms = (time.process_time() - c0) / steps * 1e3
    os.unlink(f.name)
    print(
        json.dumps(
            {
                "ms_per_step": ms,
                "cpu_ms_per_step": cpu_ms,
                "version": getattr(irsim, "__version__", "?"),
                "robots": len(env.robot_list),
            }
        )
    )


if __name__ == "__main__":
    main()
