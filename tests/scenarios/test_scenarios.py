from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from sidestep.core.errors import ScenarioError
from sidestep.scenarios import builtin, load, parse


def test_builtin_scenarios_load_and_describe_themselves():
    items = builtin()
    for name in [
        "mitjans_bug",
        "mitjans_multi",
        "pf_trap_wall",
        "pf_trap_symmetric",
        "u_trap",
        "corridor",
        "forest",
        "crossing",
        "swap",
    ]:
        assert items.get(name)
        sc = load(name)
        assert sc.agents and sc.name == name


def test_mitjans_bug_is_the_configuration_of_mitjans_2014():
    sc = load("mitjans_bug")
    a = sc.agents[0]
    assert a.start == pytest.approx([-3.0, 0.0, math.radians(-20)])
    assert a.goal == pytest.approx([3.0, 1.0])
    assert a.sensors["scan"].max_range == 1.5 and a.sensors["scan"].n_beams == 72
    # the rectangle lies across the straight line from start to goal
    from sidestep.planning import segment_clearance

    geom = sc.world().geometry(inflated=False)
    assert segment_clearance(a.start[:2], a.goal, geom)[0] == 0.0


@pytest.mark.parametrize("name", ["mitjans_bug", "corridor"])
def test_potential_field_reaches_the_goal(name):
    (ep,) = load(name).run("potential_field")
    assert ep.status == "reached", ep.reason
    assert ep.metrics()["min_clearance"] > 0


@pytest.mark.parametrize("name", ["pf_trap_wall", "pf_trap_symmetric"])
def test_potential_field_is_stuck_in_the_papers_traps(name):
    sim = load(name).simulator("potential_field", sim={"record_info": True})
    (ep,) = sim.run()
    assert ep.status == "stuck", ep.reason
    assert "local minimum" in ep.reason
    # Mitjans 2014's mechanism: the resultant force vanishes (eqs. 6, 7), with the attraction and
    # the repulsion parallel and opposite
    last = ep.info[-1]
    f_att, f_rep = last.f_att, last.f_rep
    assert np.linalg.norm(last.force) < 0.05 * np.linalg.norm(f_att)
    cos = f_att @ f_rep / (np.linalg.norm(f_att) * np.linalg.norm(f_rep))
    assert cos < -0.99
    # it stopped in front of the obstacles, on the start-goal line
    assert ep.x[-1, 0] < -0.3 and abs(ep.x[-1, 1]) < 0.01


def test_forest_depends_on_the_seed():
    sc = load("forest")
    w0, w0b, w1 = sc.world(0), sc.world(0), sc.world(1)
    c = lambda w: np.array([o.shape.center for o in w.obstacles])  # noqa: E731
    assert np.array_equal(c(w0), c(w0b)) and not np.array_equal(c(w0), c(w1))
    assert len(w0.obstacles) == 18


BASE = {
    "world": {"obstacles": [{"rectangle": {"center": [0, 0], "size": [1, 1]}}]},
    "agents": [{"start": [-3, 0, 0], "goal": [3, 0]}],
}


def bad(mutate):
    data = yaml.safe_load(yaml.safe_dump(BASE))
    mutate(data)
    return data


@pytest.mark.parametrize(
    "mutate, key, words",
    [
        (lambda d: d.update(wrld={}), "wrld", "unknown key"),
        (lambda d: d["agents"][0].update(radus=0.3), "agents[0].radus", "unknown key"),
        (lambda d: d["agents"][0].update(radius="big"), "agents[0].radius", "number"),
        (lambda d: d["agents"][0].update(goal=[float("nan"), 0]), "agents[0].goal[0]", "finite"),
        (
            lambda d: d["world"]["obstacles"].append(
                {"polygon": {"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}}
            ),
            "world.obstacles[1].polygon.vertices",
            "self-intersecting",
        ),
        (
            lambda d: d["agents"][0].update(sensors={"scan": {"max_range": -1}}),
            "agents[0].sensors.scan.max_range",
            "greater than 0",
        ),
        (lambda d: d["agents"][0].update(start=[0, 0, 0]), "agents[0].start", "inside an obstacle"),
        (lambda d: d["agents"][0].update(goal=[0.3, 0.2]), "agents[0].goal", "inside an obstacle"),
        (lambda d: d.update(controller={"name": "nope"}), "controller.name", "unknown controller"),
        (
            lambda d: d.update(controller={"name": "potential_field", "params": {"k_rp": 1}}),
            "controller.params",
            "k_rp",
        ),
        (
            lambda d: d["agents"][0].update(dynamics={"model": "tank"}),
            "agents[0].dynamics.model",
            "unknown model",
        ),
        (
            lambda d: d["agents"][0].update(dynamics={"model": "unicycle", "max_sped": 1}),
            "agents[0].dynamics.max_sped",
            "unknown key",
        ),
        (lambda d: d.update(sim={"dt": 0}), "sim.dt", "greater than 0"),
        (
            lambda d: d["world"]["obstacles"].append(
                {"circle": {"center": [5, 5], "radius": 1}, "rectangle": {"center": [0, 0]}}
            ),
            "world.obstacles[1]",
            "exactly one",
        ),
        (lambda d: d.pop("agents"), "agents", "missing"),
    ],
)
def test_bad_scenarios_name_the_file_and_key(mutate, key, words):
    with pytest.raises(ScenarioError) as e:
        parse(bad(mutate), "mine.yaml")
    assert e.value.source == "mine.yaml"
    assert e.value.key == key
    assert words in e.value.message
    assert str(e.value).startswith(f"mine.yaml: {key}: ")


def test_bad_files(tmp_path):
    p = tmp_path / "broken.yaml"
    p.write_text("agents: [\n")
    with pytest.raises(ScenarioError, match="broken.yaml.*not valid YAML"):
        load(p)
    q = tmp_path / "code.yaml"
    q.write_text("!!python/object/apply:os.system ['echo hacked']\n")
    with pytest.raises(ScenarioError, match="not valid YAML"):
        load(q)
    with pytest.raises(ScenarioError, match="no such scenario"):
        load("does_not_exist")


def test_a_scenario_file_round_trip(tmp_path):
    p = tmp_path / "mine.yaml"
    data = BASE | {"controller": {"name": "potential_field", "params": {"k_rep": 0.4}}}
    data["agents"] = [{**data["agents"][0], "sensors": {"proximity": {}}}]
    p.write_text(yaml.safe_dump(data))
    (ep,) = load(p).run()
    assert ep.controller == "potential_field" and ep.params["k_rep"] == 0.4
    assert ep.status in ("reached", "stuck")
