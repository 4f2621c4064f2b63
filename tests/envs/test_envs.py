"""The Gymnasium and PettingZoo environments: their API checkers, seeding, ends, rewards, the
vector environment against SyncVectorEnv, and classic controllers driven through them."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
pytest.importorskip("pettingzoo")

from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode, SyncVectorEnv  # noqa: E402

import sidestep.envs  # noqa: E402
from sidestep.cli.app import main  # noqa: E402
from sidestep.core.errors import ParameterError  # noqa: E402
from sidestep.data import barn_train  # noqa: E402
from sidestep.envs import (  # noqa: E402
    ControllerPolicy,
    NavigateEnv,
    NavigateVectorEnv,
    RewardWeights,
)

ROOT = Path(__file__).resolve().parents[2]
BARN = barn_train()


def roll(env, actions, seed):
    obs, info = env.reset(seed=seed)
    out = [(obs, 0.0, False, False, info["status"] if isinstance(info["status"], str) else None)]
    for a in actions:
        obs, r, te, tr, info = env.step(a)
        out.append((obs, r, te, tr, info["status"]))
        if te or tr:
            break
    return out


# ----------------------------------------------------------------------------- the API checks
@pytest.mark.parametrize("options", [{"scenario": "mitjans_bug"}, {}, {"scenario": "crossing"}])
def test_navigate_passes_gymnasiums_env_checker(options):
    env = gymnasium.make("sidestep/Navigate-v0", **options, render_mode="rgb_array")
    check_env(env.unwrapped, skip_render_check=False)


def test_registered_id_makes_the_environment():
    env = gymnasium.make("sidestep/Navigate-v0", scenario="mitjans_bug")
    assert isinstance(env.unwrapped, NavigateEnv)
    code = (
        "import gymnasium; e = gymnasium.make('sidestep.envs:sidestep/Navigate-v0'); "
        "print(type(e.unwrapped).__name__)"
    )
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT / "src")},
    )
    assert r.stdout.strip() == "NavigateEnv", r.stderr


def test_core_import_does_not_import_gymnasium():
    code = "import sidestep, sidestep.cli.app, sys; print('gymnasium' in sys.modules)"
    r = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={"PYTHONPATH": str(ROOT / "src")},
    )
    assert r.stdout.strip() == "False", r.stderr


def test_spaces_are_documented_boxes():
    env = NavigateEnv(scenario="mitjans_bug")
    assert env.observation_space.shape == (72 + 5,)
    assert env.action_space.shape == (2,) and (env.action_space.low == -1).all()
    obs, _ = env.reset(seed=0)
    # the goal (3, 1) seen from (-3, 0) heading -20°: 6.08 m at a bearing of 29.5°
    d, s, c = obs[72:75]
    assert d == pytest.approx(np.hypot(6, 1) / 10, rel=1e-6)
    assert np.arctan2(s, c) == pytest.approx(np.arctan2(1, 6) + np.radians(20), abs=1e-6)
    assert (obs[:72] == 1).all()  # the rectangle is 2.5 m off, beyond the 1.5 m sonar
    for _ in range(20):
        obs, *_ = env.step(np.array([1.0, 0.0], np.float32))
    assert (obs[:72] < 1).any() and obs[75] == pytest.approx(1.0)  # it sees it, at full speed


def test_actions_map_onto_the_robots_limits():
    env = NavigateEnv(scenario="mitjans_bug", robot={"max_speed": 0.5, "max_omega": 1.0})
    u = env.robot.command(np.array([[1, 1], [-1, -1], [0, 0]]))
    assert u.tolist() == [[0.5, 1.0], [0.0, -1.0], [0.25, 0.0]]
    assert np.allclose(env.robot.action(u), [[1, 1], [-1, -1], [0, 0]])
    with pytest.raises(ParameterError, match="robot.max_speedd"):
        NavigateEnv(scenario="mitjans_bug", robot={"max_speedd": 1})
    with pytest.raises(ParameterError, match="sensor.n_beams"):
        NavigateEnv(scenario="mitjans_bug", sensor={"n_beams": 0})


# ------------------------------------------------------------------------- seeds and worlds
def test_the_same_seed_gives_the_same_episode():
    actions = np.random.default_rng(0).uniform(-1, 1, (60, 2)).astype(np.float32)
    a = roll(NavigateEnv(forest=0.3), actions, seed=7)
    b = roll(NavigateEnv(forest=0.3), actions, seed=7)
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert np.array_equal(x[0], y[0]) and x[1:] == y[1:]
    c = roll(NavigateEnv(forest=0.3), actions, seed=8)
    assert not np.array_equal(a[0][0], c[0][0])  # another forest


def test_reset_options_switch_the_world():
    env = NavigateEnv(scenario="mitjans_bug")
    _, info = env.reset(seed=0, options={"scenario": "corridor"})
    assert info["scenario"] == "corridor"
    _, info = env.reset(seed=1)
    assert info["scenario"] == "corridor"
    _, info = env.reset(seed=1, options={"forest": 0.2})
    assert info["scenario"] == "forest_d0.2"
    with pytest.raises(ParameterError, match="unknown key 'scenery'"):
        env.reset(options={"scenery": "mitjans_bug"})
    with pytest.raises(ParameterError, match="swap.*4 agents"):
        env.reset(options={"scenario": "swap"})
    assert env.reset(seed=2)[1]["scenario"] == "forest_d0.2"  # a refused switch changes nothing


def test_barn_worlds_by_index_and_at_random():
    env = NavigateEnv(barn=3, barn_file=BARN)
    from sidestep.bench.suites import barn_scenario

    assert env.reset(seed=0)[1]["scenario"] == barn_scenario(str(BARN.resolve()), 3).name
    assert env.observation_space.shape == (720 + 5,)  # the BARN lidar
    env = NavigateEnv(barn="random", barn_file=BARN)
    names = {env.reset(seed=s)[1]["scenario"] for s in range(6)}
    assert len(names) > 1 and env.reset(seed=4)[1]["scenario"] == env.reset(seed=4)[1]["scenario"]
    with pytest.raises(ParameterError, match="barn: a world index"):
        NavigateEnv(barn=10**6, barn_file=BARN)


# ------------------------------------------------------------------------- ends and rewards
def test_a_collision_terminates_and_reports_the_metrics():
    env = NavigateEnv(scenario="pf_trap_wall")
    _obs, _ = env.reset(seed=0)
    steps = 0
    while True:
        _obs, r, terminated, truncated, info = env.step(np.array([1.0, 0.0], np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert terminated and not truncated and info["status"] == "collided", info["reason"]
    assert r < -5 and "collision" in info["reason"]
    assert info["metrics"]["steps"] == steps and info["metrics"]["status"] == "collided"
    with pytest.raises(RuntimeError, match="ended"):
        env.step(env.action_space.sample())


def test_standing_still_is_truncated_as_stuck():
    env = NavigateEnv(scenario="mitjans_bug", sim={"stuck_window": 1.0})
    env.reset(seed=0)
    for k in range(1000):  # noqa: B007 - the steps are counted below
        _, r, terminated, truncated, info = env.step(np.array([-1.0, 0.0], np.float32))
        if terminated or truncated:
            break
    assert truncated and not terminated and info["status"] == "stuck"
    assert r == pytest.approx(-0.1 * 0.05)  # the time cost alone
    assert k + 1 == 20  # 1 s of 0.05 s steps


def test_the_progress_reward_sums_to_the_distance_gained():
    w = {"progress": 2.0, "time": 0.0, "collision": 0.0, "success": 0.0}
    env = NavigateEnv(scenario="mitjans_bug", reward=w)
    env.reset(seed=0)
    lane = env.lane
    d0 = float(lane.goal_distance()[0])
    total = sum(env.step(np.array([0.5, 0.2], np.float32))[1] for _ in range(30))
    assert total == pytest.approx(2.0 * (d0 - float(lane.goal_distance()[0])))
    with pytest.raises(ParameterError, match="reward.collision"):
        NavigateEnv(reward={"collision": -1})
    assert RewardWeights().success == 10.0


def test_rgb_array_render_draws_the_world():
    env = NavigateEnv(scenario="mitjans_bug", render_mode="rgb_array")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    img = env.render()
    assert img.ndim == 3 and img.shape[2] == 3 and img.dtype == np.uint8 and img.std() > 0
    env.close()


# ------------------------------------------------------------------------- the vector env
@pytest.mark.parametrize(
    "options", [{"forest": 0.3}, {"scenario": "crossing"}, {"scenario": "mitjans_bug"}]
)
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_env_steps_the_episodes_of_sync_vector_env(options, mode, monkeypatch):
    n, steps = 4, 120
    if options.get("scenario") == "mitjans_bug":
        monkeypatch.setattr(sidestep.envs.vector, "SLACK", 0.0)  # robots leave their bands
    vec = NavigateVectorEnv(n, autoreset_mode=mode, sim={"stuck_window": 2.0}, **options)
    ref = SyncVectorEnv(
        [lambda: NavigateEnv(sim={"stuck_window": 2.0}, **options) for _ in range(n)],
        autoreset_mode=mode,
    )
    assert vec.metadata["autoreset_mode"] is mode
    actions = np.random.default_rng(1).uniform(-1, 1, (steps, n, 2)).astype(np.float32)
    actions[:, :, 0] = np.abs(actions[:, :, 0])  # drive forward: collisions and resets happen
    o1, i1 = vec.reset(seed=5)
    o2, i2 = ref.reset(seed=5)
    assert np.array_equal(o1, o2) and list(i1["seed"]) == list(i2["seed"])
    ends = 0
    for a in actions:
        o1, r1, te1, tr1, i1 = vec.step(a)
        o2, r2, te2, tr2, i2 = ref.step(a)
        assert np.allclose(o1, o2, atol=1e-6) and np.allclose(r1, r2, atol=1e-9)
        assert (te1 == te2).all() and (tr1 == tr2).all()
        assert list(i1["status"]) == list(i2["status"])
        ends += int((te1 | tr1).sum())
        if mode is AutoresetMode.SAME_STEP and (te1 | tr1).any():
            k = int(np.flatnonzero(te1 | tr1)[0])
            assert np.allclose(i1["final_obs"][k], i2["final_obs"][k], atol=1e-6)
            assert i1["final_info"]["status"][k] == i2["final_info"]["status"][k]
    assert ends > 0


def test_vector_env_is_made_from_its_id():
    env = gymnasium.make_vec(
        "sidestep/Navigate-v0",
        num_envs=3,
        vectorization_mode="vector_entry_point",
        scenario="mitjans_bug",
    )
    obs, _ = env.reset(seed=0)
    assert isinstance(env.unwrapped, NavigateVectorEnv) and obs.shape == (3, 77)


# ------------------------------------------------------------------------- multi-agent
@pytest.mark.parametrize("scenario", ["swap", "crowd_crossing"])
def test_parallel_env_passes_pettingzoos_api_test(scenario):
    from pettingzoo.test import parallel_api_test

    parallel_api_test(
        sidestep.envs.ParallelNavigateEnv(scenario=scenario, sim={"t_max": 3.0}), num_cycles=100
    )


def test_agents_are_obstacles_to_each_other():
    env = sidestep.envs.ParallelNavigateEnv(scenario="swap")
    obs, _ = env.reset(seed=0)
    ahead = [obs[a][36] for a in env.agents]  # the beam straight ahead sees the robot opposite?
    assert max(ahead) == 1.0  # 6 m apart: beyond the 1.5 m sonar
    infos = {}
    for _ in range(200):  # east and west drive head on; north and south wait
        act = {
            a: np.array([1.0 if a in ("east", "west") else -1.0, 0.0], np.float32)
            for a in env.agents
        }
        _, _, _term, _, inf = env.step(act)
        infos.update(inf)
        if "east" not in env.agents:
            break
    assert infos["east"]["status"] == "collided" and "agent" in infos["east"]["reason"]
    assert "north" in env.agents and "metrics" in infos["east"]


# ------------------------------------------------------------------------- classic policies
def _drive(env, policy, seed=0):
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            return info


def test_global_dwa_through_the_env_matches_sidestep_run_on_mitjans_bug(capsys):
    assert main(["run", "mitjans_bug", "-c", "global_dwa", "--json"]) == 0
    ran = json.loads(capsys.readouterr().out)["episodes"][0]  # its metrics, flat
    env = NavigateEnv(scenario="mitjans_bug")
    info = _drive(env, ControllerPolicy(env, "global_dwa"))
    assert info["status"] == ran["status"] == "reached"
    assert info["metrics"]["duration"] == pytest.approx(ran["duration"], abs=0.051)
    assert info["metrics"]["path_length"] == pytest.approx(ran["path_length"], rel=1e-3)


def test_vfh_through_the_env_matches_the_barn_run():
    from sidestep.bench.suites import barn_params, barn_scenario

    params = barn_params("vfh", {})
    (ran,) = barn_scenario(str(BARN.resolve()), 0).run("vfh", params)
    env = NavigateEnv(barn=0, barn_file=BARN)
    info = _drive(env, ControllerPolicy(env, "vfh", params))
    assert info["status"] == ran.status
    assert info["metrics"]["duration"] == pytest.approx(ran.metrics()["duration"], abs=0.11)


def test_controller_policy_gives_the_true_observation_and_a_map_when_asked():
    env = NavigateEnv(scenario="mitjans_bug")
    env.reset(seed=0)
    o = env.observation(frozenset({"scan", "proximity"}))
    assert o.pose.tolist() == pytest.approx([-3.0, 0.0, np.radians(-20)])
    assert o.scan is not None and len(o.scan.ranges) == 72 and o.proximity is not None
    with pytest.raises(ParameterError, match="prior_map"):
        env.observation(frozenset({"map"}))
    env = NavigateEnv(scenario="mitjans_bug", prior_map="world")
    env.reset(seed=0)
    assert env.observation(frozenset({"map"})).map is not None


def test_the_readme_block_runs(capsys):
    import re

    text = (ROOT / "README.md").read_text(encoding="utf-8")
    start = text.index("\n## Learning environments")
    code = re.compile(r"^```python\n(.*?)^```", re.M | re.S).search(text, start).group(1)
    exec(compile(code, "README.md", "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and lines[1].startswith("reached")
