"""The Vector Field Histogram family (seed §1.2.2): VFH and VFH+ (:mod:`.vfh`), VFH*
(:mod:`.vfh_star`) and the seed's own VFH (:mod:`.vfh_seed`), on the histogram grid of
:mod:`.grid` and the polar histograms of :mod:`.histogram`."""

from __future__ import annotations

from .grid import HistogramGrid
from .vfh import VFH, VFHParams, VFHPlus, VFHPlusParams
from .vfh_seed import SeedVFH, SeedVFHParams
from .vfh_star import VFHStar, VFHStarParams

__all__ = ["HistogramGrid", "SeedVFH", "SeedVFHParams", "VFH", "VFHParams", "VFHPlus",
           "VFHPlusParams", "VFHStar", "VFHStarParams"]
