"""Critics as parameters: the window family's critics (Fox, Burgard & Thrun 1997) and MPPI's
cost terms (Williams et al. 2017) named, weighed and switched in the parameters, every
registered critic against its contract, a user's critic by ``package.module:Class``, and the
defaults' commands bit for bit as before."""

from __future__ import annotations

import sys
import textwrap

import numpy as np
import pytest

import sidestep
from sidestep.controllers import make
from sidestep.controllers.mpc.mppi_costs import (
    MPPI_COSTS,
    RolloutContext,
    StateCost,
    tabulate,
)
from sidestep.controllers.window.critics import WINDOW_CRITICS
from sidestep.core.errors import ParameterError
from sidestep.core.params import overrides_from
from sidestep.perception import MovingObstacles
from sidestep.robot.dynamics import RobotModel

# Commands (every 5th of the first 40 steps, seed 0, t_max 2 s) recorded by running the code
# of main before the critics became parameters (the critic objects carried their weights):
#   ep, = sidestep.load(scenario).run(controller=c, seed=0, params=p, sim={"t_max": 2.0})
#   ep.u[::5]
BEFORE = {
    ("dwa", "mitjans_bug"): [
        [0.1, 0.2],
        [0.6, 0.31794871794871804],
        [1.0, 0.3948717948717949],
        [1.0, 0.31794871794871826],
        [1.0, 0.25128205128205167],
        [1.0, 0.19487179487179523],
        [1.0, 0.1589743589743593],
        [0.9634349030470915, 0.5025641025641028],
    ],
    ("global_dwa", "u_trap"): [
        [0.1, -0.005128205128205138],
        [0.6, -8.326672684688674e-17],
        [1.0, 0.005128205128204971],
        [1.0, -2.220446049250313e-16],
        [1.0, -0.005128205128205415],
        [1.0, -3.608224830031759e-16],
        [1.0, 0.005128205128204694],
        [1.0, -4.996003610813204e-16],
    ],
    ("cvm", "mitjans_bug"): [
        [0.1, 0.2],
        [0.6, 0.7589743589743589],
        [1.0, 0.4666666666666666],
        [1.0, 0.28717948717948716],
        [1.0, 0.1794871794871794],
        [1.0, 0.11282051282051273],
        [1.0, 0.3025641025641025],
        [1.0, 0.9743589743589742],
    ],
    ("mppi", "corridor"): [
        [0.5000000000000001, 1.5707963267948966],
        [0.999863877693771, 0.4031544141910665],
        [0.9553733092747948, -0.981518849816308],
        [0.9827963344928383, -0.12753092853670991],
        [0.9772170050302742, -0.6158020356025635],
        [0.99960671973141, 0.0396371391206837],
        [0.9672345277980395, -0.05187716782290273],
        [0.9997189512042435, 0.03351938435389175],
    ],
}
# the margin of before (none) and its cost's ramp (5 cm): ``clearance`` and ``collision_ramp``
# came later, with defaults of their own
MPPI_SMALL = {"samples": 200, "time_steps": 20, "clearance": 0.0, "collision_ramp": 0.05}


@pytest.mark.parametrize("controller, scenario", list(BEFORE))
def test_the_default_critics_give_the_commands_of_before(controller, scenario):
    """The default critics and weights drive exactly as the code of main did (the commands in
    BEFORE were recorded from it)."""
    params = MPPI_SMALL if controller == "mppi" else {}
    (ep,) = sidestep.load(scenario).run(
        controller=controller, seed=0, params=params, sim={"t_max": 2.0}
    )
    if controller == "mppi":
        # mppi's compiled passes sum a rollout's terms in another order than numpy's einsum:
        # the same commands to float64 rounding, not to the last bit
        np.testing.assert_allclose(ep.u[::5], BEFORE[controller, scenario], rtol=0, atol=1e-12)
    else:
        assert ep.u[::5].tolist() == BEFORE[controller, scenario]


# ---------------------------------------------------------------------- a constructed case
def _step(scenario="corridor", pose=None, **params):
    sc = sidestep.load(scenario)
    a = sc.agents[0]
    pose = a.start.copy() if pose is None else np.asarray(pose, dtype=float)
    obs = sidestep.Observation(
        t=0.0,
        pose=pose,
        velocity=np.array([0.5, 0.0]),
        goal=a.goal,
        dt=0.05,
        scan=a.sensors["scan"].measure(sc.world(), pose),
    )
    c = make("dwa", **params)
    c.reset(a.goal, RobotModel(a.dynamics, a.radius))
    c.compute(obs)
    return c, a.goal, pose


def test_heading_weight_zero_no_longer_turns_toward_the_goal():
    """The robot faces 60° to the right of the goal in the open corridor: with heading it
    turns left toward the goal, with α = 0 (or heading switched off) it does not, and a larger α
    turns it harder."""
    sc = sidestep.load("corridor")
    start, goal = sc.agents[0].start, sc.agents[0].goal
    bearing = np.arctan2(goal[1] - start[1], goal[0] - start[0])
    pose = [start[0], start[1], bearing - np.pi / 3]
    plain, _, _ = _step(pose=pose)
    off, _, _ = _step(pose=pose, alpha=0.0)
    gone, _, _ = _step(pose=pose, critics="dist,velocity")
    strong, _, _ = _step(pose=pose, alpha=5.0)
    w_lo = plain.info.window[2]
    assert plain.info.choice[1] > w_lo + 0.1  # turns left, toward the goal
    assert off.info.choice[1] < plain.info.choice[1] - 0.1
    assert gone.info.choice == off.info.choice and "heading" not in gone.info.scores
    assert strong.info.choice[1] >= plain.info.choice[1]
    assert plain.info.weights == {"heading": 0.5, "dist": 1.0, "velocity": 0.5}


def test_velocity_weight_raises_the_speed_chosen():
    slow, _, _ = _step(gamma=0.0, alpha=2.0)
    fast, _, _ = _step(gamma=5.0, alpha=2.0)
    assert fast.info.choice[0] > slow.info.choice[0]


def test_critics_and_weights_from_the_command_line_and_a_file(tmp_path):
    f = tmp_path / "p.yaml"
    f.write_text("dwa:\n  critics: [heading, velocity]\n  gamma: 2.0\n")
    o = overrides_from(["dwa.alpha=0.8"], str(f))
    c = make("dwa", **o.controller("dwa"))
    assert [k.name for k in c.critics] == ["heading", "velocity"]
    assert c.weights() == {"heading": 0.8, "velocity": 2.0}
    c = make("dwa", **overrides_from(["dwa.critics=heading,dist"], None).controller("dwa"))
    assert c.params.critics == ("heading", "dist")
    c.reweigh("dist", 2.0)
    assert c.params.beta == 2.0 and c.weights()["dist"] == 2.0  # one place: the parameter


def test_an_unknown_critic_names_the_known_ones_and_a_weight_has_one_place():
    with pytest.raises(
        ParameterError,
        match=r"unknown window critic 'clearance' \(known: dist, "
        r"head, heading, nf1, speed, velocity",
    ):
        make("dwa", critics=["heading", "clearance"])
    with pytest.raises(ParameterError, match="unknown mppi critic 'obstacles'.*collision"):
        make("mppi", critics="goal,obstacles")
    with pytest.raises(ParameterError, match="'heading' is the parameter 'alpha'"):
        make("dwa", weights={"heading": 2.0})
    with pytest.raises(ParameterError, match="'goal' is the parameter 'goal_weight'"):
        make("mppi", weights={"goal": 2.0})
    with pytest.raises(ParameterError, match="no critic 'turn_right'"):
        make("dwa", weights={"turn_right": 2.0})
    with pytest.raises(ParameterError, match="named twice"):
        make("dwa", critics="heading,heading")
    with pytest.raises(ParameterError, match="weights"):
        make("dwa", weights={"x": -1.0})


# -------------------------------------------------------------------------- a user's critic
@pytest.fixture
def user_module(tmp_path, monkeypatch):
    (tmp_path / "my_critics.py").write_text(
        textwrap.dedent('''
        import numpy as np
        from sidestep.controllers.window.critics import WindowCritic
        from sidestep.controllers.mpc.mppi_costs import MPPICost

        class TurnRight(WindowCritic):
            """prefer clockwise turns"""
            name = "turn_right"
            weight = 10.0
            def score(self, ctx):
                return -ctx.w

        class Slow(MPPICost):
            """Σ_t v_t: slower rollouts cost less"""
            name = "slow"
            def cost(self, ctx, weight):
                return weight * ctx.u[0].sum(axis=1, dtype=np.float64)

        class NotACritic:
            name = "nope"
    ''')
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "my_critics"
    sys.modules.pop("my_critics", None)


def test_a_users_critic_loads_by_module_and_class(user_module):
    c, _, _ = _step(critics=f"heading,dist,velocity,{user_module}:TurnRight")
    assert [k.name for k in c.critics][-1] == "turn_right"
    assert c.weights()["turn_right"] == 10.0  # the class's own weight, kept in the parameters
    assert c.info.choice[1] == pytest.approx(c.info.window[2])  # turns right, hardest
    c2, _, _ = _step(
        critics=f"heading,dist,velocity,{user_module}:TurnRight", weights={"turn_right": 0.0}
    )
    plain, _, _ = _step()
    assert c2.info.choice == plain.info.choice
    with pytest.raises(ParameterError, match="not a WindowCritic class"):
        make("dwa", critics=f"heading,{user_module}:NotACritic")
    with pytest.raises(ParameterError, match="cannot import"):
        make("dwa", critics="heading,no_such_module_xyz:C")


def test_a_users_mppi_cost_is_weighed_from_weights(user_module):
    sc = sidestep.load("corridor")
    goal = sc.agents[0].goal
    pose = np.array([-4.0, 0.0, 0.0])
    obs = sidestep.Observation(
        t=0.0,
        pose=pose,
        velocity=np.zeros(2),
        goal=goal,
        dt=0.05,
        scan=sc.agents[0].sensors["scan"].measure(sc.world(), pose),
    )
    v = {}
    for w in (0.0, 50.0):
        c = make(
            "mppi",
            **MPPI_SMALL,
            critics=f"goal,terminal,obstacle,collision,{user_module}:Slow",
            weights={"slow": w},
        )
        c.reset(goal, RobotModel(sc.agents[0].dynamics, sc.agents[0].radius))
        v[w] = c.compute(obs)[0]
        assert "slow" in c.info.cost
    assert v[50.0] < v[0.0]


# ------------------------------------------------------------------------------ contracts
def _window_context(controller="dwa", scenario="mitjans_bug"):
    sc = sidestep.load(scenario)
    a = sc.agents[0]
    obs = sidestep.Observation(
        t=0.0,
        pose=a.start.copy(),
        velocity=np.array([0.4, 0.1]),
        goal=a.goal,
        dt=0.05,
        scan=a.sensors["scan"].measure(sc.world(), a.start),
    )
    c = make(controller)
    c.reset(a.goal, RobotModel(a.dynamics, a.radius))
    return c.context(obs)


@pytest.mark.parametrize("name", WINDOW_CRITICS.names())
def test_every_window_critic_keeps_its_contract(name):
    """One score per candidate (v, ω) of the window, finite on the admissible pairs, higher is
    better; normalised, it lies in [0, 1]; the same context gives the same scores."""
    ctx = _window_context("global_dwa" if name == "nf1" else "dwa")
    critic = WINDOW_CRITICS.get(name)()
    s = np.broadcast_to(np.asarray(critic.score(ctx), dtype=float), ctx.v.shape)
    assert s.shape == ctx.v.shape
    assert np.isfinite(s[ctx.admissible]).all()
    assert np.array_equal(s, np.broadcast_to(critic.score(ctx), ctx.v.shape))
    from sidestep.controllers.window.critics import normalised

    n = normalised(s, ctx.admissible, critic.span(ctx))
    assert np.all((n >= 0) & (n <= 1))
    if not critic.normalise:  # already on its scale: Simmons' terms lie in [0, 1]
        assert np.all((s[ctx.admissible] >= 0) & (s[ctx.admissible] <= 1 + 1e-12))


def _rollout_context(K=64, T=20, seed=0):
    rng = np.random.default_rng(seed)
    p = make("mppi", samples=K, time_steps=T).params
    u = rng.normal(0.0, 0.3, (2, K, T)).astype(np.float32) + np.float32(0.5)
    eps = rng.normal(0.0, 0.2, (2, K, T)).astype(np.float32)
    x = np.cumsum(u[0] * 0.05, axis=1, dtype=np.float32)
    y = np.cumsum(u[1] * 0.05, axis=1, dtype=np.float32) - np.float32(0.5)
    # a goal cost and a clearance on a 0.05 m grid over [-1, 3]², with a disc obstacle at (1, 0)
    res, lo, n = 0.05, -1.0, 80
    c = lo + (np.arange(n) + 0.5) * res
    D = np.hypot(c[:, None] - 3.0, c[None, :] - 0.0)
    rho = np.hypot(c[:, None] - 1.0, c[None, :]) - 0.3 - 0.15

    def cell(px, py):
        i = np.clip(((px - lo) / res).astype(int), 0, n - 1)
        j = np.clip(((py - lo) / res).astype(int), 0, n - 1)
        return i * n + j

    moving = MovingObstacles(
        np.array([[1.0, 1.0]]), np.array([0.3]), np.array([[0.0, -0.5]]), np.zeros(0, bool)
    )
    ctx = RolloutContext(
        x,
        y,
        u,
        eps,
        np.array([0.4, 0.0]),
        rng.normal(0, 0.3, (T, 2)),
        p,
        0.15,
        moving,
        goal_cost_at=lambda px, py: D.ravel()[cell(px, py)],
        clearance_at=lambda px, py: rho.ravel()[cell(px, py)],
    )
    return ctx, D, rho, cell


@pytest.mark.parametrize("name", MPPI_COSTS.names())
def test_every_mppi_cost_keeps_its_contract(name):
    """One finite cost per rollout, lower is better, 0 at weight 0, linear in the
    weight, each rollout's cost its own (a subset of the rollouts scores the same); a state
    term's cost at the points is the gather of its tabulated field."""
    ctx, D, rho, cell = _rollout_context()
    term = MPPI_COSTS.get(name)()
    c = term.cost(ctx, 2.0)
    assert c.shape == (ctx.x.shape[0],) and np.issubdtype(c.dtype, np.floating)
    assert np.isfinite(c).all()
    assert np.all(term.cost(ctx, 0.0) == 0)
    assert np.allclose(term.cost(ctx, 4.0), 2 * c)
    sub = slice(3, 17)
    part = RolloutContext(
        ctx.x[sub],
        ctx.y[sub],
        ctx.u[:, sub],
        ctx.eps[:, sub],
        ctx.u_prev,
        ctx.u_nom,
        ctx.params,
        ctx.radius,
        ctx.moving,
        ctx.goal_cost_at,
        ctx.clearance_at,
    )
    assert np.allclose(term.cost(part, 2.0), c[sub])
    if isinstance(term, StateCost):
        stage, terminal = tabulate([(term, 2.0)], D, rho, ctx.params)
        field = terminal if term.terminal else stage
        cells = cell(ctx.x, ctx.y)
        gathered = (
            field.take(cells[:, -1])
            if term.terminal
            else field.take(cells).sum(axis=1, dtype=np.float64)
        )
        assert np.allclose(gathered, c, rtol=1e-5, atol=1e-4)
