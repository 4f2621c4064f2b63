"""The oracle of the ``dynabarn`` suite (``sidestep bench dynabarn --oracle``): per world, the
earliest collision-free arrival of the BARN robot that knows every cylinder's future
(:func:`sidestep.planning.oracle.oracle`, deterministic), cached in ``OUT/oracle.jsonl``, and
each controller beside it (``OUT/summary_oracle.csv``, a section of ``summary.md``):

- ``oracle_solved``: the worlds the oracle solves, of ``worlds``; ``oracle_time`` its mean
  arrival over them (s);
- ``success_of_solvable``: the controller's runs that arrive, among its runs on those worlds;
- ``time_ratio``: the controller's time over the oracle's, averaged over its arrivals on them.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..core.params import validate
from ..planning.oracle import OracleSettings, oracle
from .builtin import BarnRobot
from .dynabarn import GOAL, GOAL_TOLERANCE, START, TIME_LIMIT, dynabarn_scenario, load_dynabarn

COLUMNS = [
    "group",
    "controller",
    "worlds",
    "oracle_solved",
    "oracle_unknown",
    "oracle_time",
    "runs",
    "success_of_solvable",
    "time_ratio",
]


def dynabarn_oracle(
    path: str,
    index: int,
    robot: Mapping[str, Any] | None = None,
    settings: OracleSettings | None = None,
) -> dict[str, Any]:
    """The oracle's answer for DynaBARN world ``index`` of the file ``path`` (``robot``
    overrides :class:`~sidestep.bench.builtin.BarnRobot`), as a record."""
    r = validate(BarnRobot, dict(robot or {}), "robot")
    world = dynabarn_scenario(path, index, tuple(sorted(dict(robot or {}).items()))).world(0)
    a = oracle(
        world,
        START,
        GOAL,
        radius=r.radius,
        max_speed=r.max_speed,
        max_omega=r.max_omega,
        goal_tolerance=GOAL_TOLERANCE,
        t_max=TIME_LIMIT,
        settings=settings,
    )
    return {"world_id": index, "level": load_dynabarn(path).worlds[index]["level"], **a.as_dict()}


def _key(digest: str, index: int, robot: Mapping[str, Any], settings: OracleSettings) -> str:
    return json.dumps(
        {"digest": digest, "index": index, "robot": dict(robot), "oracle": asdict(settings)},
        sort_keys=True,
    )


def _one(job: tuple[str, int, dict[str, Any], OracleSettings]) -> dict[str, Any]:
    return dynabarn_oracle(*job)


def oracle_answers(
    tasks: Sequence[Any],
    out: str | Path,
    jobs: int | None = None,
    settings: OracleSettings | None = None,
) -> dict[int, dict[str, Any]]:
    """The oracle's answer for each DynaBARN world of ``tasks`` by index, those of
    ``OUT/oracle.jsonl`` reused (same file content, robot and oracle settings), the others
    computed on ``jobs`` processes and added to it."""
    cfg = settings or OracleSettings()
    path = Path(out) / "oracle.jsonl"
    cached: dict[str, dict[str, Any]] = {}
    if path.is_file():
        for line in path.read_text(encoding="utf-8").splitlines():
            try:
                row = json.loads(line)
                cached[row["key"]] = row["answer"]
            except (ValueError, KeyError, TypeError):
                continue
    wanted: dict[int, tuple[str, tuple[str, int, dict[str, Any], OracleSettings]]] = {}
    for t in tasks:
        if t.suite == "dynabarn" and t.index not in wanted:
            robot = dict(t.robot)
            wanted[t.index] = (_key(t.digest, t.index, robot, cfg), (t.source, t.index, robot, cfg))
    todo = [(k, job) for k, job in wanted.values() if k not in cached]
    if todo:
        n = min(jobs or 1, len(todo))
        if n > 1:
            with ProcessPoolExecutor(n) as pool:
                answers = list(pool.map(_one, [job for _, job in todo]))
        else:
            answers = [_one(job) for _, job in todo]
        path.parent.mkdir(parents=True, exist_ok=True)
        with open(path, "a", encoding="utf-8") as f:
            for (k, _), a in zip(todo, answers):
                cached[k] = a
                f.write(json.dumps({"key": k, "answer": a}) + "\n")
    return {index: cached[k] for index, (k, _) in wanted.items()}


def _mean(xs: Sequence[float]) -> float:
    return sum(xs) / len(xs) if xs else math.nan


def oracle_rows(
    records: Sequence[Mapping[str, Any]],
    answers: Mapping[int, Mapping[str, Any]],
    controllers: Sequence[str],
) -> list[dict[str, Any]]:
    """Each controller beside the oracle, by level and over ``all`` (the module's columns)."""
    recs = [r for r in records if r.get("suite") == "dynabarn" and r.get("world_id") in answers]
    levels = [lv for lv in ("easy", "medium", "hard") if any(r["level"] == lv for r in recs)]
    rows = []
    for group in [*levels, "all"]:
        ids = [i for i, a in answers.items() if group in ("all", a["level"])]
        solved = [i for i in ids if answers[i]["status"] == "solved"]
        for c in controllers:
            mine = [r for r in recs if r["controller"] == c and r["world_id"] in ids]
            if not mine:
                continue
            on = [r for r in mine if r["world_id"] in solved]
            hit = [r for r in on if r.get("status") == "reached"]
            rows.append(
                {
                    "group": group,
                    "controller": c,
                    "worlds": len(ids),
                    "oracle_solved": len(solved),
                    "oracle_unknown": sum(answers[i]["status"] == "unknown" for i in ids),
                    "oracle_time": _mean([answers[i]["arrival_time"] for i in solved]),
                    "runs": len(mine),
                    "success_of_solvable": len(hit) / len(on) if on else math.nan,
                    "time_ratio": _mean(
                        [r["time_to_goal"] / answers[r["world_id"]]["arrival_time"] for r in hit]
                    ),
                }
            )
    return rows


def oracle_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The section of ``summary.md``: the table, rates and ratios to two decimals."""

    def cell(v: Any) -> str:
        if isinstance(v, float):
            return "–" if not math.isfinite(v) else f"{v:.2f}"
        return str(v)

    head = "| " + " | ".join(COLUMNS) + " |"
    sep = "| " + " | ".join("---" if c in ("group", "controller") else "---:" for c in COLUMNS)
    body = ["| " + " | ".join(cell(r[c]) for c in COLUMNS) + " |" for r in rows]
    return "\n".join(
        [
            "## Beside the oracle",
            "",
            "The omniscient oracle's earliest arrival (`sidestep.planning.oracle`, cached in "
            "`oracle.jsonl`); success among the runs on the worlds it solves, time as a multiple "
            "of its own.",
            "",
            head,
            sep + " |",
            *body,
            "",
        ]
    )


__all__ = ["COLUMNS", "dynabarn_oracle", "oracle_answers", "oracle_markdown", "oracle_rows"]
