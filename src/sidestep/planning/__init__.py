"""Grid planning: occupancy grids and the configuration space of a disc robot (:mod:`.grids`),
the NF1 grassfire navigation function and its incremental form (:mod:`.nf1`), A* (:mod:`.astar`), and geodesic distances
and the shortest collision-free path of a disc robot (:mod:`.paths`), and the rolling costmap of
sensed returns every grid-reading controller shares (:mod:`.costmap`); an omniscient oracle, the
earliest arrival through a world whose obstacles' future it knows (:mod:`.oracle`, over the
space-time checks of :mod:`.spacetime`).

Layer: above sensors. May import: core, world.
"""

from __future__ import annotations

from .astar import astar
from .costmap import Costmap, CostmapConfig, free_cells, inflation_cost
from .grids import SQRT2, OccupancyGrid, cells_within, configuration_space
from .nf1 import IncrementalNF1, NavigationFunction, nf1
from .paths import descend, geodesic_distance, segment_clearance, shortest_path

__all__ = [
    "SQRT2",
    "Costmap",
    "CostmapConfig",
    "IncrementalNF1",
    "NavigationFunction",
    "OccupancyGrid",
    "astar",
    "cells_within",
    "configuration_space",
    "descend",
    "free_cells",
    "geodesic_distance",
    "inflation_cost",
    "nf1",
    "segment_clearance",
    "shortest_path",
]
