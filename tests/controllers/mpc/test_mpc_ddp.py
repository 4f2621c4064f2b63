"""The Riccati–Newton solver of the potential-field MPC (``solver: ddp``): its step is the exact
projected Newton step of the single-shooting problem, it reaches the optimum IPOPT reaches, it
leaves saddle points, and the disc slots it drops cannot change the solution."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

ca = pytest.importorskip("casadi")

import sidestep  # noqa: E402
from sidestep.controllers import make  # noqa: E402
from sidestep.controllers.base import Observation  # noqa: E402
from sidestep.robot.dynamics import RobotModel, Unicycle  # noqa: E402
from sidestep.sensors.range import Proximity  # noqa: E402


@pytest.fixture(scope="module")
def forest_problems():
    """Observations of the closed loop of forest seed 0 (every 4th of the first 120 steps)."""
    sc = sidestep.load("forest")
    sim = sc.simulator(controller="mpc", params={"horizon": 6}, seed=0)
    out = []
    for i in range(120):
        if sim.done:
            break
        tr = sim.tracks[0]
        if i % 4 == 0:
            prox = sim.agents[0].sensors["proximity"].measure(sim.world, tr.x, sim.t)
            out.append(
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
    return out, sim.agents[0].model


def _recorded_solves(c, obs_list):
    """Run the controller over obs_list and keep every solve's inputs: (ocp, u_guess, par, lo, hi)."""
    calls = []
    solve = c._solve

    def record(ocp, x_hat, u_guess, par, lo, hi, lam0):
        calls.append((ocp, u_guess.copy(), par.copy(), lo.copy(), hi.copy()))
        return solve(ocp, x_hat, u_guess, par, lo, hi, lam0)

    c._solve = record
    for o in obs_list:
        c.compute(o)
    c._solve = solve
    return calls


def _exact_reduced(ddp, n_par):
    """V(U, par) of the single-shooting problem, its gradient and Hessian by CasADi's AD (one
    function per solver, differentiated once)."""
    N = ddp.shape.horizon
    U = ca.SX.sym("U", 2, N)
    P = ca.SX.sym("par", n_par)
    J = ddp._trial(
        U,
        ca.DM.zeros(2, N),
        ca.DM.zeros(2, 5 * N),
        ca.DM.zeros(3, N + 1),
        P,
        [-1e9, -1e9],
        [1e9, 1e9],
        0,
        ca.DM.inf(2, N),  # no bound on the input rate
    )[1]
    u = ca.vec(U)
    return ca.Function("V", [U, P], [J, ca.gradient(J, u), ca.hessian(J, u)[0]])


@pytest.mark.parametrize("horizon, step", [(6, 0.4), (12, 0.2)])
def test_the_step_is_the_projected_newton_step(forest_problems, horizon: int, step: float) -> None:
    """δU of the backward pass (the forward pass at a vanishing step length) equals the Newton
    step of the exact reduced Hessian in the inputs off their bounds; the gradient is V's.

    Points: for each of the 30 closed-loop problems, the warm start and the first two iterates,
    and two points near the solver's solution (its turn rates moved by N(0, 0.2²) rad/s), with
    the turn-rate bounds widened to ±50 rad/s so that the speeds meet their bounds and the turn
    rates (nearly) never do (a point with a turn rate at its bound is left out). Newton's
    step is defined where the free block of the reduced Hessian is positive definite; the
    forest's repulsion makes it indefinite at about half of the points (there the
    backward pass mirrors the negative curvature: a different step, left to the saddle test).
    At least a third of all the points must be such points, and at least 80 % of those must be
    compared, the rest being where the full Newton step, or the stage-wise box QP's, meets a
    speed bound (projected differently by the two)."""
    obs_list, robot = forest_problems
    rng = np.random.default_rng(0)
    c = make("mpc", horizon=horizon, step=step, restarts=False, solver="ddp")
    c.reset(obs_list[0].goal, robot)
    points = []
    for ddp, U0, par, lo, hi in _recorded_solves(c, obs_list):
        lo, hi = np.array([lo[0], -50.0]), np.array([hi[0], 50.0])
        near = [U0]
        for i in (1, 2):
            w = ddp.solve(U0, par, lo, hi, i, 1e-12).w
            near.append(np.array([w[ddp.u_index(k)] for k in range(horizon)]))
        w = ddp.solve(U0, par, lo, hi, 100, 1e-9).w
        best = np.array([w[ddp.u_index(k)] for k in range(horizon)])
        near += [best + rng.normal(size=best.shape) * [0.0, 0.2] for _ in range(2)]
        points.append((ddp, par, lo, hi, near))
    n_points = sum(len(p[-1]) for p in points)
    defined = compared = 0
    exact = {}
    for ddp, par, lo, hi, near in points:
        V = exact.get(id(ddp)) or exact.setdefault(id(ddp), _exact_reduced(ddp, len(par)))
        for U0 in near:
            ws = ddp._workspace()
            ws.U[:], ws.par[:], ws.lo[:], ws.hi[:], ws.mu[0] = U0.ravel(), par, lo, hi, 0.0
            ws.backward()
            J, g, H = (np.array(a) for a in V(U0.T, par))
            g, H = g.ravel(), np.array(H)
            u, lov, hiv = U0.ravel(), np.tile(lo, horizon), np.tile(hi, horizon)
            assert J.item() == pytest.approx(ws.J0[0], rel=1e-12)
            pg = np.abs(np.clip(u - g, lov, hiv) - u).max()
            assert ws.pg[0] == pytest.approx(pg, rel=1e-8, abs=1e-12)
            if np.any((u[1::2] <= lov[1::2] + 1e-9) | (u[1::2] >= hiv[1::2] - 1e-9)):
                continue  # a turn rate at its bound: the stage-wise box QP may free it, Newton not
            active = ((u <= lov + 1e-9) & (g > 0)) | ((u >= hiv - 1e-9) & (g < 0))
            free = ~active
            Hf = H[np.ix_(free, free)]
            if np.linalg.eigvalsh(Hf).min() <= 1e-6 or ws.curv.min() <= 0:
                continue  # Newton's step is only defined where the free block is positive definite
            defined += 1
            newton = np.zeros_like(u)
            newton[free] = -np.linalg.solve(Hf, g[free])
            if np.any((u + newton < lov - 1e-9) | (u + newton > hiv + 1e-9)):
                continue  # the full step would hit a speed bound
            if np.any(((u + ws.k <= lov + 1e-9) | (u + ws.k >= hiv - 1e-9)) & free):
                continue  # the box QP clamps a feed-forward step at a bound (control-limited DDP)
            ws.alpha[0] = 1e-7
            ws.forward()
            step_dir = (ws.Un - u) / 1e-7
            held = (np.abs(step_dir) < 1e-9) & ((u <= lov + 1e-9) | (u >= hiv - 1e-9))
            if np.any(held != active):
                continue  # the stage-wise box QP holds another set of inputs at their bounds
            assert np.allclose(step_dir, newton, atol=1e-4 * (1 + np.abs(newton).max())), (
                step_dir,
                newton,
            )
            compared += 1
    assert n_points == 5 * len(obs_list)
    assert defined >= n_points / 3, (defined, n_points)
    assert compared >= 0.8 * defined, (compared, defined)


def test_it_reaches_the_optimum_ipopt_reaches(forest_problems) -> None:
    """From the same warm starts, ddp converges (projected gradient below tol, inputs in the
    box) to IPOPT's cost or lower on all but a few problems: the problem is not convex, and
    the two methods may settle in different local minima."""
    obs_list, robot = forest_problems
    c = make("mpc", horizon=6, restarts=False, solver="ddp")
    c.reset(obs_list[0].goal, robot)
    ip = make("mpc", horizon=6, restarts=False, solver="ipopt")
    ip.reset(obs_list[0].goal, robot)
    costs = []
    for ddp, U0, par, lo, hi in _recorded_solves(c, obs_list):
        res = ddp.solve(U0, par, lo, hi, 100, 1e-6)
        ok, status, w, f, terms, rho = res.ok, res.status, res.w, res.cost, res.terms, res.clearance
        assert ok and status == "success"
        assert f == pytest.approx(sum(terms), rel=1e-12)
        # the least clearance is that of the chord points at which the cost is charged
        M, S = ddp.shape.n_obstacles, ddp.shape.substeps
        xs = np.array([w[ddp.x_index(k)][:2] for k in range(7)])
        t = np.arange(1, S + 1)[:, None, None] / S
        pts = (xs[:-1] + t * (xs[1:] - xs[:-1])).reshape(-1, 2)
        q, r = par[7 : 7 + 2 * M].reshape(M, 2), par[7 + 2 * M : 7 + 3 * M]
        gap = np.sqrt(((pts[:, None, :] - q[None]) ** 2).sum(axis=2) + 1e-9) - r
        assert rho == pytest.approx(gap.min(), abs=1e-12)
        U = np.array([w[ddp.u_index(k)] for k in range(6)])
        assert np.all(lo - 1e-12 <= U) and np.all(hi + 1e-12 >= U)
        ocp_ip = ip._ocp()
        par_ip = _widen(par, ddp.shape.n_obstacles, ocp_ip.shape.n_obstacles)
        r = ip._solve(ocp_ip, par[:3], U0, par_ip, lo, hi, None)
        assert r.ok
        costs.append((f, r.cost))
    f_ddp, f_ip = np.array(costs).T
    as_good = f_ddp <= f_ip + 1e-6 * (1 + np.abs(f_ip))
    assert as_good.mean() >= 0.9, np.column_stack([f_ddp, f_ip])[~as_good]


def _widen(par: np.ndarray, m_from: int, m_to: int) -> np.ndarray:
    """The parameter vector of m_from disc slots as one of m_to slots (the extra ones far away)."""
    head, q, r, rest = (
        par[:7],
        par[7 : 7 + 2 * m_from],
        par[7 + 2 * m_from : 7 + 3 * m_from],
        par[7 + 3 * m_from :],
    )
    far = par[:2] + 1e4
    q2 = np.concatenate([q, np.tile(far, m_to - m_from)])
    r2 = np.concatenate([r, np.full(m_to - m_from, r[-1] if len(r) else 0.15)])
    return np.concatenate([head, q2, r2, rest])


def test_dropped_disc_slots_change_nothing(forest_problems) -> None:
    """The discs beyond ρ_0 + reach that the slot count leaves out do not change the plan: each
    problem solved with fewer slots gives the plan of the same problem with all 24."""
    obs_list, robot = forest_problems
    # memory 0: the readings are 4 steps apart, and the remembered points of past readings
    # would fill most slots in the forest; the slot count is what is tested here
    c = make("mpc", horizon=6, restarts=False, solver="ddp", memory=0.0)
    c.reset(obs_list[0].goal, robot)
    full = c._ocp(24)
    seen = []
    for ddp, U0, par, lo, hi in _recorded_solves(c, obs_list):
        seen.append(ddp.shape.n_obstacles)
        if ddp.shape.n_obstacles == 24:
            continue
        a = ddp.solve(U0, par, lo, hi, 100, 1e-9)
        b = full.solve(U0, _widen(par, ddp.shape.n_obstacles, 24), lo, hi, 100, 1e-9)
        assert a.ok and b.ok
        assert np.allclose(a.w, b.w, atol=1e-8) and a.cost == pytest.approx(b.cost, rel=1e-12)
    # a comparison is made on every problem that dropped slots: at least a third of them
    assert sum(m < 24 for m in seen) >= len(seen) / 3, seen


def test_a_saddle_point_is_left() -> None:
    """A disc dead ahead on the straight line to the goal: the straight plan is stationary by
    symmetry with negative curvature in ω; the solver turns off it to a cheaper plan."""
    c = make("mpc", horizon=6, restarts=False, solver="ddp")
    goal = np.array([4.0, 0.0])
    c.reset(goal, RobotModel(Unicycle(), radius=0.15))
    prox = Proximity(np.array([[1.2, 0.0]]), np.array([1.2]), np.array([0]))
    obs = Observation(
        t=0.0, pose=np.zeros(3), velocity=np.array([0.5, 0.0]), goal=goal, dt=0.05, proximity=prox
    )
    c.compute(obs)
    assert c.info.success and c.info.status == "success"
    w = c.info.inputs[:, 1]
    assert np.abs(w).max() > 0.1  # it turned
    assert np.abs(c.info.predicted[:, 1]).max() > 0.2  # and passes beside the disc
    # the straight plan at full speed, the stationary point it left, costs more
    straight = make("mpc", horizon=6, restarts=False, solver="ddp", omega_max=1e-9)
    straight.reset(goal, RobotModel(Unicycle(), radius=0.15))
    straight.compute(obs)
    assert sum(c.info.cost.values()) < sum(straight.info.cost.values()) - 1e-3


def test_jit_compiles_the_same_functions(tmp_path, monkeypatch) -> None:
    """jit: the compiled functions give the interpreted ones' plan; without a compiler the
    solver warns and stays interpreted."""
    import shutil

    from sidestep.controllers.mpc import ddp as _mpc_ddp
    from sidestep.controllers.mpc import problem as _mpc_ocp

    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path))
    shape = _mpc_ocp.OcpShape(3, 0.4, 8, "unicycle", "exact", "cost", "ddp", 100, 1e-6, 3, 0, 8)
    rng = np.random.default_rng(3)
    par = np.concatenate(
        [
            [0, 0, 0.2],
            [3, 0.4],
            [0.5, 0],
            rng.uniform(0.5, 2.5, 16),
            np.full(8, 0.2),
            [0.5, 1, 0.5, 1, 0.01, 0.01, 0.05, 0.02, 0, 0, 0, 1],
        ]
    )
    lo, hi, U0 = np.array([0.0, -2.0]), np.array([1.0, 2.0]), np.tile([0.5, 0.0], (3, 1))
    vm = _mpc_ddp.Ddp(shape).solve(U0, par, lo, hi, 100, 1e-9)
    if shutil.which("cc") or shutil.which("gcc"):
        jit_shape = dataclasses.replace(shape, jit=True)
        compiled = _mpc_ddp.Ddp(jit_shape)
        assert "external" in compiled._direction.class_name().lower() or list(
            tmp_path.glob("ddp_*.so")
        )
        r = compiled.solve(U0, par, lo, hi, 100, 1e-9)
        assert r.status == vm.status and np.allclose(r.w, vm.w, atol=1e-12)
    monkeypatch.setenv("CC", str(tmp_path / "no-such-compiler"))
    monkeypatch.setenv("SIDESTEP_CACHE", str(tmp_path / "empty"))
    with pytest.warns(RuntimeWarning, match="jit"):
        fallback = _mpc_ddp.Ddp(dataclasses.replace(shape, jit=True))
    assert np.allclose(fallback.solve(U0, par, lo, hi, 100, 1e-9).w, vm.w, atol=1e-12)


@pytest.mark.parametrize(
    "scenario, obstacles",
    [
        ("corridor", "map"),
        ("corridor", "scan"),
        ("crossing", "proximity"),
        ("pf_trap_wall", "proximity"),
    ],
)
def test_ddp_drives_the_robot_with_every_obstacle_source(scenario: str, obstacles: str) -> None:
    """Known polygons and circles, discs at range returns, closest points: reached, no contact,
    no solver failure."""
    known = "world" if obstacles == "map" else None
    ep = sidestep.load(scenario).run(
        controller="mpc", params={"solver": "ddp", "obstacles": obstacles}, prior_map=known
    )[0]
    m = ep.metrics()
    assert ep.status == "reached", ep.reason
    assert m["min_clearance"] > 0 and m["mpc_failures"] == 0
