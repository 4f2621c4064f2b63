"""The README's code blocks run as written, so that they cannot drift from the code."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import sidestep
from sidestep.cli.app import main
from sidestep.world.geometry import Circle, Polygon

README = Path(__file__).resolve().parents[1] / "README.md"


def block(heading: str, lang: str) -> str:
    """The first ``lang`` code block after the line that starts with ``heading``."""
    text = README.read_text(encoding="utf-8")
    start = text.index(f"\n{heading}")
    m = re.compile(rf"^```{lang}\n(.*?)^```", re.M | re.S).search(text, start)
    assert m is not None, f"no {lang} block after {heading!r}"
    return m.group(1)


def test_scenario_file_of_the_readme_loads_and_runs(tmp_path, capsys):
    path = tmp_path / "first_world.yaml"
    path.write_text(block("## Scenarios", "yaml"))
    scenario = sidestep.load(path)
    assert scenario.name == "first_world"
    sim = scenario.simulator()
    shapes = [o.shape for o in sim.world.obstacles]
    assert len(shapes) == 3 and all(o.margin == 0.1 for o in sim.world.obstacles)
    assert sum(isinstance(s, Circle) for s in shapes) == 1
    assert sum(isinstance(s, Polygon) for s in shapes) == 2  # the rectangle is a polygon too
    (agent,) = sim.agents
    assert agent.controller.name == "potential_field"
    assert (agent.controller.params.sensing, agent.controller.params.k_rep) == ("scan", 0.4)
    assert agent.dynamics.max_speed == 0.8 and set(agent.sensors) == {"scan"}

    (episode,) = sim.run()
    assert episode.status == "reached", episode.reason
    assert episode.controller == "potential_field" and episode.dt == 0.05
    assert np.min(episode.clearance) > 0

    assert main(["run", str(path)]) == 0  # the command the README gives for it
    assert "reached" in capsys.readouterr().out


def test_controller_on_its_own_block_runs():
    code = block("## A controller on its own", "python")
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    v, omega = scope["v"], scope["omega"]
    assert np.isfinite([v, omega]).all()
    # nothing in the scan and the goal straight ahead: it speeds up (within one period's
    # acceleration) and does not turn away
    assert 0 < v <= 0.6 and abs(omega) < 0.2
    assert scope["controller"].info  # its internals are there for plots


def test_gymnasium_checker_block_runs():
    pytest.importorskip("gymnasium")
    code = block("Gymnasium's environment checker", "python")
    assert "check_env(env.unwrapped" in code
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    from sidestep.envs import NavigateEnv

    assert isinstance(scope["env"].unwrapped, NavigateEnv)
