"""The global dynamic window (Brock & Khatib 1999): the dynamic window of :mod:`.dwa` with the
heading term replaced by progress along NF1, the grassfire navigation function from the goal
over an occupancy grid of what the robot has sensed so far (and an optional prior
``Observation.map``):

    nf1(v, ω) = NF1(p) − min_k NF1(p_k)        (p_k: poses along the arc)

so the window follows the free-space distance to the goal and leaves concave traps (a U-shaped
obstacle) the plain window cannot see out of. With ``use_map`` the grid starts from the prior
map (``Observation.map``) as well, so the wave goes round obstacles before they are sensed. The
grid is the shared rolling costmap's (:mod:`sidestep.planning.costmap`, built once per step) in
the robot's configuration space: a cell is occupied iff its centre lies within the robot's
radius + ``inflate`` of a sensed hit (exact, on ``resolution`` = 0.05 m cells, so every gap
the robot fits through keeps free cells; ``clearance`` is the arcs' own margin, kept by the
admissibility test as in :mod:`.dwa`), and the 8-connected wave never steps diagonally between two occupied
cells (:func:`sidestep.planning.cells_within`, :func:`sidestep.planning.nf1`).

Choices beyond the paper (measured on the 20 ``forest`` scenarios, whose gaps leave the robot
a few centimetres): the velocity term spans the whole speed range
(``VelocityCritic(absolute=True)``) and the progress term half the horizon's reach, so a few
centimetres between arcs are not blown up to full weight by the normalisation; and the NF1 is
redone at most every ``nf1_period`` s.

The NF1 is kept up to date incrementally (:class:`sidestep.planning.IncrementalNF1`): the
grid gains occupied cells, and grows on its own lattice as the robot nears its border, so each
update repairs the wave counts behind the newly marked cells, or carries them over to the
grown grid and spreads them into the new cells, with the same values as a whole wavefront
(compiled with the ``fast`` extra; without numba, and with ``nf1_update: full``, the whole numpy
wavefront is spread each time, as the navigation function was first computed).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, ClassVar, Literal

import numpy as np

from ...core.params import param, params_model
from ...planning import IncrementalNF1, NavigationFunction, OccupancyGrid
from ...planning.costmap import Costmap, CostmapConfig
from ..base import Observation, register
from .critics import Critic, VelocityCritic, WindowContext
from .dwa import CriticNames, DynamicWindow, DynamicWindowParams, WindowInfo


@dataclass(frozen=True, eq=False, kw_only=True)
class GlobalWindowInfo(WindowInfo):
    """:class:`~.dwa.WindowInfo` and the navigation function the ``nf1`` critic scored."""

    nf1: NavigationFunction  # NF1 (m) over the robot's occupancy grid (``nf1.grid``)


@params_model
class GlobalDynamicWindowParams(DynamicWindowParams):
    # ``clearance`` is the arcs' margin (the admissibility test's disc), ``inflate`` the grid's
    renamed_params: ClassVar[dict[str, str]] = {"safety_margin": "clearance"}

    critics: CriticNames = param(
        ("nf1", "dist", "velocity"),
        "the terms of the objective G, by name (nf1 replaces "
        "heading; velocity spans the whole speed range) or as package.module:Class",
    )
    resolution: float = param(0.05, "NF1 grid cell size (m)", gt=0)
    grid_margin: float = param(3.0, "the grid spans the start–goal box grown by this (m)", gt=0)
    inflate: float = param(
        0.0,
        "cells whose centre lies within the robot's radius + this (m) "
        "of a scan hit are occupied (the hits already lie on obstacles "
        "grown by the world's margin; the arcs keep ``clearance``)",
        ge=0,
        tune=(0.0, 0.2),
    )
    connectivity: Literal[4, 8] = param(
        8, "NF1 wavefront neighbourhood (4 or 8; 8 never cuts a corner between two occupied cells)"
    )
    nf1_period: float = param(
        0.25,
        "the NF1 wavefront is redone at most this often (s) when "
        "new cells were marked (the scan still decides admissibility)",
        ge=0,
    )
    nf1_update: Literal["incremental", "full"] = param(
        "incremental",
        "incremental: repair the NF1 behind newly marked cells (same values, "
        "compiled where numba is installed); full: spread the whole numpy wavefront each time",
    )
    use_map: bool = param(
        False,
        "also read Observation.map (a World or an OccupancyGrid) and "
        "mark its obstacles in the grid before they are sensed",
    )


@register
class GlobalDynamicWindow(DynamicWindow):
    """Brock & Khatib's global dynamic window: progress along NF1 over a sensed grid."""

    name = "global_dwa"
    summary = "global dynamic window: NF1 progress over a grid of sensed hits (Brock 1999)"
    Params = GlobalDynamicWindowParams
    shared_costmap: Costmap | None = None  # set before reset to read a costmap shared with others

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan", "map"} if self.params.use_map else {"scan"})

    def configure(self, critic: Critic) -> Critic:
        """The velocity term spans the whole speed range here (see the module)."""
        if type(critic) is VelocityCritic:
            return replace(critic, absolute=True)
        return critic

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.costmap = Costmap.for_reader(self.costmap_config(), self.goal, self.shared_costmap)
        self.grid: OccupancyGrid | None = None  # this step's grid of the costmap
        self.nav: NavigationFunction | None = None
        p = self.params
        self.planner = IncrementalNF1(
            self.goal,
            p.connectivity,
            corner_cutting=False,
            backend="auto" if p.nf1_update == "incremental" else "numpy",
        )
        self._blocked: list[np.ndarray] = []  # cells marked since the last NF1 update
        self.updates = 0
        self._stale = False
        self._nf1_t = -np.inf

    def stats(self) -> dict[str, float]:
        return {"nf1_updates": float(self.updates)}

    def step_info(self, ctx: WindowContext, **fields: Any) -> GlobalWindowInfo:
        assert ctx.navigation is not None
        return GlobalWindowInfo(**fields, nf1=ctx.navigation)

    def costmap_config(self) -> CostmapConfig:
        """The shared costmap's layers this controller reads (:mod:`sidestep.planning.costmap`):
        configuration space on ``resolution`` cells — the cells whose centre lies within the
        robot's radius + ``inflate`` of a return (and, with ``use_map``, of a prior World's
        obstacle) — over the start–goal box grown by ``grid_margin`` and the robot's sensor
        reach, regridded as the robot nears the border; never cleared."""
        p = self.params
        reach = self.robot.radius + p.inflate
        return CostmapConfig(
            p.resolution, "regrid", p.grid_margin, reach=reach, prior=p.use_map, prior_reach=reach
        )

    def navigation(self, obs: Observation) -> NavigationFunction:
        """Read this step's costmap (the new scan hits marked, :meth:`Costmap.update`) and, when
        the grid changed, bring the NF1 up to date: the counts carried over to a grown window,
        else a repair behind the cells marked since the last update."""
        p = self.params
        moving = self._moving  # moving discs would smear over the grid: their returns left out
        cm = self.costmap.update(
            obs, moving.moving_hits if moving is not None and len(moving) else None
        )
        self.grid = g = cm.live()
        changed = cm.regridded
        if len(cm.fresh):
            self._blocked.append(cm.fresh)
            self._stale = True
        due = obs.t - self._nf1_t >= p.nf1_period - 1e-9
        if changed or self.nav is None or (self._stale and due):
            blocked = None if changed else np.concatenate(self._blocked or [np.zeros((0, 2), int)])
            self.nav = self.planner.update(g, blocked)
            self._blocked = []
            self.updates += 1
            self._stale, self._nf1_t = False, obs.t
        return self.nav


__all__ = ["GlobalDynamicWindow", "GlobalDynamicWindowParams", "GlobalWindowInfo"]
