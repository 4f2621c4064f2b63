"""The Bug family (Mitjans 2014 §1.2.1): Bug1 and Bug2 (:mod:`.bug`), TangentBug (:mod:`.tangent_bug`)
and Mitjans 2014's own Bug (:mod:`.bug_mitjans`), on the scan follower of :mod:`.follow` and its
geometry (:mod:`.geometry`)."""

from __future__ import annotations

from ...core.deprecation import renamed_attributes
from .bug import Bug1, Bug1Info, Bug1Params, Bug2, Bug2Info, Bug2Params, BugParams
from .bug_mitjans import _RENAMED, BugMitjans, BugMitjansInfo, BugMitjansParams
from .follow import BoundaryOdometer, BugBase, BugInfo, FollowParams
from .geometry import mline_offset
from .tangent_bug import TangentBug, TangentBugInfo, TangentBugParams

__getattr__ = renamed_attributes(__name__, _RENAMED, globals())  # the old class names, deprecated

__all__ = [
    "BoundaryOdometer",
    "Bug1",
    "Bug1Info",
    "Bug1Params",
    "Bug2",
    "Bug2Info",
    "Bug2Params",
    "BugBase",
    "BugInfo",
    "BugMitjans",
    "BugMitjansInfo",
    "BugMitjansParams",
    "BugParams",
    "FollowParams",
    "TangentBug",
    "TangentBugInfo",
    "TangentBugParams",
    "mline_offset",
]
