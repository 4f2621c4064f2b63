"""sidestep tune: the search space from the parameter model, the fixed split, a tune that beats
a bad starting point on worlds it never saw, resuming a killed tune, refusing a bad space."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from sidestep.bench import plan
from sidestep.cli.app import main
from sidestep.controllers import controller_class, describe, names
from sidestep.core.errors import ParameterError
from sidestep.core.params import read_overrides
from sidestep.data import barn_train
from sidestep.tune import default_space, split, world_key
from sidestep.tune.space import _check_value
from sidestep.tune.study import JOURNAL, with_params

ROOT = Path(__file__).resolve().parents[2]
BARN = barn_train()

# a cheap tune: the potential field on six easy BARN worlds, a 90-beam lidar, 20 s per run
CHEAP = [
    "--worlds",
    "1-5,7",
    "--holdout",
    "0.5",
    "--jobs",
    "1",
    "--set",
    "robot.n_beams=90",
    "--set",
    "sim.t_max=20",
    "--seed",
    "1",
]
# a deliberately bad start: so weak an attraction and speed gain that no run arrives in time
BAD = ["--set", "k_att=0.1", "--set", "k_v=0.2"]


def tune_args(out: Path, trials: int, *extra: str) -> list[str]:
    return [
        "tune",
        "potential_field",
        "barn",
        "--data",
        str(BARN),
        "--trials",
        str(trials),
        "--out",
        str(out),
        *CHEAP,
        *extra,
    ]


def study_of(out: Path) -> optuna.Study:
    from optuna.storages.journal import JournalFileBackend

    storage = optuna.storages.JournalStorage(JournalFileBackend(str(out / JOURNAL)))
    (name,) = optuna.get_all_study_names(storage)
    return optuna.load_study(study_name=name, storage=storage)


def finished(study: optuna.Study) -> list[optuna.trial.FrozenTrial]:
    from sidestep.tune.study import finished as is_finished

    return [t for t in study.get_trials() if is_finished(t)]


# ---------------------------------------------------------------------- the search space
def test_tunable_ranges_lie_inside_the_bounds_of_their_parameters() -> None:
    for c in ("dwa", "vfh_plus", "global_dwa", "potential_field", "mppi"):
        assert len(default_space(c)) >= 3, c
    for c in names():
        for f in describe(c):
            if f.tune is None:
                continue
            low, high = f.tune
            assert low < high and (not f.log or low > 0), (c, f.name)
            for v in (low, high, f.default):
                _check_value(controller_class(c), f.name, v, f"{c}.{f.name}")
    log = {d.name: d.log for d in default_space("dwa")}
    assert log["alpha"] and not log["horizon"]
    schema = controller_class("dwa").Params.__pydantic_fields__["alpha"].json_schema_extra
    assert schema["x-tune"] == {"low": 0.05, "high": 5.0, "log": True}


@pytest.mark.parametrize(
    "text, words",
    [
        ("alpha: [-1.0, 2.0]\n", ["alpha", "-1.0", "≥ 0"]),
        ("horizon: [0.0, 2.0]\n", ["horizon.low", "> 0"]),
        ("alpha: [0.1, 2.0]\nnot_a_parameter: [1, 2]\n", ["not_a_parameter", "no parameter"]),
        ("alpha: [low, 2.0]\n", ["alpha.low", "finite number"]),
        ("n_v: [10.5, 20]\n", ["n_v.low", "integer"]),
        ("alpha: {low: 0.0, high: 1.0, log: true}\n", ["alpha", "log range"]),
        ("alpha: [2.0, 1.0]\n", ["alpha", "below high"]),
        ("track_moving: {choices: [true, 3]}\n", ["track_moving", "3"]),
        ("alpha: {low: 0.1, high: 1.0, scale: 2}\n", ["alpha", "unknown key 'scale'"]),
        ("[alpha, beta]\n", ["mapping"]),
    ],
)
def test_a_bad_space_file_is_one_line_and_status_2(
    tmp_path: Path, capsys, text: str, words: list[str]
) -> None:
    space = tmp_path / "space.yaml"
    space.write_text(text)
    rc = main(
        [
            "tune",
            "dwa",
            "builtin",
            "--space",
            str(space),
            "--out",
            str(tmp_path / "o"),
            "--objective",
            "success",
        ]
    )
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("sidestep: error: --space ") and str(space) in err
    for w in words:
        assert w in err, (w, err)
    assert not (tmp_path / "o").exists()  # refused before anything ran


def test_a_sampled_set_that_breaks_a_rule_of_the_model_is_refused() -> None:
    p = plan(["builtin"], ["vfh_plus"])
    with pytest.raises(ParameterError, match="tau_low"):
        with_params(p.tasks[:1], {"tau_low": 500.0, "tau_high": 450.0})


# --------------------------------------------------------------------------- the split
def test_the_split_is_a_fixed_rule_of_the_world_names() -> None:
    p = plan(["builtin", "forest"], ["goal"], seeds=4)
    s = split(p.tasks, 0.3, chunks=3)
    train = {world_key(t) for t in s.train}
    valid = {world_key(t) for t in s.valid}
    assert train and valid and not train & valid
    assert len(train | valid) == len({world_key(t) for t in p.tasks})
    assert [t.id for c in s.chunks for t in c] == [t.id for t in s.train] and len(s.chunks) == 3
    assert "forest:forest_d0.15/seed0" in train | valid  # each forest seed is a world
    # a world keeps its part whatever is chosen with it
    fewer = split([t for t in p.tasks if t.suite == "builtin"], 0.3)
    assert {world_key(t) for t in fewer.valid} <= valid
    assert split(p.tasks, 0.3, chunks=3) == s


# ------------------------------------------------------------------------------ a tune
@pytest.fixture(scope="module")
def tuned(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("tune") / "pf"
    assert main(tune_args(out, 6, *BAD, "-q")) == 0
    return out


def test_a_tune_beats_a_bad_start_on_training_and_validation_worlds(tuned: Path) -> None:
    text = (tuned / "summary.md").read_text()
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) > 4 and cells[0] in ("start", "best"):
            rows[(cells[0], cells[1])] = float(cells[4])
    assert set(rows) == {(w, p) for w in ("start", "best") for p in ("train", "valid")}
    assert rows[("best", "train")] > rows[("start", "train")]
    assert rows[("best", "valid")] > rows[("start", "valid")]
    study = study_of(tuned)
    assert len(finished(study)) == 6
    # the start point was the first trial, so the best can only improve on it
    assert study.trials[0].params["k_v"] == 0.2 and study.trials[0].user_attrs["start"]
    for f in ("history.png", "importance.png", "best.yaml"):
        assert (tuned / f).stat().st_size > 0


def test_best_yaml_is_a_params_file_for_run_and_bench(tuned: Path, tmp_path: Path, capsys) -> None:
    best = read_overrides(tuned / "best.yaml")
    study = study_of(tuned)
    from sidestep.tune.study import best_trial

    assert best.get("potential_field") == {"k_att": 0.1, "k_v": 0.2, **best_trial(study).params}
    assert (
        main(
            [
                "run",
                "mitjans_bug",
                "-c",
                "potential_field",
                "--params",
                str(tuned / "best.yaml"),
                "--json",
            ]
        )
        == 0
    )
    capsys.readouterr()
    out = tmp_path / "bench"
    assert (
        main(
            [
                "bench",
                "barn",
                "--data",
                str(BARN),
                "-c",
                "potential_field",
                "--worlds",
                "7",
                "--params",
                str(tuned / "best.yaml"),
                "--set",
                "robot.n_beams=90",
                "--set",
                "sim.t_max=20",
                "-j",
                "1",
                "-q",
                "--no-plots",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    # the very run of the tune: the same id, the same outcome
    (rec,) = [json.loads(x) for x in (out / "runs.jsonl").read_text().splitlines()]
    tuned_runs = {
        json.loads(x)["id"]: json.loads(x) for x in (tuned / "runs.jsonl").read_text().splitlines()
    }
    assert rec["id"] in tuned_runs and tuned_runs[rec["id"]]["status"] == rec["status"]


# ------------------------------------------------------------------------------ resuming
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_a_killed_tune_resumes_losing_and_repeating_no_finished_trial(
    tmp_path: Path, sig: int
) -> None:
    out = tmp_path / "t"
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    cmd = [sys.executable, "-m", "sidestep", *tune_args(out, 7, "-q", "--no-plots")]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    before: list = []
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
            if (out / JOURNAL).exists():
                try:
                    before = finished(study_of(out))
                except ValueError:  # the study is not written yet
                    continue
                if len(before) >= 2:
                    proc.send_signal(sig)
                    break
    finally:
        proc.wait(60)
    assert 2 <= len(before) < 7, proc.stderr.read().decode()
    killed = finished(study_of(out))  # what the killed tune left (it may have told one more)
    assert main(tune_args(out, 7, "-q", "--no-plots")) == 0
    after = finished(study_of(out))
    assert len(after) == 7
    by_number = {t.number: t for t in after}
    for t in killed:  # every finished trial kept, as it was
        assert by_number[t.number].params == t.params and by_number[t.number].values == t.values
    params = [tuple(sorted(t.params.items())) for t in after]
    assert len(set(params)) == len(params)  # none run twice
    ids = [json.loads(x)["id"] for x in (out / "runs.jsonl").read_text().splitlines()]
    assert len(ids) == len(set(ids))  # no run repeated either
