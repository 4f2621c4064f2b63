"""Bad input never gets through: every built-in scenario file, mutated (keys deleted, renamed,
retyped; NaN, inf, huge, tiny, negative and zero numbers; lists of the wrong length; junk bytes
as the whole file), either runs or is refused with exit status 2 and one line on stderr naming
the file and the key, never with a traceback. Each run is cut to one simulated second
(``--set sim.t_max=1``) and drives the scenario's own controller.

Below the property tests, one regression test per input that once escaped as a traceback, a
hang or a silent change.
"""

from __future__ import annotations

import copy
import math
import os
import re
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sidestep.cli.app import MAX_MESSAGE, main
from sidestep.planning import shortest_path
from sidestep.scenarios import MAX_DISCS, RandomDiscsSpec, _random_discs, load

SRC = Path(__file__).resolve().parents[2] / "src"
FILES = sorted((SRC / "sidestep" / "scenarios").glob("*.yaml"))
SCENARIOS = {p.stem: yaml.safe_load(p.read_text(encoding="utf-8")) for p in FILES}
SHORT = ["--set", "sim.t_max=1"]
# the longest line an error may print: "sidestep: error: " and the cut message
LONGEST = len("sidestep: error: ") + MAX_MESSAGE

NUMBERS = [
    math.nan,
    math.inf,
    -math.inf,
    1e308,
    -1e308,
    1e12,
    10**30,
    -(10**30),
    10**400,
    -1,
    -0.5,
    0,
    0.0,
    1e-9,
    1e-300,
    5e-324,
]
OTHERS = [None, True, "text", "", [], {}, [1, 2], [[0, 0]], {"a": 1}, 3, 0.7]


def places(node: Any, at: tuple = ()) -> list[tuple]:
    """The key path of every node of a parsed YAML document (the root included)."""
    out = [at]
    if isinstance(node, dict):
        for k, v in node.items():
            out += places(v, at + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += places(v, at + (i,))
    return out


def get(node: Any, at: tuple) -> Any:
    for k in at:
        node = node[k]
    return node


def mutate(doc: Any, at: tuple, how: str, value: Any) -> Any:
    """``doc`` with the node at ``at`` changed by ``how``: del, rename, set, shorten, lengthen."""
    if not at:
        return value if how == "set" else doc
    parent, key = get(doc, at[:-1]), at[-1]
    if how == "del":
        del parent[key]
    elif how == "rename" and isinstance(key, str):
        parent[f"{key}{value}"] = parent.pop(key)
    elif how == "set":
        parent[key] = value
    elif how == "shorten" and isinstance(parent[key], list) and parent[key]:
        parent[key] = parent[key][:-1]
    elif how == "lengthen" and isinstance(parent[key], list):
        parent[key] = parent[key] + ([parent[key][-1]] if parent[key] else [value])
    return doc


@st.composite
def mutants(draw: Any) -> tuple[str, Any]:
    name = draw(st.sampled_from(sorted(SCENARIOS)))
    doc = copy.deepcopy(SCENARIOS[name])
    for _ in range(draw(st.integers(1, 3))):
        where = places(doc)
        numbers = [a for a in where if type(get(doc, a)) in (int, float)]
        at = draw(st.sampled_from(numbers if numbers and draw(st.booleans()) else where))
        leaf = get(doc, at)
        numeric = isinstance(leaf, (int, float)) and not isinstance(leaf, bool)
        how = draw(st.sampled_from(["set", "set", "del", "rename", "shorten", "lengthen"]))
        if how == "set" and numeric and draw(st.booleans()):
            value = draw(st.sampled_from(NUMBERS + [-leaf, leaf * 10**6]))
        elif how == "set":
            value = draw(st.sampled_from(OTHERS + NUMBERS))
        elif how == "rename":
            value = draw(st.sampled_from(["s", "_", "x"]))
        else:
            value = draw(st.sampled_from(OTHERS))
        doc = mutate(doc, at, how, copy.deepcopy(value))
    return name, doc


def run_in_process(capsys: Any, path: Path, *extra: str) -> tuple[int, str]:
    """Exit status and stderr of ``sidestep run PATH --set sim.t_max=1``; a numpy warning
    (overflow, division by zero), which the CLI would print, is added to stderr."""
    capsys.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RuntimeWarning)
        rc = main(["run", str(path), *SHORT, *extra])
    numeric = [
        f"{w.filename}:{w.lineno}: {w.message}\n"
        for w in caught
        if issubclass(w.category, RuntimeWarning)
    ]
    return rc, capsys.readouterr().err + "".join(numeric)


def one_line(rc: int, err: str) -> str:
    """The one line of a refusal: exit status 2, a single bounded line, no traceback."""
    assert "Traceback" not in err, err
    assert rc == 2, (rc, err)
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sidestep: error: ") and len(lines[0]) <= LONGEST, lines[0]
    return lines[0]


def assert_runs_or_one_line(rc: int, err: str, path: Path) -> None:
    if rc == 0:
        assert err == "", err  # a run that goes through says nothing on stderr, not even a warning
        return
    line = one_line(rc, err)
    # the file, or the --set item whose sim settings it made invalid (sim.t_max=1 below a dt
    # that the file's own t_max allows)
    assert str(path) in line or line.startswith("sidestep: error: --set: sim: dt"), line


# no deadline: an example's first run may compile kernels (numba) for seconds; the test is
# about the outcome, and speed is measured in benchmarks/
SETTINGS = {
    "deadline": None,
    "suppress_health_check": [
        HealthCheck.function_scoped_fixture,
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
    ],
}


@settings(max_examples=800, **SETTINGS)
@given(mutants())
def test_a_mutated_scenario_runs_or_is_refused_in_one_line(tmp_path, capsys, mutant):
    name, doc = mutant
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(doc, allow_unicode=True), encoding="utf-8")
    rc, err = run_in_process(capsys, path)
    event("runs" if rc == 0 else "refused")
    assert_runs_or_one_line(rc, err, path)


@settings(max_examples=100, **SETTINGS)
@given(st.one_of(st.binary(max_size=2000), st.text(max_size=300).map(lambda t: t.encode("utf-8"))))
def test_junk_as_the_whole_file_is_refused_in_one_line(tmp_path, capsys, junk):
    path = tmp_path / "junk.yaml"
    path.write_bytes(junk)
    rc, err = run_in_process(capsys, path)
    assert str(path) in one_line(rc, err)


# ------------------------------------------------------------------------- one test per escape
def scenario_file(tmp_path: Path, name: str, at: tuple, value: Any) -> Path:
    """Built-in scenario ``name`` with the value at key path ``at`` set, written to tmp_path."""
    doc = mutate(copy.deepcopy(SCENARIOS[name]), at, "set", value)
    path = tmp_path / f"{name}_edited.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    return path


def refused(capsys: Any, *args: str) -> str:
    capsys.readouterr()
    rc = main(list(args))
    return one_line(rc, capsys.readouterr().err)


DISCS = ("world", "random_discs", 0)


def test_a_binary_file_is_not_a_scenario(tmp_path, capsys):
    path = tmp_path / "photo.yaml"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\xff\xfe")
    assert str(path) in refused(capsys, "run", str(path))


def test_a_directory_is_not_a_scenario(tmp_path, capsys):
    line = refused(capsys, "run", str(tmp_path))
    assert str(tmp_path) in line and "directory" in line


def test_a_negative_seed_names_the_option(capsys):
    assert "--seed" in refused(capsys, "run", "mitjans_bug", "--seed", "-1")
    assert "--seeds" in refused(capsys, "bench", "builtin", "-c", "goal", "--seeds", "-1")
    assert "--seeds" in refused(capsys, "bench", "builtin", "-c", "goal", "--seeds", "0")


def test_a_negative_disc_seed_names_the_key(tmp_path, capsys):
    path = scenario_file(tmp_path, "forest", (*DISCS, "seed"), -1)
    assert f"{path}: world.random_discs[0].seed" in refused(capsys, "run", str(path))


def test_bench_out_naming_a_file(tmp_path, capsys):
    out = tmp_path / "results.txt"
    out.write_text("keep me")
    line = refused(capsys, "bench", "builtin", "-c", "goal", "--out", str(out), "-j", "1", "-q")
    assert "--out" in line and str(out) in line
    assert out.read_text() == "keep me"
    sub = str(out / "sub")  # a folder inside a file: the OSError names the path
    assert str(out) in refused(
        capsys, "bench", "builtin", "-c", "goal", "--out", sub, "-j", "1", "-q"
    )


def test_an_unwritable_plot_names_the_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    line = refused(capsys, "run", "mitjans_bug", *SHORT, "--plot", str(blocker / "a.png"))
    assert str(blocker) in line


@pytest.mark.parametrize("count", [10**8, MAX_DISCS + 1])
def test_a_huge_disc_count_is_refused_at_once(tmp_path, capsys, count):
    path = scenario_file(tmp_path, "forest", (*DISCS, "count"), count)
    t = time.perf_counter()
    assert f"{path}: world.random_discs[0].count" in refused(capsys, "run", str(path))
    assert time.perf_counter() - t < 10


def test_discs_that_do_not_fit_are_an_error_saying_how_many_fit(tmp_path, capsys):
    path = scenario_file(tmp_path, "forest", (*DISCS, "count"), 300)
    t = time.perf_counter()
    line = refused(capsys, "run", str(path))
    assert time.perf_counter() - t < 20
    assert f"{path}: world.random_discs[0].count" in line and "300" in line
    assert [n for n in re.findall(r"\d+", line.split(".count", 1)[1]) if 0 < int(n) < 300]


def old_random_discs(rd: Any, rng: Any, keep: list, margin: float) -> list:
    """The placement as it was: one candidate at a time, at most 100 × count of them."""
    x0, y0, x1, y1 = rd.region
    out: list = []
    tries = 0
    while len(out) < rd.count and tries < 100 * max(rd.count, 1):
        tries += 1
        c = rng.uniform([x0, y0], [x1, y1])
        r = float(rng.uniform(*sorted(rd.radius)))
        if any(np.hypot(*(c - p)) < r + rad + margin + rd.clearance for p, rad in keep):
            continue
        if any(np.hypot(*(c - np.asarray(o[:2]))) < r + o[2] + rd.min_gap for o in out):
            continue
        out.append((float(c[0]), float(c[1]), r))
    return out


@pytest.mark.parametrize(
    "spec",
    [
        {
            "count": 18,
            "radius": (0.15, 0.3),
            "region": (-2.5, -2.0, 2.5, 2.0),
            "clearance": 0.4,
            "min_gap": 0.5,
        },
        {"count": 40, "radius": (0.3, 0.1), "region": (-4, -3, 4, 3)},
        {"count": 60, "radius": (0.2, 0.2), "region": (-2, -2, 2, 2)},  # more than fit
    ],
)
def test_the_batched_placement_places_the_discs_of_one_by_one(spec):
    rd = RandomDiscsSpec(**spec)
    keep = [
        (np.array([-4.0, 0.0]), 0.15),
        (np.array([4.0, 0.0]), 0.15),
        (np.array([0.0, 0.3]), 0.3),
    ]
    for seed in range(3):
        old = old_random_discs(rd, np.random.default_rng(seed), keep, 0.05)
        new = [
            (*o.shape.center, o.shape.radius)
            for o in _random_discs(rd, np.random.default_rng(seed), keep, 0.05)
        ]
        assert new[: len(old)] == old  # the same discs, bit for bit
        assert len(old) < rd.count or len(new) == len(
            old
        )  # more candidates only add to a short one


def test_the_built_in_forest_places_all_its_discs():
    sc = load("forest")
    for seed in range(60):  # 17 of 18 at seed 23 before
        assert len(sc.world(seed).obstacles) == 18


@pytest.mark.parametrize("bad", [math.nan, math.inf, "x"])
def test_a_bad_start_item_is_named(tmp_path, capsys, bad):
    path = scenario_file(tmp_path, "mitjans_bug", ("agents", 0, "start", 0), bad)
    line = refused(capsys, "run", str(path))
    assert f"{path}: agents[0].start[0]" in line and "number" in line and "; or" not in line
    if bad != "x":
        assert "finite" in line


@pytest.mark.parametrize(
    "at, value, key",
    [
        (("sim", "dt"), 1e-9, "sim"),
        (("agents", 0, "sensors", "scan", "n_beams"), 10**12, "agents[0].sensors.scan.n_beams"),
        (
            ("world", "obstacles", 0, "rectangle", "center", 0),
            1e308,
            "world.obstacles[0].rectangle.center[0]",
        ),
        (("agents", 0, "start", 0), 10**400, "agents[0].start[0]"),
        (("agents", 0, "goal_tolerance"), 1e12, "agents[0].goal_tolerance"),
        (
            ("world", "obstacles", 0, "rectangle", "size", 0),
            1e-300,
            "world.obstacles[0].rectangle.size",
        ),
    ],
)
def test_legal_looking_but_absurd_numbers_are_bounded(tmp_path, capsys, at, value, key):
    path = scenario_file(tmp_path, "mitjans_bug", at, value)
    assert f"{path}: {key}" in refused(capsys, "run", str(path))


def test_a_tiny_dt_given_on_the_command_line_is_bounded(capsys):
    assert "sim" in refused(capsys, "run", "mitjans_bug", "--set", "sim.dt=0.000000001")


def test_a_polygon_with_a_repeated_vertex_and_empty_waypoints(tmp_path, capsys):
    vertex = ("world", "obstacles", 0, "polygon", "vertices", 2, 0)
    path = scenario_file(tmp_path, "u_trap", vertex, -0.5)  # the same point as vertex 1
    assert f"{path}: world.obstacles[0].polygon.vertices" in refused(capsys, "run", str(path))
    path = scenario_file(tmp_path, "crossing", ("world", "obstacles", 0, "motion", "waypoints"), [])
    assert f"{path}: world.obstacles[0].motion.waypoints" in refused(capsys, "run", str(path))


def test_the_shortest_path_of_a_far_start_is_bounded_in_time():
    world = load("mitjans_bug").world(0)
    t = time.perf_counter()
    _, length = shortest_path(world, [-20000.0, 0.0], [3.0, 1.0], 0.15)
    assert time.perf_counter() - t < 20
    assert 20003 <= length < 20010


def test_odd_text_in_a_message_stays_on_one_bounded_line(tmp_path, capsys):
    path = tmp_path / "odd.yaml"
    agents = [{"start": [0, 0], "goal": [1, 0]}]
    path.write_text(yaml.safe_dump({"agents": agents, "bad\nkey": 1}))
    assert "bad key" in refused(capsys, "run", str(path))
    path.write_text(yaml.safe_dump({"agents": agents, "world": list(range(5000))}))
    assert str(path) in refused(capsys, "run", str(path))  # the repr of 5000 numbers is cut
    path.write_text("agents: [{start: [" + "9" * 5000 + ", 0], goal: [1, 0]}]\n")
    assert str(path) in refused(capsys, "run", str(path))


def test_yaml_alias_bombs_and_cycles_are_refused_at_once(tmp_path, capsys):
    items = ["&a0 [x, x, x, x, x, x, x, x, x, x]"]
    items += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, 9)]
    agents = "agents: [{start: [0, 0], goal: [1, 0]}]\n"
    path = tmp_path / "bomb.yaml"
    for text in ["description: [" + ", ".join(items) + "]\n", "description: &a [*a]\n"]:
        path.write_text(agents + text)
        t = time.perf_counter()
        assert str(path) in refused(capsys, "run", str(path))  # not a repr of 10**9 items
        assert time.perf_counter() - t < 10


@pytest.mark.parametrize(
    "text", ["k_rep: 2020-13-01\n", "k_rep: " + "9" * 5000 + "\n", "[" * 5000 + "]" * 5000 + "\n"]
)
def test_yaml_that_python_cannot_hold_is_one_line(tmp_path, capsys, text):
    path = (
        tmp_path / "odd.yaml"
    )  # a date that is none, 5000 digits, nesting past the recursion limit
    path.write_text(text)
    assert str(path) in refused(capsys, "run", str(path))
    assert f"--params {path}" in refused(
        capsys, "run", "mitjans_bug", *SHORT, "--params", str(path)
    )
    assert "k_rep" in refused(capsys, "run", "mitjans_bug", *SHORT, "--set", "k_rep=2020-13-01")


def test_main_reports_yaml_and_os_errors_but_not_bugs(monkeypatch, capsys):
    import sidestep.scenarios

    def raises(exc: BaseException) -> Any:
        def load(name: str) -> Any:
            raise exc

        return load

    monkeypatch.setattr(sidestep.scenarios, "load", raises(yaml.YAMLError("tab in line 3")))
    assert "tab in line 3" in refused(capsys, "run", "x")
    denied = PermissionError(13, "Permission denied", "/x/y")
    monkeypatch.setattr(sidestep.scenarios, "load", raises(denied))
    assert "/x/y: Permission denied" in refused(capsys, "run", "x")
    monkeypatch.setattr(sidestep.scenarios, "load", raises(KeyboardInterrupt()))
    assert main(["run", "x"]) == 130
    monkeypatch.setattr(sidestep.scenarios, "load", raises(ZeroDivisionError("a bug")))
    with pytest.raises(ZeroDivisionError):  # a bug keeps its traceback
        main(["run", "x"])


@pytest.mark.parametrize(
    "args",
    [
        ["run", "{junk}"],
        ["run", "{dir}"],
        ["run", "mitjans_bug", "--seed", "-1"],
        ["bench", "builtin", "-c", "goal", "--out", "{junk}"],
    ],
)
def test_in_a_real_process_no_traceback(tmp_path, args):
    junk = tmp_path / "junk.yaml"
    junk.write_bytes(bytes(range(256)) * 4)
    args = [a.format(junk=junk, dir=tmp_path) for a in args]
    env = dict(os.environ, PYTHONPATH=str(SRC), MPLBACKEND="Agg")
    r = subprocess.run(
        [sys.executable, "-m", "sidestep", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    one_line(r.returncode, r.stderr)
    assert r.stdout == ""
