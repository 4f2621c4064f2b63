"""Solve time of the potential-field MPC per step, for every solver it can use: warm start (the
shifted previous plan and multipliers) beside a cold start (a fresh straight-line guess, no
duals) of the same problems, N = 6 (h = 0.4 s) and N = 20 (h = 0.12 s). Targets on one core:
≤ 2 ms at N = 6, ≤ 4 ms at N = 20 (warm median).

    PYTHONPATH=src python benchmarks/bench_mpc.py [--steps 80] [--quick] [--only ipopt ddp]

Where the run has both ``ipopt`` and ``ddp``, their figures go to
``benchmarks/results/mpc.json`` (``_results.record``), the README's performance table's rows.

Besides the wall-clock medians, each call's CPU time (the thread's) is taken: on a loaded
machine a call that is preempted counts its wait in the wall clock only, so the ratio of the
CPU medians, ``vs ipopt (cpu)``, is the steadier figure. Target of ``ddp`` with the defaults:
at least 20x IPOPT (default options) at N = 20.

The problems are the closed loop of ``forest`` seed 0: the run is recorded once and every step's
observation is solved again by every variant. Variants: IPOPT with the options used before the
warm-start tuning (the baseline), ``ddp`` (Newton by a Riccati recursion) with its generated
functions interpreted by CasADi's virtual machine (``jit: false``) and with the defaults a user
gets (compiled where a C compiler is found, the library cached on disk; each variant runs the
problems once before the timed pass, so that compiling and building are not timed), IPOPT as
configured by default, IPOPT at tol 1e-4, fatrop (structure detected), and CasADi's
``sqpmethod`` on its QP solvers qrqp, OSQP and qpOASES (exact Hessian, regularised; at most 30
iterations so that the run stays short). A second
table splits an IPOPT call into its per-call setup (the call held to 0 iterations) and its
iterations, each beside the time spent in function evaluations.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
if hasattr(os, "sched_setaffinity"):  # one core
    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})

import numpy as np
from _results import record, row

import sidestep
from sidestep.controllers import make
from sidestep.controllers.base import Observation
from sidestep.controllers.mpc import ipopt
from sidestep.sim.metrics import format_table


def observations(steps: int) -> tuple[list[Observation], object]:
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mpc", params={"horizon": 6}, seed=0)
    obs_list: list[Observation] = []
    for _ in range(steps):
        if sim.done:
            break
        tr = sim.tracks[0]
        prox = sim.agents[0].sensors["proximity"].measure(sim.world, tr.x, sim.t)
        obs_list.append(
            Observation(
                t=sim.t,
                pose=tr.x.copy(),
                velocity=tr.vw.copy(),
                goal=sim.agents[0].goal.copy(),
                dt=sim.config.dt,
                proximity=prox,
            )
        )
        sim.step()
    return obs_list, sim.agents[0].model


# the IPOPT options before the warm-start tuning (the baseline of the table)
PREVIOUS_IPOPT = (
    ("mu_init", 1e-2),
    ("acceptable_tol", 1e-4),
    ("acceptable_iter", 15),
    ("warm_start_bound_push", 1e-3),
    ("warm_start_mult_bound_push", 1e-3),
    ("warm_start_slack_bound_push", 1e-3),
)
VARIANTS = (  # name, controller parameters, solver option overrides
    ("ipopt, previous options", {"solver": "ipopt"}, PREVIOUS_IPOPT),
    ("ddp, interpreted", {"solver": "ddp", "jit": False}, ()),
    ("ddp", {"solver": "ddp"}, ()),  # the defaults: compiled where a C compiler is found
    ("ipopt", {"solver": "ipopt"}, ()),
    ("ipopt, tol 1e-4", {"solver": "ipopt", "tol": 1e-4}, ()),
    ("fatrop", {"solver": "fatrop"}, ()),
    ("sqpmethod + qrqp", {"solver": "sqp_qrqp", "max_iter": 30}, ()),
    ("sqpmethod + osqp", {"solver": "sqp_osqp", "max_iter": 30}, ()),
    ("sqpmethod + qpoases", {"solver": "sqp_qpoases", "max_iter": 30}, ()),
)


def measure(obs_list: list[Observation], robot, params: dict, options: tuple, warm: bool) -> tuple:
    """Per-call times (ms), failures and mean iterations of one variant."""
    c = make("mpc", {**params, "restarts": False})
    if options:  # the same problem, the solver's options overridden
        build = c._ocp
        c._ocp = lambda n_slots=None: ipopt.get(
            dataclasses.replace(build(n_slots).shape, options=options)
        )
    c.reset(obs_list[0].goal, robot)
    for o in obs_list:  # builds the solvers (ddp: one per number of disc slots in use)
        c.compute(o)
    c.reset(obs_list[0].goal, robot)
    times, cpu, failures, iters = [], [], 0, 0
    for o in obs_list:
        if not warm:
            c._plan_u, c._lam = None, None  # a cold start: no previous plan, no duals
        t0, c0 = time.perf_counter(), time.thread_time()
        c.compute(o)
        times.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
        failures += not c.info.success
        iters += c.info.iterations
    measure.cpu = np.array(cpu) * 1e3  # type: ignore[attr-defined]
    return np.array(times) * 1e3, failures, iters / len(obs_list)


def anatomy(obs_list: list[Observation], robot, n: int, step: float) -> dict:
    """Where an IPOPT call's time goes: the same warm-started problems solved with at most 0
    iterations (IPOPT's per-call setup and the first evaluations) and to convergence, each
    beside the time its function evaluations took (CasADi's ``t_wall_nlp_*`` statistics)."""
    c = make("mpc", {"horizon": n, "step": step, "restarts": False, "solver": "ipopt"})
    problems = []
    solve = c._solve

    def record(ocp, x_hat, u_guess, par, lo, hi, lam0):
        w0 = c._pack(ocp, c.predict(x_hat, u_guess), u_guess)
        problems.append((w0, par, *c._box(ocp, lo, hi), lam0))
        return solve(ocp, x_hat, u_guess, par, lo, hi, lam0)

    c._solve = record
    c.reset(obs_list[0].goal, robot)
    for o in obs_list:
        c.compute(o)
    row: dict = {"N": n}
    for label, max_iter in (("0 iterations", 0), ("converged", c.params.max_iter)):
        ocp = ipopt.get(dataclasses.replace(c._ocp().shape, max_iter=max_iter))
        calls, evals, iters = [], [], []
        for w0, par, lbx, ubx, lam0 in problems[1:]:
            args = {"x0": w0, "p": par, "lbx": lbx, "ubx": ubx, "lbg": ocp.lbg, "ubg": ocp.ubg}
            if lam0 is not None:
                args.update(lam_x0=lam0[0], lam_g0=lam0[1])
            t0 = time.perf_counter()
            ocp.solver(**args)
            calls.append(time.perf_counter() - t0)
            st = ocp.solver.stats()
            evals.append(sum(v for k, v in st.items() if k.startswith("t_wall_nlp")))
            iters.append(st["iter_count"])
        row[f"{label}: call ms"] = float(np.median(calls) * 1e3)
        row[f"{label}: evaluations ms"] = float(np.median(evals) * 1e3)
        row[f"{label}: iterations"] = float(np.mean(iters))
    return row


def met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def write_results(rows: list[dict], argv: str, load0: tuple[float, ...]) -> None:
    """The rows of ``ddp`` (the defaults) beside IPOPT (its defaults) at N = 6 and N = 20."""
    out = []
    compiled = bool(make("mpc", solver="ddp")._jit())
    for n, target in ((6, 2.0), (20, 4.0)):
        get = {r["solver"]: r for r in rows if r["N"] == n}
        d, ip = get["ddp"], get["ipopt"]
        wall = ip["warm median ms"] / d["warm median ms"]
        cpu = ip["warm cpu median ms"] / d["warm cpu median ms"]
        interp = get.get("ddp, interpreted")
        goal = (
            f"<= {target:g} ms: {met(d['warm median ms'] <= target)} on wall clock, "
            f"{met(d['warm cpu median ms'] <= target)} on CPU time"
        )
        if n == 20:
            goal += f"; >= 20x IPOPT: {met(wall >= 20)} on wall clock, {met(cpu >= 20)} on CPU time"
        out.append(
            row(
                f"`mpc` warm solve, N = {n}, `solver: ddp` ({'compiled' if compiled else 'interpreted'}: "
                "the defaults), forest seed 0, one core",
                f"{d['warm median ms']:.2f} ms wall clock, {d['warm cpu median ms']:.2f} ms CPU time "
                f"(p95 {d['warm p95 ms']:.1f} ms wall; failures warm/cold {d['failures warm/cold']})",
                f"IPOPT (defaults) {ip['warm median ms']:.1f} ms wall, {ip['warm cpu median ms']:.1f} ms "
                f"CPU: {wall:.1f}x wall clock, {cpu:.1f}x CPU time"
                + (
                    f"; ddp interpreted {interp['warm median ms']:.2f} ms wall, "
                    f"{interp['warm cpu median ms']:.2f} ms CPU"
                    if interp
                    else ""
                ),
                goal,
                ms=d["warm median ms"],
                cpu_ms=d["warm cpu median ms"],
                ipopt_ms=ip["warm median ms"],
                ipopt_cpu_ms=ip["warm cpu median ms"],
                ratio=wall,
                ratio_cpu=cpu,
                compiled=float(compiled),
            )
        )
    record("mpc", out, "python benchmarks/bench_mpc.py" + argv, load0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=80)
    ap.add_argument(
        "--quick", action="store_true", help="the previous IPOPT options, ddp and IPOPT only"
    )
    ap.add_argument("--only", nargs="*", default=None, help="these variants only (by name)")
    a = ap.parse_args()
    load0 = os.getloadavg()
    obs_list, robot = observations(a.steps)
    stdout = os.dup(1)
    os.dup2(
        os.open(os.devnull, os.O_WRONLY), 1
    )  # fatrop and qpOASES print from C, whatever their options
    rows = []
    variants = VARIANTS[:4] if a.quick else VARIANTS
    if a.only:
        variants = tuple(v for v in VARIANTS if v[0] in a.only)
    for n, step in ((6, 0.4), (20, 0.12)):
        base = None
        for name, params, options in variants:
            prm = {"horizon": n, "step": step, **params}
            warm, fw, it = measure(obs_list, robot, prm, options, True)
            cpu = measure.cpu  # type: ignore[attr-defined]
            cold, fc, _ = measure(obs_list, robot, prm, options, False)
            base = np.median(warm) if base is None else base
            target = 2.0 if n == 6 else 4.0
            rows.append(
                {
                    "N": n,
                    "solver": name,
                    "warm median ms": float(np.median(warm)),
                    "warm p95 ms": float(np.percentile(warm, 95)),
                    "warm cpu median ms": float(np.median(cpu)),
                    "cold median ms": float(np.median(cold)),
                    "failures warm/cold": f"{fw}/{fc}",
                    "iterations warm": it,
                    "vs previous": f"{base / np.median(warm):.2f}x",
                    "target ms": target,
                    "meets": bool(np.median(warm) <= target and fw == 0),
                }
            )
        ref = next((r for r in rows if r["N"] == n and r["solver"] == "ipopt"), None)
        for r in rows:
            if r["N"] == n and ref is not None:
                r["vs ipopt"] = f"{ref['warm median ms'] / r['warm median ms']:.1f}x"
                r["vs ipopt (cpu)"] = f"{ref['warm cpu median ms'] / r['warm cpu median ms']:.1f}x"
    sys.stdout.flush()
    os.dup2(stdout, 1)
    print(
        f"potential-field MPC, {len(obs_list)} closed-loop problems of forest seed 0 "
        "(per call, incl. setup; one core)"
    )
    print(format_table(rows))
    ddp20 = next((r for r in rows if r["N"] == 20 and r["solver"] == "ddp"), None)
    ipopt20 = next((r for r in rows if r["N"] == 20 and r["solver"] == "ipopt"), None)
    if ddp20 and ipopt20:
        wall = ipopt20["warm median ms"] / ddp20["warm median ms"]
        cpu = ipopt20["warm cpu median ms"] / ddp20["warm cpu median ms"]
        print(
            f"\nN = 20, ddp with the defaults (compiled: {make('mpc', solver='ddp')._jit()}): "
            f"{ddp20['warm median ms']:.2f} ms vs IPOPT {ipopt20['warm median ms']:.2f} ms, "
            f"{wall:.1f}x (CPU time {cpu:.1f}x); target >= 20x: {'met' if min(wall, cpu) >= 20 else 'NOT met'}; "
            f"load average {os.getloadavg()[0]:.2f}"
        )
        argv = (
            (f" --steps {a.steps}" if a.steps != 80 else "")
            + (" --quick" if a.quick else "")
            + (" --only " + " ".join(f"'{v}'" if " " in v else v for v in a.only) if a.only else "")
        )
        write_results(rows, argv, load0)
    if a.quick or a.only:
        return
    print("\nIPOPT (default) per call, the same warm-started problems: setup vs iterations")
    print(format_table([anatomy(obs_list, robot, n, step) for n, step in ((6, 0.4), (20, 0.12))]))


if __name__ == "__main__":
    main()
