"""Simulation throughput.

1. Agent-steps per second of the potential field on ``seed_bug`` reading the seed's 72-beam sonar
   (``sensing: scan``), beside the same loop with the range finder replaced by a per-beam Python
   loop (baseline, same run). Target ≥ 5,000 agent-steps/s.
   The same run with the numpy path of the caster beside the compiled one (numba).
2. Milliseconds per simulator step with 50 agents (``potential_field``) in one world, each with
   a 360-beam lidar that sees the world and the 49 other agents, and how much of it the
   controllers' ``compute`` takes; beside IR-SIM's step on the same world (50 robots with its
   ``dash`` behaviour and a 360-beam lidar each, run by ``irsim_crowd.py`` in an environment
   with ir-sim, given by ``--irsim``) and the same crowd with one scan cast per agent in a
   Python loop. Target: ≥ 100x IR-SIM's step.

    python -m venv /tmp/irsim && /tmp/irsim/bin/pip install ir-sim
    python benchmarks/bench_sim.py --irsim /tmp/irsim/bin/python

Writes its figures to ``results/sim.json`` (the README's table is rendered from it).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _results import record, row  # noqa: E402
from _timing import table  # noqa: E402

import sidestep  # noqa: E402
from sidestep import geometry, sensors  # noqa: E402
from sidestep.geometry import Circle, rectangle  # noqa: E402
from sidestep.raycast import numba_available  # noqa: E402
from sidestep.sim import Agent, SimConfig, Simulator  # noqa: E402
from sidestep.world import World  # noqa: E402

BACKEND = "numba" if numba_available() else "numpy"


def seed_bug_rate(repeats: int = 7) -> float:
    sc = sidestep.load("seed_bug")
    rates = []
    for _ in range(repeats):
        sim = sc.simulator("potential_field", {"sensing": "scan"}, sim={"record_scans": False})
        t0 = time.perf_counter()
        ep, = sim.run()
        rates.append(len(ep.u) / (time.perf_counter() - t0))
    assert ep.status == "reached"
    return float(np.median(rates))


def crowd(n: int = 50, steps: int = 40) -> Simulator:
    rng = np.random.default_rng(0)
    shapes = [rectangle(rng.uniform(-12, 12, 2), rng.uniform(0.3, 1.5, 2), float(rng.uniform(0, 3))) for _ in range(30)]
    shapes += [Circle(tuple(rng.uniform(-12, 12, 2)), float(rng.uniform(0.2, 0.6))) for _ in range(20)]
    world = World.from_shapes(shapes, margin=0.05)
    geom = world.geometry()
    agents = []
    while len(agents) < n:
        s = rng.uniform(-14, 14, 2)
        if geometry.clearance(s, geom)[0] < 0.5 or any(np.hypot(*(s - a.start[:2])) < 0.8 for a in agents):
            continue
        agents.append(Agent(sidestep.make("potential_field", sensing="scan"), start=[*s, rng.uniform(-3, 3)],
                            goal=-s, radius=0.2, name=f"a{len(agents)}",
                            sensors={"scan": sensors.RangeFinder(n_beams=360, max_range=5.0)}))
    return Simulator(world, agents, SimConfig(dt=0.05, t_max=steps * 0.05, record_scans=False))


def crowd_step_ms(loop: bool = False, steps: int = 40, backend: str | None = None) -> tuple[float, float]:
    """Milliseconds per simulator step of the crowd, and of it in the 50 controllers'
    ``compute`` (what each episode records as compute time). ``loop``: one scan cast per
    agent (baseline); ``backend``: the ray caster's."""
    sim = crowd(steps=steps)
    original = sensors.RangeFinder.measure_batch
    cast = sensors.cast_scan
    if backend is not None:
        sensors.cast_scan = partial(cast, backend=backend)
    if loop:
        def one_by_one(self, geom, poses, rng=None, agent_ids=None):  # baseline: one cast per agent
            return [original(self, geom, p[None], rng, [i])[0] for p, i in zip(poses, agent_ids)]
        sensors.RangeFinder.measure_batch = one_by_one
    try:
        sim.step()  # warm-up (the compiled caster loads on its first cast)
        t0 = time.perf_counter()
        k = 0
        while not sim.done and k < steps:
            sim.step()
            k += 1
        wall = (time.perf_counter() - t0) / k
        ctrl = sum(sum(tr.ct[1:k + 1]) for tr in sim.tracks) / k
        return wall * 1e3, ctrl * 1e3
    finally:
        sensors.RangeFinder.measure_batch = original
        sensors.cast_scan = cast


def crowd_spec(sim: Simulator) -> dict:
    """The crowd's world and agents as plain numbers, for IR-SIM."""
    polys = [o.shape.vertices.tolist() for o in sim.world.obstacles if not isinstance(o.shape, Circle)]
    circles = [[*o.shape.center, o.shape.radius] for o in sim.world.obstacles if isinstance(o.shape, Circle)]
    agents = [dict(start=a.start.tolist(), goal=a.goal.tolist(), radius=a.radius,
                   max_speed=a.dynamics.max_speed, max_omega=a.dynamics.max_omega) for a in sim.agents]
    s = sim.agents[0].sensors["scan"]
    return dict(polygons=polys, circles=circles, agents=agents, dt=sim.config.dt, half_size=16.0,
                lidar=dict(n_beams=s.n_beams, fov=s.fov, max_range=s.max_range))


def irsim_step_ms(python: str, steps: int = 5) -> tuple[float, str] | None:
    """IR-SIM's milliseconds per step on the crowd's world, run by ``python`` (an environment
    with ir-sim installed); None where it cannot run."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "crowd.json"
        spec.write_text(json.dumps(crowd_spec(crowd())))
        try:
            out = subprocess.run([python, str(Path(__file__).with_name("irsim_crowd.py")), str(spec), str(steps)],
                                 capture_output=True, text=True, timeout=600, check=True,
                                 env={**os.environ, "MPLBACKEND": "Agg"})
        except (OSError, subprocess.SubprocessError) as e:
            print(f"IR-SIM did not run ({type(e).__name__}): {getattr(e, 'stderr', '') or e}")
            return None
    r = json.loads(out.stdout.strip().splitlines()[-1])
    return float(r["ms_per_step"]), str(r["version"])


def seed_bug_loop_rate(repeats: int = 3) -> float:
    """The same run with a per-beam Python loop ray caster."""
    original = geometry.cast_scan

    def per_beam(origins, headings, beams, max_range, geom, agent_ids=None):
        out = np.empty((len(origins), len(beams)))
        for i, (o, h) in enumerate(zip(origins, headings)):
            for j, b in enumerate(beams):
                out[i, j] = geometry.cast_rays(o[None], np.array([h + b]), max_range, geom)[0]
        return out

    sensors.cast_scan = per_beam
    try:
        return seed_bug_rate(repeats)
    finally:
        sensors.cast_scan = original


def seed_bug_numpy_rate(repeats: int = 7) -> float:
    """The same run with the numpy path of the caster (the compiled one's baseline)."""
    cast = sensors.cast_scan
    sensors.cast_scan = partial(cast, backend="numpy")
    try:
        return seed_bug_rate(repeats)
    finally:
        sensors.cast_scan = cast


def main() -> None:
    ap = argparse.ArgumentParser(description="simulation throughput")
    ap.add_argument("--irsim", default=os.environ.get("SIDESTEP_IRSIM_PYTHON", ""),
                    help="the Python of an environment with ir-sim installed (IR-SIM baseline)")
    args = ap.parse_args()
    load0 = os.getloadavg()
    fast = seed_bug_rate()
    numpy_rate = seed_bug_numpy_rate()
    slow = seed_bug_loop_rate()
    c_ms, c_ctrl = crowd_step_ms()
    c_np_ms, _ = crowd_step_ms(backend="numpy")
    c_loop_ms, _ = crowd_step_ms(loop=True, steps=10)
    irsim = irsim_step_ms(args.irsim) if args.irsim else None
    rows = [
        ("potential_field, seed_bug, 72-beam sonar", "agent-steps/s", fast, slow, fast / slow, ">= 5,000"),
        ("  same, numpy ray caster", "agent-steps/s", numpy_rate, slow, numpy_rate / slow, ""),
        ("50 agents x 360-beam lidar, one world", "ms/step", c_ms, c_loop_ms, c_loop_ms / c_ms, "<= IR-SIM / 100"),
        ("  of it in the 50 controllers' compute", "ms/step", c_ctrl, float("nan"), float("nan"), ""),
        ("  the simulator's own part (step - compute)", "ms/step", c_ms - c_ctrl, float("nan"), float("nan"), ""),
        ("  same crowd, numpy ray caster", "ms/step", c_np_ms, c_loop_ms, c_loop_ms / c_np_ms, ""),
    ]
    if irsim is not None:
        ir_ms, version = irsim
        rows += [(f"IR-SIM {version}, same world, 50 robots (dash) x 360-beam lidar", "ms/step", ir_ms,
                  float("nan"), float("nan"), ""),
                 ("  sidestep's step vs IR-SIM's", "ratio", ir_ms / c_ms, float("nan"), float("nan"), ">= 100"),
                 ("  sidestep's simulator part vs IR-SIM's step", "ratio", ir_ms / (c_ms - c_ctrl), float("nan"),
                  float("nan"), "")]
    print(table(rows, ("case", "unit", "sidestep", "baseline", "ratio", "target")))
    print("baselines: per-beam Python loop caster (seed_bug rows); one scan cast per agent (crowd rows)"
          + ("" if irsim else "; IR-SIM not run (pass --irsim PYTHON or set SIDESTEP_IRSIM_PYTHON)"))
    readme = [row("potential field on `seed_bug`, 72-beam sonar", f"{fast:,.0f} agent-steps/s ({BACKEND})",
                  f"numpy caster {numpy_rate:,.0f} ({fast / numpy_rate:.1f}x); a per-beam caster "
                  f"{slow:,.0f} ({fast / slow:.0f}x)", ">= 5,000",
                  rate=fast, numpy_rate=numpy_rate, loop_rate=slow)]
    crowd_base = f"one cast per agent {c_loop_ms:.0f} ms ({c_loop_ms / c_ms:.1f}x)"
    if irsim is not None:
        crowd_base = (f"IR-SIM {irsim[1]}'s step on the same world {irsim[0]:,.0f} ms: {irsim[0] / c_ms:.0f}x "
                      f"(the simulator's part alone {irsim[0] / (c_ms - c_ctrl):.0f}x); " + crowd_base)
    readme.append(row("50 agents (`potential_field`) with 360-beam lidars in one world",
                      f"{c_ms:.1f} ms a step, {c_ctrl:.1f} ms of it in the controllers ({BACKEND})",
                      crowd_base, ">= 100x IR-SIM's step", ms=c_ms, controllers_ms=c_ctrl,
                      loop_ms=c_loop_ms, irsim_ms=irsim[0] if irsim else float("nan")))
    record("sim", readme, "python benchmarks/bench_sim.py --irsim PYTHON_WITH_IRSIM", load0)


if __name__ == "__main__":
    main()
