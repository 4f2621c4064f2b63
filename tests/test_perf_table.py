"""The README's performance table is what ``benchmarks/table.py`` renders from the results the
benchmarks wrote (``benchmarks/results/*.json``): a figure typed into the README fails here."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _table():
    spec = importlib.util.spec_from_file_location("perf_table", ROOT / "benchmarks" / "table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


table = _table()


def test_readme_table_is_rendered_from_the_results():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    assert table.readme_section(readme) == table.render(table.load()), (
        "README.md's performance table differs from benchmarks/results/*.json: "
        "run the benchmark, then python benchmarks/table.py --write"
    )


def test_every_results_file_says_where_and_when_it_comes_from():
    results = table.load()
    assert {r["benchmark"] for r in results} >= {"raycast", "sim"}
    for r in results:
        assert r["command"].startswith("python benchmarks/") and r["date"][:4].isdigit()
        assert r["rows"] and all(row["what"] and row["figure"] for row in r["rows"])
        if r["carried"]:  # kept from earlier text, not measured by a run: it must say so
            assert r["note"]
        else:
            assert r["load_end"] and r["machine"]["cores"]


def test_a_hand_typed_figure_is_caught(tmp_path):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    section = table.readme_section(readme)
    fig = table.load()[0]["rows"][0]["figure"]
    assert fig in section
    edited = readme.replace(fig, "99.9 M rays/s", 1)
    with pytest.raises(AssertionError):
        assert table.readme_section(edited) == table.render(table.load())
    (tmp_path / "README.md").write_text(edited, encoding="utf-8")
    table.write(tmp_path / "README.md")  # --write puts the results back
    assert table.readme_section((tmp_path / "README.md").read_text(encoding="utf-8")) == section


def _bench(name: str):
    """The script ``benchmarks/NAME.py`` as a module (its own folder on the path while it loads,
    for its ``_results`` import)."""
    import sys

    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    return mod


def _results(name: str) -> dict:
    import json

    return json.loads(
        (ROOT / "benchmarks" / "results" / f"{name}.json").read_text(encoding="utf-8")
    )


def test_docs_barn_table_is_rendered_from_the_results():
    mod = _bench("bench_barn_outcomes")
    res = _results("barn_outcomes")
    docs = (ROOT / "docs" / "bench.md").read_text(encoding="utf-8")
    assert mod.docs_section(docs) == mod.render_docs(res["table"], res["command"]), (
        "docs/bench.md's BARN outcome table differs from benchmarks/results/barn_outcomes.json: "
        "python benchmarks/bench_barn_outcomes.py --from DIR --write-docs"
    )


def test_docs_plant_table_is_rendered_from_the_results():
    mod = _bench("bench_real")
    res = _results("real")
    docs = (ROOT / "docs" / "plant.md").read_text(encoding="utf-8")
    assert mod.docs_section(docs) == mod.render_docs(res["table"], res["command"], res["best"]), (
        "docs/plant.md's ideal-against-real table differs from benchmarks/results/real.json: "
        "python benchmarks/bench_real.py --write-docs"
    )
