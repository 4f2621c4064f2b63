"""The global dynamic window (Brock & Khatib 1999): the dynamic window of :mod:`.dwa` with the
heading term replaced by progress along NF1, the grassfire navigation function from the goal
over an occupancy grid of what the robot has sensed so far (and an optional prior
``Observation.map``):

    nf1(v, ω) = NF1(p) − min_k NF1(p_k)        (p_k: poses along the arc)

so the window follows the free-space distance to the goal and leaves concave traps (a U-shaped
obstacle) the plain window cannot see out of. With ``use_map`` the grid starts from the prior
map (``Observation.map``) as well, so the wave goes round obstacles before they are sensed. The grid is the robot's configuration space: a
cell is occupied iff its centre lies within the robot's radius of a sensed hit (exact, on
``resolution`` = 0.05 m cells, so every gap the robot fits through keeps free cells), and the
8-connected wave never steps diagonally between two occupied cells
(:func:`sidestep.planning.configuration_space`, :func:`sidestep.planning.nf1`).

Choices beyond the paper (measured on the 20 ``forest`` scenarios, whose gaps leave the robot
a few centimetres): the velocity term spans the whole speed range
(``VelocityCritic(absolute=True)``) and the progress term half the horizon's reach, so a few
centimetres between arcs are not blown up to full weight by the normalisation; and the NF1 is
redone at most every ``nf1_period`` s.

The NF1 is kept up to date incrementally (:class:`sidestep.planning.IncrementalNF1`): the
grid only gains occupied cells between regrowths, so each update repairs the wave counts
behind the newly marked cells alone, with the same values as a whole wavefront (compiled with
the ``fast`` extra; without numba, and with ``nf1_update: full``, the whole numpy wavefront is
spread each time, as the navigation function was first computed).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np

from ...core.params import param, params_model
from ...planning import IncrementalNF1, NavigationFunction, OccupancyGrid, cells_within
from ...world.obstacles import World
from ..base import Observation, register
from .critics import Critic, VelocityCritic, WindowContext
from .dwa import CriticNames, DynamicWindow, DynamicWindowParams, WindowInfo


@dataclass(frozen=True, eq=False, kw_only=True)
class GlobalWindowInfo(WindowInfo):
    """:class:`~.dwa.WindowInfo` and the navigation function the ``nf1`` critic scored."""

    nf1: NavigationFunction  # NF1 (m) over the robot's occupancy grid (``nf1.grid``)


@params_model
class GlobalDynamicWindowParams(DynamicWindowParams):
    critics: CriticNames = param(
        ("nf1", "dist", "velocity"), "the terms of the objective G, by name (nf1 replaces "
        "heading; velocity spans the whole speed range) or as package.module:Class")
    resolution: float = param(0.05, "NF1 grid cell size (m)", gt=0)
    grid_margin: float = param(3.0, "the grid spans the start–goal box grown by this (m)",
                               gt=0)
    inflate: float = param(0.0, "cells whose centre lies within the robot's radius + this (m) "
                           "of a scan hit are occupied (the hits already lie on obstacles "
                           "grown by the world's margin)", ge=0, tune=(0.0, 0.2))
    connectivity: Literal[4, 8] = param(8, "NF1 wavefront neighbourhood (4 or 8; 8 never cuts a corner "
                              "between two occupied cells)")
    nf1_period: float = param(0.25, "the NF1 wavefront is redone at most this often (s) when "
                              "new cells were marked (the scan still decides admissibility)",
                              ge=0)
    nf1_update: Literal["incremental", "full"] = param(
        "incremental", "incremental: repair the NF1 behind newly marked cells (same values, "
        "compiled where numba is installed); full: spread the whole numpy wavefront each time")
    use_map: bool = param(False, "also read Observation.map (a World or an OccupancyGrid) and "
                          "mark its obstacles in the grid before they are sensed")


@register
class GlobalDynamicWindow(DynamicWindow):
    """Brock & Khatib's global dynamic window: progress along NF1 over a sensed grid."""

    name = "global_dwa"
    summary = "global dynamic window: NF1 progress over a grid of sensed hits (Brock 1999)"
    Params = GlobalDynamicWindowParams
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
        self.grid: OccupancyGrid | None = None
        self.nav: NavigationFunction | None = None
        p = self.params
        self.planner = IncrementalNF1(self.goal, p.connectivity, corner_cutting=False,
                                      backend="auto" if p.nf1_update == "incremental" else "numpy")
        self._blocked: list[np.ndarray] = []  # cells marked since the last NF1 update
        self.updates = 0
        self._stale = False
        self._nf1_t = -np.inf

    def stats(self) -> dict[str, float]:
        return {"nf1_updates": float(self.updates)}

    def step_info(self, ctx: WindowContext, **fields: Any) -> GlobalWindowInfo:
        assert ctx.navigation is not None
        return GlobalWindowInfo(**fields, nf1=ctx.navigation)

    def _bounds(self) -> np.ndarray:
        g = self.grid
        assert g is not None
        lo = np.array(g.origin)
        return np.concatenate([lo, lo + np.array(g.shape[::-1]) * g.resolution])

    def _grid_for(self, pose: np.ndarray, prior: Any, edge: float) -> OccupancyGrid:
        """A grid over the start–goal box grown by ``grid_margin`` and over the robot's
        surroundings grown by ``edge`` (by a further metre when the robot neared the old grid's
        edge, so it is not regrown every step), keeping every cell sensed so far and the prior
        map's: an OccupancyGrid's occupied cells, or a World's obstacles as configuration space
        (the cells within the robot's radius + ``inflate`` of an obstacle grown by its margin)."""
        p = self.params
        lo = np.minimum(np.minimum(pose[:2], self.goal) - p.grid_margin,
                        pose[:2] - edge - (1.0 if self.grid is not None else 0.0))
        hi = np.maximum(np.maximum(pose[:2], self.goal) + p.grid_margin,
                        pose[:2] + edge + (1.0 if self.grid is not None else 0.0))
        if self.grid is not None:
            b = self._bounds()
            lo, hi = np.minimum(lo, b[:2]), np.maximum(hi, b[2:])
        grid = OccupancyGrid.empty((lo[0], lo[1], hi[0], hi[1]), p.resolution)
        if isinstance(prior, World):
            prior = OccupancyGrid.from_world(prior, p.resolution, (lo[0], lo[1], hi[0], hi[1]),
                                             inflate=self.robot.radius + p.inflate)
        for known in (self.grid, prior if isinstance(prior, OccupancyGrid) else None):
            if known is not None and known.occupied.any():
                rc = grid.cell(known.center(np.argwhere(known.occupied)))
                ok = grid.inside(rc)
                grid.occupied[rc[ok, 0], rc[ok, 1]] = True
        return grid

    def navigation(self, obs: Observation) -> NavigationFunction:
        """Mark the new scan hits and, when the grid changed, redo the NF1 wavefront."""
        p = self.params
        pose = obs.pose
        changed = False
        edge = 1.0 + (obs.scan.max_range if obs.scan is not None else 0.0)
        if self.grid is None or np.any(pose[:2] - edge < self._bounds()[:2]) or np.any(
            pose[:2] + edge > self._bounds()[2:]
        ):
            self.grid = self._grid_for(pose, obs.map, edge)
            changed = True
        g = self.grid
        if obs.scan is not None and obs.scan.hit.any():
            hits = obs.scan.points(pose)
            moving = self._moving
            if moving is not None and len(moving):  # moving discs would smear over the grid
                hits = hits[~moving.moving_hits]
            rr, cc = cells_within(g, hits, self.robot.radius + p.inflate)
            fresh = ~g.occupied[rr, cc]
            if fresh.any():
                occ = g.occupied.copy()  # the grid the last function was made on stays as it was
                occ[rr[fresh], cc[fresh]] = True
                self.grid = g = OccupancyGrid(occ, g.resolution, g.origin)
                self._blocked.append(np.stack([rr[fresh], cc[fresh]], axis=-1))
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
