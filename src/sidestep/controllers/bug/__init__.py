"""The Bug family (seed §1.2.1): Bug1 and Bug2 (:mod:`.bug`), TangentBug (:mod:`.tangent_bug`)
and the seed's own Bug (:mod:`.bug_seed`), on the scan follower of :mod:`.follow`."""

from __future__ import annotations

from .bug import Bug1, Bug1Info, Bug1Params, Bug2, Bug2Info, Bug2Params, BugParams
from .bug_seed import BugSeed, BugSeedInfo, BugSeedParams
from .follow import BoundaryOdometer, BugBase, BugInfo, FollowParams, mline_offset
from .tangent_bug import TangentBug, TangentBugInfo, TangentBugParams

__all__ = ["BoundaryOdometer", "Bug1", "Bug1Info", "Bug1Params", "Bug2", "Bug2Info", "Bug2Params", "BugBase",
           "BugInfo", "BugParams", "BugSeed", "BugSeedInfo", "BugSeedParams", "FollowParams",
           "TangentBug", "TangentBugInfo", "TangentBugParams", "mline_offset"]
