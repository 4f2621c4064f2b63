"""The bench suites' extension point: the :class:`Suite` protocol, the :data:`SUITES` registry
and the :class:`Planner` a suite adds its tasks to.

``sidestep bench NAME`` runs a registered suite; ``sidestep bench package.module:Class`` a
user's :class:`Suite` subclass, imported in every worker by the same name.
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar

from ..controllers.base import controller_class, validate_params
from ..core.errors import SidestepError
from ..core.registry import Registry
from .tasks import Settings, Task

CLASS_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.]*:[A-Za-z_][A-Za-z0-9_.]*$")
"""A user's class, ``package.module:Class``."""


class Planner:
    """What a suite plans with: the command's ``controllers``, ``settings``, ``seeds`` (None:
    the suite's default), BARN ``data`` and ``worlds``, forest ``densities``; and
    :meth:`add`, which adds a scenario's runs, one per controller and seed."""

    def __init__(
        self,
        controllers: Sequence[str],
        settings: Settings,
        seeds: int | None = None,
        data: str | None = None,
        worlds: set[int] | None = None,
        densities: Sequence[float] = (0.15,),
    ) -> None:
        self.controllers, self.settings = list(controllers), settings
        self.seeds, self.data, self.worlds, self.densities = seeds, data, worlds, densities
        self.tasks: list[Task] = []
        self.barn_path: str | None = None

    def add(
        self,
        suite: str,
        scenario: str,
        source: str,
        digest: str,
        n_seeds: int,
        index: int = -1,
        robot: Mapping[str, Any] | None = None,
    ) -> None:
        """The runs of scenario ``scenario`` of ``suite`` (its name as the command gave it):
        every controller, ``n_seeds`` seeds."""
        s = suite_of(suite)
        for c in self.controllers:
            user = dict(self.settings.params.get(c, {}))
            p = validate_params(controller_class(c), s.params(c, user))
            for seed in range(n_seeds):
                self.tasks.append(
                    Task(
                        suite,
                        scenario,
                        source,
                        digest,
                        c,
                        p,
                        seed,
                        index,
                        dict(self.settings.sim),
                        dict(robot or {}),
                        safety=self.settings.safety,
                    )
                )


class Suite:
    """Base of every bench suite. An entry defines:

    - ``name`` (class attribute): its registered name (``sidestep bench NAME``) and
      ``summary``, one line for ``sidestep bench --help``;
    - ``plan(planner, suite)``: add its tasks by ``planner.add(suite, scenario, source, digest,
      n_seeds, index=-1, robot=None)`` (``suite``: the name it was called by, which the tasks
      carry; ``planner.seeds or self.default_seeds`` seeds), reading the planner's options;
      ``source``, ``index`` and ``digest`` are the task's own, to find and pin its world;
    - ``scenario(task)``: the :class:`~sidestep.scenarios.Scenario` a task runs (by default the
      scenario file or built-in scenario ``task.source`` names).

    and may define ``world(task)`` (the world of a task's figures), ``robots(task)`` (how many
    records a task gives), ``params(controller, params)`` (the controller parameters its
    worlds call for), ``record(task, episode, metrics)`` (what a record adds: BARN its world id
    and scores), ``default_seeds``, ``scored`` (its records carry BARN scores),
    ``robot_settings`` (it takes ``--set robot.KEY=VALUE``) and ``group_by`` (a key of its
    records the summary has rows by, e.g. DynaBARN's ``level``). A suite is made without arguments
    in every worker and must be cheap to make. The contract test (``tests/test_registries.py``)
    checks every entry.
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    default_seeds: ClassVar[int] = 1
    scored: ClassVar[bool] = False
    robot_settings: ClassVar[bool] = False
    group_by: ClassVar[str | None] = None

    def plan(self, planner: Planner, suite: str) -> None:
        raise NotImplementedError

    def scenario(self, task: Task) -> Any:
        return load_scenario(task.source)

    def world(self, task: Task) -> Any:
        return self.scenario(task).world(task.seed)

    def robots(self, task: Task) -> int:
        return len(self.scenario(task).agents)

    def params(self, controller: str, params: Mapping[str, Any]) -> dict[str, Any]:
        return dict(params)

    def record(self, task: Task, episode: Any, metrics: Mapping[str, Any]) -> dict[str, Any]:
        return {}


SUITES: Registry[Suite] = Registry("suite", Suite)
"""Every bench suite by name (``builtin``, ``forest``, ``barn``, and those registered with
``@SUITES.register``)."""

FILES = "files"
"""The suite of the scenario files and folders a command names (not a registered name)."""


def is_suite(entry: str) -> bool:
    """Whether a command's entry names a suite (a registered name or ``package.module:Class``
    that is no file) rather than scenario files."""
    return entry in SUITES or (CLASS_NAME.match(entry) is not None and not Path(entry).exists())


@lru_cache(maxsize=64)
def suite_of(name: str) -> Suite:
    """The suite ``name`` names (``files``: scenario files); an unknown one is an error that
    lists the known names."""
    if name == FILES:
        return Files()
    return SUITES.get(name)()


def scored(name: str) -> bool:
    """Whether the records of suite ``name`` carry BARN scores (False for one that no longer
    imports)."""
    try:
        return suite_of(name).scored
    except SidestepError:
        return False


def group_by(name: str) -> str | None:
    """The record key suite ``name``'s summary has rows by (None: none, or no such suite)."""
    try:
        return suite_of(name).group_by
    except SidestepError:
        return None


def digest(path: Path) -> str:
    """What pins a file's content in a task's id."""
    return hashlib.sha1(Path(path).read_bytes()).hexdigest()[:12]


@lru_cache(maxsize=64)
def load_scenario(source: str) -> Any:
    """A scenario by built-in name or file path (cached: every task of it shares one)."""
    from ..scenarios import load

    return load(source)


class Files(Suite):
    """The scenario files the command names: ``plan`` is the bench's own (files and folders)."""

    name = FILES

    def plan(self, planner: Planner, suite: str) -> None:  # the files are planned by the bench
        return None


__all__ = [
    "FILES",
    "SUITES",
    "Files",
    "Planner",
    "Suite",
    "digest",
    "group_by",
    "is_suite",
    "load_scenario",
    "scored",
    "suite_of",
]
