"""What a run that ends ``stuck`` was doing, read from its recent trajectory.

The simulator ends a run ``stuck`` when, for ``stuck_window`` seconds, the closest distance to
the goal has not improved by ``stuck_progress`` and the controller has vouched for no progress
of its own (:meth:`~sidestep.controllers.base.Controller.progress`). Over that window, with
p_k the positions and g the goal, :func:`stuck_reason` names one of:

- **circling the goal**: the bearing of p_k − g winds by at least one full turn,
  |Σ wrap(∠(p_{k+1} − g) − ∠(p_k − g))| ≥ 2π (a unicycle arriving too fast for its turn rate);
- **repeating a loop**: the bearing of p_k round the window's centroid c winds by a full turn
  (a boundary follower going round and round);
- **a local minimum**: every p_k lies within ``rest_radius`` of c, the robot is held where the
  forces on it balance (the potential field's trap, seed eqs. 6-7);
- **oscillating**: the path is at least three times as long as the region it stays in
  (back and forth between the same places);
- otherwise **wandering**: moving about without coming closer.
"""

from __future__ import annotations

import numpy as np

from ..world.geometry import wrap_angle

REST_RADIUS = 0.25  # m: a robot that stays this close to one point is held there


def winding(p: np.ndarray, centre: np.ndarray) -> float:
    """Total signed angle (rad) that the bearing of the points ``p`` (K, 2) round ``centre``
    turns through. A step of a quarter turn or more passes through (or next to) the centre
    and says nothing of the sense of turning: it is left out, so going to and fro through the
    centre winds by nothing."""
    if len(p) < 2:
        return 0.0
    a = np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0])
    da = wrap_angle(np.diff(a))
    return float(np.sum(da[np.abs(da) < np.pi / 2]))


def stuck_reason(p: np.ndarray, goal: np.ndarray, rest_radius: float = REST_RADIUS) -> str:
    """What the robot did over a window of positions ``p`` (K, 2) that brought it no closer to
    ``goal``: a short phrase (see the module docstring)."""
    p = np.asarray(p, dtype=float)[:, :2]
    g = np.asarray(goal, dtype=float)[:2]
    d = np.hypot(p[:, 0] - g[0], p[:, 1] - g[1])
    turns = winding(p, g) / (2 * np.pi)
    if abs(turns) >= 1.0:
        return (f"circling the goal ({abs(turns):.1f} turns, {d.min():.2f}-{d.max():.2f} m "
                f"from it)")
    c = p.mean(axis=0)
    spread = float(np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]).max())
    loops = winding(p, c) / (2 * np.pi)
    if abs(loops) >= 1.0 and spread > rest_radius:
        return f"repeating a loop ({abs(loops):.1f} loops round ({c[0]:.2f}, {c[1]:.2f}))"
    if spread <= rest_radius:
        return (f"a local minimum: held within {spread:.2f} m of ({c[0]:.2f}, {c[1]:.2f}), "
                f"{d[-1]:.2f} m from the goal")
    travelled = float(np.sum(np.hypot(*np.diff(p, axis=0).T)))
    if travelled >= 3 * 2 * spread:
        return (f"oscillating: {travelled:.1f} m travelled within {spread:.2f} m of "
                f"({c[0]:.2f}, {c[1]:.2f})")
    return f"wandering: {travelled:.1f} m travelled, none of it toward the goal"


__all__ = ["stuck_reason", "winding", "REST_RADIUS"]
