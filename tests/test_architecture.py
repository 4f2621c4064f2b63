"""docs/architecture.md's Python blocks run as written, as the README's do (tests/test_readme.py):
a block whose first line names a file (``# my_nav/controllers.py``) is that file, written where
the blocks that follow import it from; every other block runs, in the page's order."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from sidestep.controllers.base import REGISTRY

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
FILE = re.compile(r"^# ([\w/]+\.py)\n")


def blocks(lang: str = "python") -> list[str]:
    """Every ``lang`` code block of the page, in order."""
    text = DOC.read_text(encoding="utf-8")
    return re.compile(rf"^```{lang}\n(.*?)^```", re.M | re.S).findall(text)


@pytest.fixture
def on_path(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    yield tmp_path
    for m in [m for m in sys.modules if m == "my_nav" or m.startswith("my_nav.")]:
        del sys.modules[m]
    REGISTRY.pop("go_straight")  # registered by the page's controller module


def test_the_pages_python_blocks_run(on_path, capsys):
    files, runs = 0, 0
    for code in blocks():
        m = FILE.match(code)
        if m:
            path = on_path / m.group(1)
            path.parent.mkdir(parents=True, exist_ok=True)
            (path.parent / "__init__.py").touch()
            path.write_text(code, encoding="utf-8")
            files += 1
            continue
        scope: dict = {}
        exec(compile(code, str(DOC), "exec"), scope)
        runs += 1
        out = capsys.readouterr().out
        if "GoStraight" in code:  # the user's controller: made, checked, run by path and name
            assert "'unicycle': 'ok'" in out
            assert out.splitlines()[-2:] == ["reached", "collided"]
        if "StraightAhead" in code:  # the user's critic, weighed from the parameters
            assert "'straight_ahead': 0.3" in out and out.splitlines()[-1] == "reached"
    assert files == 2 and runs >= 3


def test_the_page_names_modules_and_tests_that_exist():
    root = DOC.parents[1]
    text = DOC.read_text(encoding="utf-8")
    for test in set(re.findall(r"`(tests/[\w/]+\.py)`", text)):
        assert (root / test).is_file(), test
    for module in set(re.findall(r"`((?:[a-z0-9_]+/)+[a-z0-9_]+\.(?:py|c))`", text)):
        if module.startswith(("tests/", "my_nav/")):
            continue
        found = [
            p
            for p in (root / "src" / "sidestep").rglob(Path(module).name)
            if p.as_posix().endswith(module)
        ]
        assert found, module
    defined = {
        name
        for f in (root / "tests").rglob("test_*.py")
        for name in re.findall(r"^def (test_\w+)", f.read_text(encoding="utf-8"), re.M)
    }
    for name in set(re.findall(r"`(test_\w+)`", text)):
        assert name in defined, name
