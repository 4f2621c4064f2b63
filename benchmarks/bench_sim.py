"""Simulation throughput.

1. Agent-steps per second of the potential field on ``mitjans_bug`` reading Mitjans 2014's 72-beam sonar
   (``sensing: scan``), beside the same loop with the range finder replaced by a per-beam Python
   loop (baseline, same run). Target ≥ 5,000 agent-steps/s.
   The same run with the numpy path of the caster beside the compiled one (numba).
2. Milliseconds per simulator step with 50 agents (``potential_field``) in one world, each with
   a 360-beam lidar that sees the world and the 49 other agents, and how much of it the
   controllers' ``compute`` takes; beside IR-SIM's step on the same world (50 robots with its
   ``dash`` behaviour and a 360-beam lidar each, run by ``irsim_crowd.py`` in an environment
   with ir-sim, given by ``--irsim``), the same crowd with one scan cast per agent in a
   Python loop, and with the agents computed and stepped one by one (``SimConfig.batch``
   off; the controllers' time is measured round their class's ``compute`` and
   ``compute_batch``). CPU times are medians over 5 runs of 40 steps. Target: ≥ 100x IR-SIM's
   step.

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

from _results import record, row
from _timing import table

import sidestep
from sidestep.core.kernels import numba_available
from sidestep.sensors import range as sensors
from sidestep.sim import outcomes as sim_module
from sidestep.sim.loop import Agent, SimConfig, Simulator
from sidestep.world import raycast
from sidestep.world.geometry import Circle, clearance, rectangle
from sidestep.world.obstacles import World

BACKEND = "numba" if numba_available() else "numpy"


def mitjans_bug_rate(repeats: int = 7) -> tuple[float, float]:
    """Agent-steps per second of wall-clock time and of this process's CPU time (medians)."""
    sc = sidestep.load("mitjans_bug")
    rates, cpu_rates = [], []
    for _ in range(repeats):
        sim = sc.simulator("potential_field", {"sensing": "scan"}, sim={"record_scans": False})
        t0, c0 = time.perf_counter(), time.process_time()
        (ep,) = sim.run()
        rates.append(len(ep.u) / (time.perf_counter() - t0))
        cpu_rates.append(len(ep.u) / max(time.process_time() - c0, 1e-9))
    assert ep.status == "reached"
    return float(np.median(rates)), float(np.median(cpu_rates))


def crowd(n: int = 50, steps: int = 40, batch: bool = True) -> Simulator:
    rng = np.random.default_rng(0)
    shapes = [
        rectangle(rng.uniform(-12, 12, 2), rng.uniform(0.3, 1.5, 2), float(rng.uniform(0, 3)))
        for _ in range(30)
    ]
    shapes += [
        Circle(tuple(rng.uniform(-12, 12, 2)), float(rng.uniform(0.2, 0.6))) for _ in range(20)
    ]
    world = World.from_shapes(shapes, margin=0.05)
    geom = world.geometry()
    agents = []
    while len(agents) < n:
        s = rng.uniform(-14, 14, 2)
        if clearance(s, geom)[0] < 0.5 or any(np.hypot(*(s - a.start[:2])) < 0.8 for a in agents):
            continue
        agents.append(
            Agent(
                sidestep.make("potential_field", sensing="scan"),
                start=[*s, rng.uniform(-3, 3)],
                goal=-s,
                radius=0.2,
                name=f"a{len(agents)}",
                sensors={"scan": sensors.RangeFinder(n_beams=360, max_range=5.0)},
            )
        )
    return Simulator(
        world, agents, SimConfig(dt=0.05, t_max=steps * 0.05, record_scans=False, batch=batch)
    )


def _crowd_once(steps: int, batch: bool) -> dict[str, float]:
    """One timed run of the crowd (after a warm-up step); the controllers' CPU time is measured
    round each call of their class's ``compute`` and ``compute_batch`` (the outermost only)."""
    sim = crowd(steps=steps, batch=batch)
    cls = type(sim.agents[0].controller)
    own = {k: cls.__dict__[k] for k in ("compute", "compute_batch") if k in cls.__dict__}
    batch_of = cls.compute_batch.__func__
    compute = cls.compute
    in_compute, depth = [0.0], [0]

    def timed(f):
        def call(*args, **kwargs):
            depth[0] += 1
            c0 = time.process_time()
            try:
                return f(*args, **kwargs)
            finally:
                depth[0] -= 1
                if not depth[0]:
                    in_compute[0] += time.process_time() - c0

        return call

    cls.compute = timed(compute)
    cls.compute_batch = classmethod(timed(batch_of))
    try:
        sim.step()  # warm-up (the compiled kernels load on their first call)
        in_compute[0] = 0.0
        t0, c0 = time.perf_counter(), time.process_time()
        k = 0
        while not sim.done and k < steps:
            sim.step()
            k += 1
        return {
            "wall": (time.perf_counter() - t0) / k * 1e3,
            "cpu": (time.process_time() - c0) / k * 1e3,
            "controllers": in_compute[0] / k * 1e3,
        }
    finally:
        for key in ("compute", "compute_batch"):
            if key in own:
                setattr(cls, key, own[key])
            else:
                delattr(cls, key)


def crowd_step_ms(
    loop: bool = False,
    steps: int = 40,
    backend: str | None = None,
    batch: bool = True,
    repeats: int = 5,
) -> dict[str, float]:
    """Milliseconds per simulator step of the crowd, of wall-clock time (``wall``) and of CPU
    time (``cpu``; what other processes' load does not change), and the CPU time of it in the
    50 controllers (``controllers``), medians over ``repeats`` runs. ``loop``: one scan cast per
    agent (baseline); ``backend``: the ray caster's and the clearance's; ``batch``: False
    computes and steps the agents one by one (``SimConfig.batch``, baseline)."""
    original = sensors.RangeFinder.cast_batch
    cast, clear, discs = sensors.cast_scan, sim_module.clearance, sim_module.disc_clearance
    if backend is not None:
        sensors.cast_scan = partial(cast, backend=backend)
        sim_module.clearance = partial(clear, backend=backend)
        sim_module.disc_clearance = partial(discs, backend=backend)
    if loop:

        def one_by_one(self, geom, poses, rng=None, agent_ids=None):  # baseline: one cast per agent
            parts = [original(self, geom, p[None], rng, [i]) for p, i in zip(poses, agent_ids)]
            return sensors.ScanBatch(
                self.angles,
                np.vstack([b.ranges for b in parts]),
                self.max_range,
                np.vstack([b.hit for b in parts]),
            )

        sensors.RangeFinder.cast_batch = one_by_one
    try:
        runs = [_crowd_once(steps, batch) for _ in range(repeats)]
    finally:
        sensors.RangeFinder.cast_batch = original
        sensors.cast_scan, sim_module.clearance, sim_module.disc_clearance = cast, clear, discs
    return {k: float(np.median([r[k] for r in runs])) for k in runs[0]}


def crowd_spec(sim: Simulator) -> dict:
    """The crowd's world and agents as plain numbers, for IR-SIM."""
    polys = [
        o.shape.vertices.tolist() for o in sim.world.obstacles if not isinstance(o.shape, Circle)
    ]
    circles = [
        [*o.shape.center, o.shape.radius]
        for o in sim.world.obstacles
        if isinstance(o.shape, Circle)
    ]
    agents = [
        {
            "start": a.start.tolist(),
            "goal": a.goal.tolist(),
            "radius": a.radius,
            "max_speed": a.dynamics.max_speed,
            "max_omega": a.dynamics.max_omega,
        }
        for a in sim.agents
    ]
    s = sim.agents[0].sensors["scan"]
    return {
        "polygons": polys,
        "circles": circles,
        "agents": agents,
        "dt": sim.config.dt,
        "half_size": 16.0,
        "lidar": {"n_beams": s.n_beams, "fov": s.fov, "max_range": s.max_range},
    }


def irsim_step_ms(python: str, steps: int = 5) -> dict | None:
    """IR-SIM's milliseconds per step on the crowd's world (``ms_per_step`` of wall-clock time,
    ``cpu_ms_per_step`` of CPU time, ``version``), run by ``python`` (an environment with ir-sim
    installed); None where it cannot run."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "crowd.json"
        spec.write_text(json.dumps(crowd_spec(crowd())))
        try:
            out = subprocess.run(
                [python, str(Path(__file__).with_name("irsim_crowd.py")), str(spec), str(steps)],
                capture_output=True,
                text=True,
                timeout=600,
                check=True,
                env={**os.environ, "MPLBACKEND": "Agg", "OMP_NUM_THREADS": "1"},
            )
        except (OSError, subprocess.SubprocessError) as e:
            print(f"IR-SIM did not run ({type(e).__name__}): {getattr(e, 'stderr', '') or e}")
            return None
    return json.loads(out.stdout.strip().splitlines()[-1])


def mitjans_bug_loop_rate(repeats: int = 3) -> float:
    """The same run with a per-beam Python loop ray caster."""
    original = sensors.cast_scan

    def per_beam(origins, headings, beams, max_range, geom, agent_ids=None):
        out = np.empty((len(origins), len(beams)))
        for i, (o, h) in enumerate(zip(origins, headings)):
            for j, b in enumerate(beams):
                out[i, j] = raycast.cast_rays(o[None], np.array([h + b]), max_range, geom)[0]
        return out

    sensors.cast_scan = per_beam
    try:
        return mitjans_bug_rate(repeats)
    finally:
        sensors.cast_scan = original


def mitjans_bug_numpy_rate(repeats: int = 7) -> tuple[float, float]:
    """The same run with the numpy paths of the caster and the clearance (the compiled
    kernels' baseline)."""
    cast, clear = sensors.cast_scan, sim_module.clearance
    sensors.cast_scan = partial(cast, backend="numpy")
    sim_module.clearance = partial(clear, backend="numpy")
    try:
        return mitjans_bug_rate(repeats)
    finally:
        sensors.cast_scan, sim_module.clearance = cast, clear


def main() -> None:
    ap = argparse.ArgumentParser(description="simulation throughput")
    ap.add_argument(
        "--irsim",
        default=os.environ.get("SIDESTEP_IRSIM_PYTHON", ""),
        help="the Python of an environment with ir-sim installed (IR-SIM baseline)",
    )
    args = ap.parse_args()
    load0 = os.getloadavg()
    fast, fast_cpu = mitjans_bug_rate()
    _, np_cpu = mitjans_bug_numpy_rate()
    slow, slow_cpu = mitjans_bug_loop_rate()
    c = crowd_step_ms()
    cn = crowd_step_ms(backend="numpy")
    cl = crowd_step_ms(loop=True)
    cb = crowd_step_ms(batch=False)
    ir = irsim_step_ms(args.irsim) if args.irsim else None
    sim_part = c["cpu"] - c["controllers"]
    nan = float("nan")
    rows = [
        (
            "potential_field, mitjans_bug, 72-beam sonar",
            "agent-steps/s (CPU)",
            fast_cpu,
            slow_cpu,
            fast_cpu / slow_cpu,
            ">= 5,000",
        ),
        ("  same, wall-clock", "agent-steps/s", fast, slow, fast / slow, ""),
        ("  same, numpy kernels (CPU)", "agent-steps/s", np_cpu, slow_cpu, np_cpu / slow_cpu, ""),
        (
            "50 agents x 360-beam lidar, one world (CPU)",
            "ms/step",
            c["cpu"],
            cl["cpu"],
            cl["cpu"] / c["cpu"],
            "",
        ),
        ("  same, wall-clock", "ms/step", c["wall"], cl["wall"], cl["wall"] / c["wall"], ""),
        ("  of it in the 50 controllers' compute (CPU)", "ms/step", c["controllers"], nan, nan, ""),
        ("  the simulator's own part (CPU)", "ms/step", sim_part, nan, nan, ""),
        (
            "  same crowd, numpy kernels (CPU)",
            "ms/step",
            cn["cpu"],
            cl["cpu"],
            cl["cpu"] / cn["cpu"],
            "",
        ),
        (
            "  same crowd, agents one by one (sim.batch off, CPU)",
            "ms/step",
            c["cpu"],
            cb["cpu"],
            cb["cpu"] / c["cpu"],
            "",
        ),
        (
            "    of it in the 50 controllers' compute (CPU)",
            "ms/step",
            cb["controllers"],
            nan,
            nan,
            "",
        ),
    ]
    if ir is not None:
        rows += [
            (
                f"IR-SIM {ir['version']}, same world, 50 robots (dash) x 360-beam lidar (CPU)",
                "ms/step",
                ir["cpu_ms_per_step"],
                nan,
                nan,
                "",
            ),
            ("  same, wall-clock", "ms/step", ir["ms_per_step"], nan, nan, ""),
            (
                "  IR-SIM's step / sidestep's (CPU)",
                "ratio",
                ir["cpu_ms_per_step"] / c["cpu"],
                nan,
                nan,
                ">= 100",
            ),
            (
                "  IR-SIM's step / sidestep's (wall-clock)",
                "ratio",
                ir["ms_per_step"] / c["wall"],
                nan,
                nan,
                "",
            ),
            (
                "  IR-SIM's step / sidestep's simulator part (CPU)",
                "ratio",
                ir["cpu_ms_per_step"] / sim_part,
                nan,
                nan,
                "",
            ),
        ]
    print(table(rows, ("case", "unit", "sidestep", "baseline", "ratio", "target")))
    print(
        "baselines: per-beam Python loop caster (mitjans_bug rows); one scan cast per agent (crowd rows; "
        "the one-by-one row: each controller's compute and dynamics step alone); "
        "CPU: this process's CPU time (other processes' load does not count)"
        + ("" if ir else "; IR-SIM not run (pass --irsim PYTHON or set SIDESTEP_IRSIM_PYTHON)")
    )
    readme = [
        row(
            "potential field on `mitjans_bug`, 72-beam sonar",
            f"{fast_cpu:,.0f} agent-steps/s of CPU time, {fast:,.0f} of wall-clock time ({BACKEND})",
            f"numpy kernels {np_cpu:,.0f} ({fast_cpu / np_cpu:.1f}x); a per-beam caster "
            f"{slow_cpu:,.0f} ({fast_cpu / slow_cpu:.0f}x)",
            ">= 5,000",
            cpu_rate=fast_cpu,
            wall_rate=fast,
            numpy_cpu_rate=np_cpu,
            loop_cpu_rate=slow_cpu,
        )
    ]
    crowd_base = (
        f"agents one by one (`sim.batch` off) {cb['cpu']:.1f} ms ({cb['cpu'] / c['cpu']:.1f}x); "
        f"numpy kernels {cn['cpu']:.1f} ms ({cn['cpu'] / c['cpu']:.1f}x); "
        f"one cast per agent {cl['cpu']:.1f} ms ({cl['cpu'] / c['cpu']:.1f}x)"
    )
    if ir is not None:
        crowd_base = (
            f"IR-SIM {ir['version']}'s step on the same world {ir['cpu_ms_per_step']:,.0f} ms: "
            f"{ir['cpu_ms_per_step'] / c['cpu']:.0f}x (wall-clock {ir['ms_per_step'] / c['wall']:.0f}x; "
            f"the simulator's part alone {ir['cpu_ms_per_step'] / sim_part:.0f}x); " + crowd_base
        )
    readme.append(
        row(
            "50 agents (`potential_field`) with 360-beam lidars in one world",
            f"{c['cpu']:.1f} ms of CPU time a step, {c['controllers']:.1f} ms of it in the "
            f"controllers; {c['wall']:.1f} ms wall-clock ({BACKEND})",
            crowd_base,
            ">= 100x IR-SIM's step",
            cpu_ms=c["cpu"],
            wall_ms=c["wall"],
            controllers_cpu_ms=c["controllers"],
            numpy_cpu_ms=cn["cpu"],
            loop_cpu_ms=cl["cpu"],
            one_by_one_cpu_ms=cb["cpu"],
            one_by_one_controllers_cpu_ms=cb["controllers"],
            irsim_cpu_ms=ir["cpu_ms_per_step"] if ir else nan,
            irsim_wall_ms=ir["ms_per_step"] if ir else nan,
        )
    )
    record("sim", readme, "python benchmarks/bench_sim.py --irsim PYTHON_WITH_IRSIM", load0)


if __name__ == "__main__":
    main()
