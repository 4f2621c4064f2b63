"""The Vector Field Histogram family (Mitjans 2014 §1.2.2): VFH and VFH+ (:mod:`.vfh`), VFH*
(:mod:`.vfh_star`) and Mitjans 2014's own VFH (:mod:`.vfh_mitjans`), on the histogram grid of
:mod:`.grid` and the polar histograms of :mod:`.histogram`."""

from __future__ import annotations

from ...core.deprecation import renamed_attributes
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
from .vfh_mitjans import _RENAMED, MitjansVFH, MitjansVFHInfo, MitjansVFHParams
from .vfh_star import LookAheadTree, VFHStar, VFHStarInfo, VFHStarParams

__getattr__ = renamed_attributes(__name__, _RENAMED, globals())  # the old class names, deprecated

__all__ = [
    "VFH",
    "GridHistogramInfo",
    "HistogramGrid",
    "HistogramInfo",
    "LookAheadTree",
    "MitjansVFH",
    "MitjansVFHInfo",
    "MitjansVFHParams",
    "VFHInfo",
    "VFHParams",
    "VFHPlus",
    "VFHPlusInfo",
    "VFHPlusParams",
    "VFHStar",
    "VFHStarInfo",
    "VFHStarParams",
]
