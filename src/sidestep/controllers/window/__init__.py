"""The velocity-space (window) family: the dynamic window (:mod:`.dwa`), the global dynamic
window (:mod:`.global_dwa`) and the curvature-velocity method (:mod:`.cvm`), on their shared
parameters and info (:mod:`.params`), the velocity window (:mod:`.velocity_window`), the arc
geometry (:mod:`.arcs`), the critics (:mod:`.critics`) and the moving-obstacle check
(:mod:`.moving`)."""

from __future__ import annotations

from .arcs import arc_distance, arc_points, arc_pose, curvature, ray_distance
from .critics import (
    WINDOW_CRITICS,
    Critic,
    DistCritic,
    HeadCritic,
    HeadingCritic,
    NF1Critic,
    SpeedCritic,
    VelocityCritic,
    WindowContext,
    WindowCritic,
)
from .cvm import CurvatureVelocity, CurvatureVelocityInfo, CurvatureVelocityParams
from .dwa import DynamicWindow, DynamicWindowParams, WindowInfo, WindowParams
from .global_dwa import GlobalDynamicWindow, GlobalDynamicWindowParams, GlobalWindowInfo
from .velocity_window import Window, dynamic_window, limits_of

__all__ = [
    "WINDOW_CRITICS",
    "Critic",
    "CurvatureVelocity",
    "CurvatureVelocityInfo",
    "CurvatureVelocityParams",
    "DistCritic",
    "DynamicWindow",
    "DynamicWindowParams",
    "GlobalDynamicWindow",
    "GlobalDynamicWindowParams",
    "GlobalWindowInfo",
    "HeadCritic",
    "HeadingCritic",
    "NF1Critic",
    "SpeedCritic",
    "VelocityCritic",
    "Window",
    "WindowContext",
    "WindowCritic",
    "WindowInfo",
    "WindowParams",
    "arc_distance",
    "arc_points",
    "arc_pose",
    "curvature",
    "dynamic_window",
    "limits_of",
    "ray_distance",
]
