"""``sidestep bench dynabarn --oracle``: the oracle's answer per world, cached, and each
controller beside it (success among the worlds it solves, time over its own)."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from sidestep.bench.oracle import oracle_rows
from sidestep.cli.app import main
from sidestep.data import dynabarn_train


def _bench(out, *extra: str) -> int:
    return main(
        [
            "bench",
            "dynabarn",
            "-c",
            "goal",
            "--worlds",
            "0",
            "--out",
            str(out),
            "-j",
            "1",
            "--no-plots",
            "--oracle",
            *extra,
        ]
    )


def test_the_oracle_answers_each_world_and_the_summary_shows_the_controller_beside_it(
    tmp_path, capsys
):
    out = tmp_path / "out"
    assert _bench(out) == 0
    shown = capsys.readouterr().out
    assert "oracle_solved" in shown and "summary_oracle.csv" in shown
    (line,) = (out / "oracle.jsonl").read_text().splitlines()
    answer = json.loads(line)["answer"]
    # world 0: the straight line is free, (20 − 1) m at 2 m/s
    assert answer["world_id"] == 0 and answer["status"] == "solved"
    assert answer["arrival_time"] == pytest.approx(9.5)
    with open(out / "summary_oracle.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["group"], r["controller"]) for r in rows] == [("easy", "goal"), ("all", "goal")]
    assert rows[-1]["oracle_solved"] == "1" and float(rows[-1]["oracle_time"]) == 9.5
    run = json.loads((out / "runs.jsonl").read_text().splitlines()[0])
    if run["status"] == "reached":
        assert float(rows[-1]["time_ratio"]) == pytest.approx(run["time_to_goal"] / 9.5)
    assert "## Beside the oracle" in (out / "summary.md").read_text()


def test_the_oracle_is_cached_per_world(tmp_path, capsys):
    out = tmp_path / "out"
    assert _bench(out) == 0
    path = out / "oracle.jsonl"
    row = json.loads(path.read_text())
    row["answer"]["arrival_time"] = 12.5  # a mark: a second run reads it, not a new search
    path.write_text(json.dumps(row) + "\n")
    capsys.readouterr()
    assert _bench(out) == 0
    assert len(path.read_text().splitlines()) == 1
    with open(out / "summary_oracle.csv", newline="") as f:
        assert float(list(csv.DictReader(f))[-1]["oracle_time"]) == 12.5


def test_the_oracle_is_of_dynabarn_only(capsys):
    assert main(["bench", "corridor", "-c", "goal", "--oracle", "--no-plots"]) == 2
    assert "--oracle" in capsys.readouterr().err


def test_rows_count_success_on_the_solvable_worlds_only():
    answers = {
        0: {"level": "easy", "status": "solved", "arrival_time": 10.0},
        2: {"level": "easy", "status": "unsolvable", "arrival_time": None},
        4: {"level": "easy", "status": "unknown", "arrival_time": None},
    }
    recs = [
        {
            "suite": "dynabarn",
            "controller": "c",
            "world_id": 0,
            "level": "easy",
            "status": "reached",
            "time_to_goal": 12.0,
        },
        {
            "suite": "dynabarn",
            "controller": "c",
            "world_id": 2,
            "level": "easy",
            "status": "collided",
            "time_to_goal": None,
        },
        {
            "suite": "dynabarn",
            "controller": "c",
            "world_id": 4,
            "level": "easy",
            "status": "reached",
            "time_to_goal": 30.0,
        },
    ]
    easy, everything = oracle_rows(recs, answers, ["c"])
    assert easy["group"] == "easy" and everything["group"] == "all"
    assert (everything["worlds"], everything["oracle_solved"], everything["oracle_unknown"]) == (
        3,
        1,
        1,
    )
    assert everything["success_of_solvable"] == 1.0
    assert everything["time_ratio"] == pytest.approx(1.2)
    assert everything["oracle_time"] == 10.0


def _replayed(index: int) -> tuple[float, float, float]:
    """World ``index``'s oracle path every 0.5 ms (its controls integrated exactly): its least
    clearance of the walls and of each cylinder at its exact position then, its end's distance
    to the goal, and the arrival time."""
    from sidestep.bench.dynabarn import GOAL, START, dynabarn_scenario
    from sidestep.planning.oracle import oracle
    from sidestep.world.clearance import clearance
    from sidestep.world.obstacles import World

    world = dynabarn_scenario(str(dynabarn_train()), index).world(0)
    a = oracle(
        world,
        START,
        GOAL,
        radius=0.27,
        max_speed=2.0,
        max_omega=2.0,
        goal_tolerance=1.0,
        t_max=100.0,
    )
    assert a.status == "solved", a.reason
    t, p = a.trajectory(5e-4)
    worst = float((clearance(p, World(world.static).geometry(inflated=False)) - 0.27).min())
    for o in world.moving:
        c = np.asarray(o.shape.center) + np.array([o.motion.offset(s) for s in t])
        worst = min(worst, float((np.hypot(*(p - c).T) - 0.27 - o.shape.radius).min()))
    return worst, float(np.hypot(*(p[-1] - np.asarray(GOAL)))), float(a.arrival_time)


def test_an_oracle_path_touches_nothing_when_replayed_finely():
    worst, miss, t = _replayed(4)  # a world where the straight line is blocked
    assert worst > 0 and miss <= 1.0 + 1e-9 and t > 9.5


@pytest.mark.slow
@pytest.mark.parametrize("index", range(0, 60, 2))
def test_every_training_world_is_solved_and_its_path_is_clear(index):
    worst, miss, t = _replayed(index)
    assert worst > 0 and miss <= 1.0 + 1e-9 and 9.5 <= t < 100
