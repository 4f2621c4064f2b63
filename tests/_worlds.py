"""Scenarios of the tests' own, as the mappings a scenario file holds."""

from __future__ import annotations

from typing import Any


def slot(noise: float, spare: float = 0.03, goal_tolerance: float | None = None) -> dict[str, Any]:
    """A wall across the way with one slot that leaves a disc of radius 0.15 m ``spare`` on
    either side on its centre line (3 cm: 1 cm beyond the window methods' 2 cm clearance); the
    robot drives straight at it from 1.5 m before the wall, with 360 beams of a 2 m lidar of
    range noise σ = ``noise``, at 10 Hz."""
    half = 0.15 + spare
    agent: dict[str, Any] = {
        "start": [-1.5, 0.0, 0.0],
        "goal": [1.5, 0.0],
        "radius": 0.15,
        "sensors": {"scan": {"n_beams": 360, "max_range": 2.0, "noise_std": noise}},
    }
    if goal_tolerance is not None:
        agent["goal_tolerance"] = goal_tolerance
    return {
        "name": "slot",
        "world": {
            "obstacles": [
                {"rectangle": {"center": [0.0, half + 4.0], "size": [0.2, 8.0]}},
                {"rectangle": {"center": [0.0, -half - 4.0], "size": [0.2, 8.0]}},
            ]
        },
        "agents": [agent],
        "sim": {"dt": 0.1, "t_max": 30},
    }
