"""The Vector Field Histogram family (seed §1.2.2): VFH and VFH+ (:mod:`.vfh`), VFH*
(:mod:`.vfh_star`) and the seed's own VFH (:mod:`.vfh_seed`), on the histogram grid of
:mod:`.grid` and the polar histograms of :mod:`.histogram`."""

from __future__ import annotations

from .grid import HistogramGrid
from .vfh import (
                  VFH,
                  GridHistogramInfo,
                  HistogramInfo,
                  VFHInfo,
                  VFHParams,
                  VFHPlus,
                  VFHPlusInfo,
                  VFHPlusParams,
)
from .vfh_seed import SeedVFH, SeedVFHInfo, SeedVFHParams
from .vfh_star import LookAheadTree, VFHStar, VFHStarInfo, VFHStarParams

__all__ = ["GridHistogramInfo", "HistogramGrid", "HistogramInfo", "LookAheadTree", "SeedVFH",
           "SeedVFHInfo", "SeedVFHParams", "VFH", "VFHInfo", "VFHParams", "VFHPlus", "VFHPlusInfo",
           "VFHPlusParams", "VFHStar", "VFHStarInfo", "VFHStarParams"]
