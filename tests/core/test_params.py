"""The parameter model: validation on construction, bounds, overrides, YAML numbers, schemas."""

from __future__ import annotations

import json

import jsonschema
import pytest

import sidestep
from sidestep.cli.app import main
from sidestep.controllers import controller_class, names
from sidestep.controllers.field import PotentialFieldParams
from sidestep.controllers.mpc import MPCParams
from sidestep.core.errors import ParameterError, ScenarioError
from sidestep.core.params import (
    Invalid,
    json_schema,
    load_yaml,
    override,
    parse_overrides,
    read_overrides,
)
from sidestep.robot.dynamics import Bicycle, Unicycle
from sidestep.scenarios import ScenarioFile, builtin_names, parse
from sidestep.sim.loop import SimConfig


def test_params_validate_on_construction_in_python():
    with pytest.raises(ValueError, match="horizon"):
        MPCParams(horizon=0)
    with pytest.raises(ValueError, match="rho_0"):
        PotentialFieldParams(rho_0=-1.0)
    with pytest.raises(ValueError, match="sensing"):
        PotentialFieldParams(sensing="sonar")
    with pytest.raises(ValueError, match="unexpected|Unexpected"):
        PotentialFieldParams(k_rp=1.0)
    assert MPCParams(horizon=100).horizon == 100
    with pytest.raises(ValueError):
        MPCParams(horizon=101)


def test_numbers_are_numbers():
    with pytest.raises(ValueError, match="must be a number"):
        PotentialFieldParams(k_rep=True)
    with pytest.raises(ValueError, match="must be a number"):
        PotentialFieldParams(k_rep="0.5")
    with pytest.raises(ValueError, match="finite"):
        PotentialFieldParams(k_rep=float("nan"))
    assert PotentialFieldParams(k_rep=1).k_rep == 1.0  # an integer is a number
    assert MPCParams(input_weight=[0.1, 0.2]).input_weight == (0.1, 0.2)  # YAML lists for pairs


def test_overrides_are_validated_again_and_leave_the_original():
    p = PotentialFieldParams()
    q = override(p, {"k_rep": 0.8})
    assert q.k_rep == 0.8 and p.k_rep == 0.5 and isinstance(q, PotentialFieldParams)
    with pytest.raises(Invalid) as e:
        override(p, {"rho_0": 0})
    assert e.value.path == "rho_0" and "greater than 0" in e.value.message
    with pytest.raises(Invalid, match="unknown key"):
        override(p, {"rho0": 1})
    ctrl = sidestep.make("potential_field", q, k_att=2.0)
    assert ctrl.params.k_rep == 0.8 and ctrl.params.k_att == 2.0


def test_a_shape_written_as_a_bare_list_names_its_keys():
    data = {
        "world": {"obstacles": [{"polygon": [[0, 0], [1, 0], [0, 1]]}]},
        "agents": [{"start": [-3, 0], "goal": [3, 0]}],
    }
    with pytest.raises(ScenarioError) as e:
        parse(data, "mine.yaml")
    assert e.value.key == "world.obstacles[0].polygon"
    assert "must be a mapping with keys vertices" in e.value.message


def test_dynamics_limits_are_checked():
    with pytest.raises(ValueError, match="max_speed"):
        Unicycle(max_speed=-1)
    with pytest.raises(ValueError, match="min_speed"):
        Unicycle(min_speed=2.0, max_speed=1.0)
    with pytest.raises(ValueError, match="max_steer"):
        Bicycle(max_steer=2.0)
    data = {
        "agents": [
            {"start": [0, 0], "goal": [1, 0], "dynamics": {"model": "unicycle", "max_speed": -1}}
        ]
    }
    with pytest.raises(ScenarioError) as e:
        parse(data, "mine.yaml")
    assert e.value.key == "agents[0].dynamics.max_speed"


def test_sim_settings_are_consistent():
    with pytest.raises(ValueError, match="t_max"):
        SimConfig(dt=2.0, t_max=1.0)
    with pytest.raises(ValueError, match="steps"):
        SimConfig(dt=1e-9, t_max=60.0)


@pytest.mark.parametrize(
    "text, value",
    [
        ("1e-3", 1e-3),
        ("1.0e+3", 1000.0),
        ("2E5", 2e5),
        ("-.5", -0.5),
        ("3", 3),
        (".inf", float("inf")),
        ("1_000.5", 1000.5),
        ("true", True),
        ("1e3x", "1e3x"),
    ],
)
def test_yaml_numbers_as_users_write_them(text, value):
    assert load_yaml(f"v: {text}")["v"] == value
    assert parse_overrides([f"k={text}"]).get(None)["k"] == value


def test_the_override_grammar():
    ov = parse_overrides(
        [
            "k_rep=0.3",
            "sim.dt=0.05",
            "potential_field.rho_0=2",
            "robot.radius=0.3",
            "input_weight=[0.1, 0.2]",
        ]
    )
    assert ov.get(None) == {"k_rep": 0.3, "input_weight": [0.1, 0.2]}
    assert ov.get("sim") == {"dt": 0.05} and ov.get("robot") == {"radius": 0.3}
    assert ov.controller("potential_field")["rho_0"] == 2
    for bad in ("k_rep", "=1", "sim.=1"):
        with pytest.raises(ParameterError, match="--set"):
            parse_overrides([bad])
    with pytest.raises(ParameterError, match="'dwa'"):
        parse_overrides(["dwa.alpha=1", "sim.dt=0.1"]).check([None, "sim", "potential_field"])


def test_params_file_beside_set(tmp_path, capsys):
    f = tmp_path / "pf.yaml"
    f.write_text("k_rep: 1e-1\nsim:\n  t_max: 30\n")
    ov = read_overrides(f)
    assert ov.get(None) == {"k_rep": 0.1} and ov.get("sim") == {"t_max": 30}
    assert main(["run", "pf_trap_wall", "--json", "--params", str(f), "--set", "k_att=2"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["params"]["k_rep"] == 0.1 and d["params"]["k_att"] == 2.0 and d["time_to_goal"] is None
    (tmp_path / "bad.yaml").write_text("k_rep: -1\n")
    assert main(["run", "pf_trap_wall", "--params", str(tmp_path / "bad.yaml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "k_rep" in err[0]
    assert main(["run", "mitjans_bug", "--params", str(tmp_path / "none.yaml")]) == 2
    assert "none.yaml" in capsys.readouterr().err


def test_scientific_numbers_in_a_scenario_file(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(
        "agents: [{start: [-3, 0], goal: [3, 0]}]\n"
        "controller: {name: potential_field, params: {k_rep: 5e-1}}\n"
        "sim: {dt: 1e-1, t_max: 2E1}\n"
    )
    sc = sidestep.load(p)
    assert sc.agents[0].params.k_rep == 0.5 and sc.sim.t_max == 20.0


@pytest.mark.parametrize("name", names())
def test_every_controller_has_a_json_schema_with_docs_and_bounds(name, capsys):
    assert main(["controllers", name, "--json"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert schema["additionalProperties"] is False
    for key, prop in schema["properties"].items():
        assert prop.get("description"), f"{name}.{key} has no description"
    # the defaults validate against the schema, and a value beyond a bound does not
    defaults = {k: v["default"] for k, v in schema["properties"].items() if "default" in v}
    jsonschema.validate(defaults, schema)
    bounded = [k for k, v in schema["properties"].items() if "exclusiveMinimum" in v]
    if bounded:
        with pytest.raises(jsonschema.ValidationError):
            jsonschema.validate({bounded[0]: -1e9}, schema)
    assert schema == json.loads(json.dumps(json_schema(controller_class(name).Params)))


def test_the_scenario_schema_accepts_every_builtin_file_and_refuses_a_typo(capsys):
    assert main(["schema", "scenario"]) == 0
    schema = json.loads(capsys.readouterr().out)
    from importlib import resources

    folder = resources.files("sidestep.scenarios")
    for n in builtin_names():
        data = load_yaml((folder / f"{n}.yaml").read_text(encoding="utf-8"))
        jsonschema.validate(data, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"agents": [{"start": [0, 0], "goal": [1, 0], "radus": 1}]}, schema)
    assert json_schema(ScenarioFile)["properties"]["sim"]


def test_bench_reads_the_same_grammar_and_files(tmp_path):
    from sidestep.bench import parse_settings

    f = tmp_path / "b.yaml"
    f.write_text("potential_field: {k_rep: 8e-1}\nsim: {t_max: 3}\nrobot: {max_omega: 3}\n")
    s = parse_settings(["potential_field.rho_0=2"], ["potential_field", "goal"], str(f))
    assert s.params["potential_field"] == {"k_rep": 0.8, "rho_0": 2}
    assert s.params["goal"] == {} and s.sim == {"t_max": 3} and s.robot == {"max_omega": 3}
    one = parse_settings(["k_rep=0.3"], ["potential_field"])  # one controller: bare keys are its
    assert one.params["potential_field"] == {"k_rep": 0.3}
    with pytest.raises(ParameterError, match="robot.max_omega"):
        parse_settings(["robot.max_omega=-3"], ["goal"])
