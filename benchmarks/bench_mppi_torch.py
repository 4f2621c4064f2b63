"""sidestep's MPPI beside pytorch-mppi (Zhong et al., the ``pytorch-mppi`` package, its
``MPPI(dynamics, running_cost, nx, noise_sigma, …).command(state)``) on one problem, on the CPU,
in one run, and beside the figures Navigation2 publishes for its MPPI controller.

The problem, the same for both (Williams et al. 2017, as sidestep's ``mppi`` docstring writes it):

- the unicycle x⁺ = x + v h cos θ, y⁺ = y + v h sin θ, θ⁺ = θ + ω h, h = 0.05 s (explicit
  Euler, the heading at the start of each step, as sidestep's rollouts integrate it);
- K sampled sequences of T steps, u = clip(ū + ε), ε ~ N(0, diag(σ_v², σ_ω²)), σ = (0.2, 0.4),
  v ∈ [0, 1] m/s, ω ∈ [−2, 2] rad/s, temperature λ = 0.3;
- the cost S = Σ_t [c(x_t) + w_e ‖u_t‖²] + c_T(x_T) + λ Σ_t ū_tᵀ Σ⁻¹ ε_t, with c and c_T the
  per-cell fields sidestep's controller tabulates from its memory of the scans (the cost-to-go,
  U_rep of the clearance, the collision term; ``MPPI.cost_fields()``), read by pytorch-mppi's
  cost from the same arrays (``torch.from_numpy``, the same cell of each point). pytorch-mppi's
  control cost is λ ūᵀΣ⁻¹ε with its temperature λ, so sidestep runs with γ = λ; sidestep's
  smoothness term and its ancillary samples are off (pytorch-mppi's cost sees one step's input
  only, and its K samples are Gaussian only).

It checks that the two evaluate one fixed input sequence alike (rollout and cost, float64), that
each drives the robot to the goal on the small scene below when iterated, and then times one
step of each at Navigation2's example configuration (K = 2000, T = 56) and at K = 500, both on
the same states: sidestep's whole ``compute(obs)`` (its memory of the scan, sampling, rollouts,
scoring, update, fallback and brake checks, ``info``) against pytorch-mppi's ``command(state)``
(sampling, rollouts, scoring, update), each with one thread (in turn, step by step) and with as
many threads as the machine has cores (pytorch-mppi by ``torch.set_num_threads`` over the same
states afterwards, then sidestep by its ``threads = 0``, the compiled passes over the samples on
every core, over the same closed loop again: its result does not depend on the threads).
Medians and p95 over the steps after a warm-up, and the ratio of the faster of pytorch-mppi's
two to the faster of sidestep's two, which is the figure the target is judged on.

Install (CPU only; an unpinned ``torch`` brings a CUDA build of several GB)::

    pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu
    pip install -e ".[compare]"            # pytorch-mppi (and the pinned torch range)
    PYTHONPATH=src python benchmarks/bench_mppi_torch.py [--steps 60]
    PYTHONPATH=src python benchmarks/bench_mppi_torch.py --alone   # sidestep's step only
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import numpy as np
from _results import record, row

from sidestep.core.kernels import compiled
from sidestep.scenarios.loader import parse
from sidestep.sim.metrics import format_table

# Navigation2's published figures (not measured here)
NAV2_README = (
    "https://github.com/ros-navigation/navigation2/blob/main/nav2_mppi_controller/README.md"
)
NAV2_DOCS = (
    "https://docs.nav2.org/rolling/configuration_and_development/configuration_guide/"
    "controller_plugins/mppi_controller/configuring_mppic/"
)
NAV2 = [
    ("batch_size (K), its default", "1000", NAV2_README),
    ("batch_size (K), its example configuration", "2000", NAV2_README),
    ("time_steps (T) × model_dt", "56 × 0.05 s", NAV2_README),
    ("rate on 'a modest Intel processor (4th gen i5)'", "50+ Hz (≤ 20 ms a step)", NAV2_README),
    ("rate on the same processor", "100+ Hz (≤ 10 ms a step)", NAV2_DOCS),
]

DT = 0.05
LAM = 0.3
STD = (0.2, 0.4)
LO, HI = (0.0, -2.0), (1.0, 2.0)
EFFORT = 0.01
SCENE: dict[str, Any] = {
    "name": "mppi_torch",
    "description": "three discs between start and goal; a 360-degree scan that sees them all",
    "world": {
        "margin": 0.0,
        "obstacles": [
            {"circle": {"center": [0.0, 0.1], "radius": 0.35}},
            {"circle": {"center": [1.2, -0.6], "radius": 0.3}},
            {"circle": {"center": [-1.0, -0.7], "radius": 0.25}},
        ],
    },
    "agents": [
        {
            "start": [-2.5, 0.0, 0.0],
            "goal": [2.5, 0.0],
            "radius": 0.15,
            "sensors": {"scan": {"n_beams": 360, "fov": 2 * np.pi, "max_range": 8.0}},
        }
    ],
    "sim": {"dt": DT, "t_max": 30},
}


def sidestep_params(K: int, T: int) -> dict[str, Any]:
    """sidestep's ``mppi`` set to the shared problem."""
    return {
        "samples": K,
        "time_steps": T,
        "model_dt": DT,
        "temperature": LAM,
        "gamma": LAM,
        "std": STD,
        "effort_weight": EFFORT,
        "critics": "goal,terminal,obstacle,collision,effort,control",
        "ancillary": False,
        "track_moving": False,
    }


class TorchProblem:
    """The shared problem for pytorch-mppi: dynamics and costs in torch on the arrays of
    sidestep's cost fields (``set_fields`` points them at the fields of a step)."""

    def __init__(self, torch: Any, dtype: Any) -> None:
        self.torch, self.dtype = torch, dtype

    def set_fields(self, f: Any) -> None:
        t = self.torch
        self.stage = t.from_numpy(f.stage)
        self.terminal = t.from_numpy(f.terminal)
        self.ox, self.oy = float(f.origin[0]), float(f.origin[1])
        self.nx, self.ny = f.shape
        self.inv = 1.0 / f.resolution

    def cells(self, x: Any, y: Any) -> Any:
        fx = ((x - self.ox) * self.inv).clamp_(0, self.nx - 1)
        fy = ((y - self.oy) * self.inv).clamp_(0, self.ny - 1)
        return fx.int() * self.ny + fy.int()

    def dynamics(self, s: Any, u: Any) -> Any:
        th, v = s[:, 2], u[:, 0] * DT
        return self.torch.stack(
            [s[:, 0] + v * th.cos(), s[:, 1] + v * th.sin(), th + u[:, 1] * DT], dim=1
        )

    def running_cost(self, s: Any, u: Any) -> Any:
        return self.stage[self.cells(s[:, 0], s[:, 1])] + EFFORT * (u * u).sum(dim=1)

    def terminal_cost(self, states: Any, actions: Any) -> Any:
        end = states[0, :, -1]
        return self.terminal[self.cells(end[:, 0], end[:, 1])]

    def mppi(self, mppi_cls: Any, K: int, T: int) -> Any:
        t = self.torch
        return mppi_cls(
            self.dynamics,
            self.running_cost,
            3,
            t.diag(t.tensor([STD[0] ** 2, STD[1] ** 2], dtype=self.dtype)),
            num_samples=K,
            horizon=T,
            lambda_=LAM,
            u_min=t.tensor(LO, dtype=self.dtype),
            u_max=t.tensor(HI, dtype=self.dtype),
            U_init=t.zeros(T, 2, dtype=self.dtype),
            terminal_state_cost=self.terminal_cost,
        )


def agreement(torch: Any, mppi_cls: Any, c: Any, pose: np.ndarray) -> tuple[float, float]:
    """One fixed input sequence (and the controller's nominal one), rolled out and scored by
    sidestep and by pytorch-mppi (float64): the largest state and relative cost differences."""
    T = c.params.time_steps
    t = np.arange(T) * DT
    u = np.stack([0.5 + 0.3 * np.sin(2 * t), 1.5 * np.sin(3 * t)], axis=1)
    traj = c.rollout(pose, u[None])
    S = c.scores(traj, u[None], (u - c.u_nom)[None])[0][0]
    tp = TorchProblem(torch, torch.float64)
    tp.set_fields(c.cost_fields())
    m = tp.mppi(mppi_cls, 1, T)
    m.U = torch.tensor(c.u_nom, dtype=torch.float64)
    m.state = torch.tensor(pose, dtype=torch.float64)
    ut = torch.tensor(u[None], dtype=torch.float64)
    cost, states, _ = m._compute_rollout_costs(ut)
    cost = cost + (m.U * m._compute_action_cost(ut - m.U)).sum(dim=(1, 2))
    dx = float(np.abs(states[0, 0].numpy() - traj[0, 1:]).max())
    return dx, abs(float(cost[0]) - S) / abs(S)


def torch_drive(torch: Any, mppi_cls: Any, fields: Any, sim: Any, K: int, T: int) -> tuple:
    """pytorch-mppi iterated on the scene from the start, on the cost fields given, the robot
    moved by the simulator's unicycle: (reached, steps, least clearance to the discs (m))."""
    agent = sim.agents[0]
    tp = TorchProblem(torch, torch.float32)
    tp.set_fields(fields)
    m = tp.mppi(mppi_cls, K, T)
    x = np.array(SCENE["agents"][0]["start"], dtype=float)
    goal = np.asarray(agent.goal, dtype=float)
    discs = [o["circle"] for o in SCENE["world"]["obstacles"]]
    least = np.inf
    n = int(SCENE["sim"]["t_max"] / DT)
    for k in range(n):
        u = m.command(torch.tensor(x, dtype=torch.float32)).double().numpy()
        x = agent.dynamics.step(x, u, DT)
        for d in discs:
            gap = np.hypot(*(x[:2] - d["center"])) - d["radius"] - agent.radius
            least = min(least, gap)
        if np.hypot(*(x[:2] - goal)) <= agent.goal_tolerance:
            return True, k + 1, least
    return False, n, least


def lockstep(torch: Any, mppi_cls: Any, K: int, T: int, steps: int, warm: int) -> dict:
    """sidestep's controller on one thread in the simulator's closed loop and, at each state it
    saw, one step of pytorch-mppi with one thread on the same cost fields, in turn; then
    pytorch-mppi with every core over the same states and fields, and last sidestep with every
    core (``threads = 0``) over the same closed loop again (the same states: the result does not
    depend on the threads), each after the other so that one's pool of threads does not share
    the cores with the others. Times in ms, the warm-up steps left out."""
    cores = os.cpu_count() or 1
    tp = TorchProblem(torch, torch.float32)
    one, many = f"torch {1} thread", f"torch {cores} threads"
    side_one, side_many = "sidestep 1 thread", f"sidestep {cores} threads"
    ms: dict[str, list[float]] = {side_one: [], one: [], many: [], side_many: []}
    seen = []
    torch.manual_seed(0)
    torch.set_num_threads(1)
    m = tp.mppi(mppi_cls, K, T)
    sim = parse(SCENE).simulator(controller="mppi", params=sidestep_params(K, T), seed=0)
    c = sim.agents[0].controller.inner
    for k in range(warm + steps):
        if sim.done:
            break
        x = torch.tensor(sim.tracks[0].x[:3].copy(), dtype=torch.float32)
        sim.step()
        fields = c.cost_fields()
        seen.append((x, fields))
        tp.set_fields(fields)
        t0 = time.perf_counter()
        m.command(x)
        dt = time.perf_counter() - t0
        if k >= warm:
            ms[side_one].append(sim.tracks[0].ct[-1] * 1e3)
            ms[one].append(dt * 1e3)
    torch.set_num_threads(cores)
    m = tp.mppi(mppi_cls, K, T)
    for k, (x, fields) in enumerate(seen):
        tp.set_fields(fields)
        t0 = time.perf_counter()
        m.command(x)
        if k >= warm:
            ms[many].append((time.perf_counter() - t0) * 1e3)
    torch.set_num_threads(1)
    sim = parse(SCENE).simulator(
        controller="mppi", params=sidestep_params(K, T) | {"threads": 0}, seed=0
    )
    for k in range(len(seen)):
        if sim.done:
            break
        sim.step()
        if k >= warm:
            ms[side_many].append(sim.tracks[0].ct[-1] * 1e3)
    return {name: np.array(v) for name, v in ms.items()}


def alone(K: int, T: int, steps: int, warm: int) -> tuple[np.ndarray, np.ndarray]:
    """sidestep's step alone in the same closed loop (no pytorch-mppi, the controller's default
    threads): the wall time (the simulator's) and the process's CPU time per step (ms), the
    warm-up steps left out; to compare one version of sidestep with another in one window."""
    sim = parse(SCENE).simulator(controller="mppi", params=sidestep_params(K, T), seed=0)
    law = sim.agents[0].controller.inner
    inner = law.compute
    cpu: list[float] = []

    def timed(obs: Any) -> Any:
        c0 = time.process_time()
        out = inner(obs)
        cpu.append((time.process_time() - c0) * 1e3)
        return out

    law.compute = timed
    wall = []
    for _ in range(warm + steps):
        if sim.done:
            break
        sim.step()
        wall.append(sim.tracks[0].ct[-1] * 1e3)
    return np.array(wall[warm:]), np.array(cpu[warm:])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=60, help="timed steps per configuration")
    ap.add_argument("--warm", type=int, default=5, help="steps left out first (warm-up)")
    ap.add_argument(
        "--alone",
        action="store_true",
        help="time sidestep's step alone (no pytorch-mppi, nothing recorded)",
    )
    a = ap.parse_args()
    if a.alone:
        for K, T in ((2000, 56), (500, 56)):
            wall, cpu = alone(K, T, a.steps, a.warm)
            print(
                f"sidestep alone, K = {K}, T = {T}: wall median {np.median(wall):.2f} ms "
                f"(p95 {np.percentile(wall, 95):.2f}), CPU median {np.median(cpu):.2f} ms, "
                f"{len(wall)} steps, load {os.getloadavg()[0]:.1f}"
            )
        return
    import torch
    from pytorch_mppi import MPPI as TorchMPPI

    load0 = os.getloadavg()
    cores = os.cpu_count() or 1
    jit = compiled("sidestep.controllers.mpc._mppi_jit") is not None
    kernels = "numba kernels" if jit else "numpy (no numba)"
    print(
        f"torch {torch.__version__}, pytorch-mppi {_version('pytorch-mppi')}, "
        f"{cores} cores; sidestep with {kernels}"
    )

    # 1. the same problem: one fixed sequence evaluated by both
    sim = parse(SCENE).simulator(controller="mppi", params=sidestep_params(2000, 56), seed=0)
    for _ in range(10):
        sim.step()
    c = sim.agents[0].controller.inner
    dx, dS = agreement(torch, TorchMPPI, c, sim.tracks[0].x[:3].copy())
    same = dx < 1e-9 and dS < 1e-6
    print(f"same problem: rollout max |Δx| {dx:.1e} m, cost relative difference {dS:.1e}: {same}")
    assert same, "sidestep and pytorch-mppi do not evaluate the same problem"

    # 2. both drive the robot to the goal when iterated (pytorch-mppi on one thread: quicker here)
    torch.set_num_threads(1)
    sim = parse(SCENE).simulator(controller="mppi", params=sidestep_params(2000, 56), seed=0)
    ep = sim.run()[0]
    fields = sim.agents[0].controller.inner.cost_fields()
    reached, n, least = torch_drive(torch, TorchMPPI, fields, sim, 2000, 56)
    print(
        f"to the goal: sidestep {ep.status} in {ep.metrics()['time_to_goal']:.2f} s, "
        f"pytorch-mppi {'reached' if reached else 'not reached'} in {n * DT:.2f} s "
        f"(least clearance {least:.3f} m)"
    )

    # 3. time per step, on the same states
    rows, out = [], []
    for K, T in ((2000, 56), (500, 56)):
        ms = lockstep(torch, TorchMPPI, K, T, a.steps, a.warm)
        sides = [n_ for n_ in ms if n_.startswith("sidestep")]
        side_name = min(sides, key=lambda n_: float(np.median(ms[n_])))
        side = float(np.median(ms[side_name]))
        best_torch = min(float(np.median(v)) for n_, v in ms.items() if n_.startswith("torch"))
        for name, v in ms.items():
            med = float(np.median(v))
            rows.append(
                {
                    "K × T": f"{K} × {T}",
                    "what": name,
                    "median ms": med,
                    "p95 ms": float(np.percentile(v, 95)),
                    "steps": len(v),
                    "torch / sidestep": med / side,
                }
            )
        ratio = best_torch / side
        out.append(
            row(
                f"`mppi` step beside pytorch-mppi, K = {K}, T = {T}",
                f"{side:.1f} ms (p95 {np.percentile(ms[side_name], 95):.1f}; {side_name[9:]})",
                f"pytorch-mppi {best_torch:.1f} ms (its faster thread count): {ratio:.1f}x",
                ">= 3x faster",
                ms=side,
                torch_ms=best_torch,
                ratio=ratio,
                sidestep_threads=int(side_name.split()[1]),
            )
        )
    print(format_table(rows))
    print(f"threads: {cores} (this machine's cores) and 1, each; sidestep with {kernels}")
    for r in out:
        print(f"{r['what']}: sidestep {r['figure']}; {r['baseline']} (target {r['target']})")
    print("\nNavigation2's MPPI controller, published by Navigation2, not measured here:")
    for what, fig, src in NAV2:
        print(f"  {what}: {fig}  ({src})")
    k2000 = out[0]["values"]["ms"]
    print(f"  sidestep here, K = 2000, T = 56: {k2000:.1f} ms a step ({1e3 / k2000:.0f} Hz)")
    record(
        "mppi_torch",
        out,
        "python benchmarks/bench_mppi_torch.py",
        load0,
        note=(
            "pytorch-mppi on the same problem (unicycle, K, T, σ, λ, bounds, cost fields) and the "
            "same states, CPU; sidestep with "
            + kernels
            + "; the faster of each on 1 thread and on every core (sidestep's threads, "
            "pytorch-mppi's torch.set_num_threads); "
            "Navigation2 publishes 50+ Hz (its README) and 100+ Hz (docs.nav2.org) on a 4th-gen "
            "i5 for its own controller, not measured here"
        ),
        table=rows,
        agreement={"max_state_m": dx, "cost_rel": dS},
        to_goal={"sidestep": ep.status, "pytorch_mppi": "reached" if reached else "not reached"},
        nav2_published=[{"what": w, "figure": f, "source": s} for w, f, s in NAV2],
    )


def _version(dist: str) -> str:
    from importlib.metadata import version

    return version(dist)


if __name__ == "__main__":
    main()
