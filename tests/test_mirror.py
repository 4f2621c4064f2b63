"""The tests mirror the package: a test file in ``tests/world/`` tests ``src/sidestep/world/``,
one in ``tests/controllers/window/`` the window family, and the top of ``tests/`` holds only the
tests of the whole project. A test file cited in the README, the docs, the code or the
benchmarks exists, and so does the test it names."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TESTS = ROOT / "tests"
PACKAGE = ROOT / "src" / "sidestep"
# the tests of the whole project rather than of one part of the package
WHOLE = {
    "test_architecture.py",
    "test_bare_install.py",
    "test_examples.py",
    "test_layers.py",
    "test_mirror.py",
    "test_names.py",
    "test_perf_table.py",
    "test_readme.py",
    "test_registries.py",
}
# folders of tests/ with what the tests share rather than tests of a part
SHARED = {"data"}
# where the project cites its tests (the changelog tells of the files as they were then)
CITING = [
    "README.md",
    "pyproject.toml",
    ".ci/run",
    "docs/**/*.md",
    "src/**/*.py",
    "benchmarks/**/*.py",
    "examples/**/*.py",
    "tests/**/*.py",
]
CITED = re.compile(r"(?<![\w/.])tests/[\w/.-]*\w\.(?:py|yaml|json|npz)(?:::\w+)?")


def _folders() -> list[Path]:
    return sorted(
        d
        for d in TESTS.rglob("*")
        if d.is_dir()
        and not any(part.startswith((".", "__")) for part in d.relative_to(TESTS).parts)
        and d.relative_to(TESTS).parts[0] not in SHARED
    )


def test_each_test_folder_is_a_folder_of_the_package():
    strays = [
        str(d.relative_to(ROOT))
        for d in _folders()
        if not (PACKAGE / d.relative_to(TESTS) / "__init__.py").is_file()
    ]
    assert not strays, (
        f"test folders with no package folder of the same path under src/sidestep: {strays}"
    )


def test_the_top_holds_only_the_tests_of_the_whole_project():
    top = {p.name for p in TESTS.glob("test_*.py")}
    assert top <= WHOLE, (
        f"{sorted(top - WHOLE)}: move each to the folder of the package part it tests "
        "(tests/world/ for src/sidestep/world/, ...)"
    )


def test_no_two_test_files_share_a_name():
    # pytest's default import mode puts each test file's folder on sys.path and imports the file
    # by its bare name (so that a test may import a neighbour's helpers): one name, one file
    seen: dict[str, list[str]] = {}
    for p in TESTS.rglob("*.py"):
        if p.name == "conftest.py":  # pytest tells conftest files apart by their folder
            continue
        seen.setdefault(p.name, []).append(str(p.relative_to(ROOT)))
    twins = {n: ps for n, ps in seen.items() if len(ps) > 1}
    assert not twins, f"rename one of each pair: {twins}"


def test_every_cited_test_exists():
    missing = []
    for pattern in CITING:
        for source in sorted(ROOT.glob(pattern)):
            if ".venv" in source.parts or not source.is_file():
                continue
            for cite in CITED.findall(source.read_text(encoding="utf-8")):
                path, _, name = cite.partition("::")
                target = ROOT / path
                if not target.is_file() or (
                    name
                    and not re.search(
                        rf"^\s*def {name}\(", target.read_text(encoding="utf-8"), re.M
                    )
                ):
                    missing.append(f"{source.relative_to(ROOT)}: {cite}")
    assert not missing, missing
