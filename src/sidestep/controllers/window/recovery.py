"""Two behaviours of the window methods beyond Fox, Burgard & Thrun (1997), for the two ways a
window that sees one period ahead holds a robot in place without meeting anything.

**Closed circles turn like a turn on the spot.** A turn on the spot (v = 0) sweeps nothing, so
its dist is the way it opens: the straight distance free along the heading it reaches after
the horizon, φ = ωT. An arc of small radius ρ = v/|ω| whose circle closes within the cap
(2πρ ≤ ``dist_cap``) and meets nothing counts as free for the whole cap, although the robot on
it only turns in place too. As v → 0 at fixed ω its dist jumps from the cap to the turn's
opening, and in a dead end, where every wider arc meets a wall within a few decimetres, the
maximum of G is that jump: the robot crawls (v ≈ 0.04 m/s) round a circle a few centimetres
wide, turning at the ω that keeps the circle free (≈ 0.5 rad/s) rather than at the rate the
window allows, for seconds (BARN world 207 under the ``jackal_late`` plant: 6 s, until the
run ends stuck). :func:`closed_circles` marks those pairs, and they are scored as the turn on
the spot they tend to, by the way they open: dist(v, ω) = d_ray(ωT), continuous at v = 0.

**Turn away while wedged.** When a scan point lies at the grown disc's edge ahead, every
forward arc is inadmissible and every turn the window reaches within the horizon (|ω|T ≤ ω̇Δt·T,
0.6 rad from rest at BARN's limits) faces it: no turn opens as far as the window's fastest pair
needs to stop, v̂(Δt + headway) + v̂²/(2v̇). Every dist score is then the same, the heading
term alone chooses, and it keeps the robot facing the goal, beyond the obstacle, for good (BARN
world 173, the ideal loop as well). :class:`Escape` then turns on the spot at the window's
fastest rate away from the nearest point, and keeps turning that way until a forward pair is
admissible: the rotate recovery of ROS's navigation stack (Marder-Eppstein et al., ICRA 2010;
Navigation2's ``Spin`` behaviour), taken inside the controller.

Both are settings (:data:`~..latency.Setting`): ``auto`` acts where a plant declares itself
(``Observation.plant``), so the ideal loop runs Fox's window as published; ``true`` everywhere.
Measured in docs/dwa.md ("Held in place").
"""

from __future__ import annotations

import numpy as np

from ..latency import Setting
from ..observation import Observation
from .critics import WindowContext


def wanted(setting: Setting, obs: Observation) -> bool:
    """Whether a behaviour set to ``setting`` acts on ``obs``: ``auto`` where a plant declares
    itself, true always, false never."""
    return obs.plant is not None if setting == "auto" else bool(setting)


def closed_circles(v: np.ndarray, w: np.ndarray, dist: np.ndarray, cap: float) -> np.ndarray:
    """The pairs (v > 0) whose circle, of length 2π·v/|ω|, closes within ``cap`` and is free
    (dist = cap): a robot on one turns in place."""
    with np.errstate(divide="ignore", invalid="ignore"):
        length = 2.0 * np.pi * v / np.abs(w)
    return (v > 0) & (w != 0) & (length <= cap) & (dist >= cap)


def window_stop(v: np.ndarray, dt: float, headway: float, acc: float) -> float:
    """The distance (m) the window's fastest pair needs to be admissible,
    v̂(Δt + headway) + v̂²/(2v̇); 0 when the window has no forward pair."""
    top = float(v.max())
    if top <= 0:
        return 0.0
    return top * (dt + headway) + (top * top / (2.0 * acc) if np.isfinite(acc) else 0.0)


class Escape:
    """The turn away from a wedge (see the module): ``side`` is +1 (left), −1 (right) while
    turning, 0 otherwise."""

    def __init__(self) -> None:
        self.side = 0.0

    def choice(self, ctx: WindowContext, need: float) -> tuple[int, int] | None:
        """The index of the turn on the spot to take, or None (the objective chooses): a turn is
        started when no forward pair is admissible and no admissible turn opens farther than
        ``need`` (m), away from the nearest scan point, and kept until a forward pair is
        admissible."""
        forward = ctx.admissible & (ctx.v > 0)
        turns = ctx.admissible & (ctx.v <= 0)
        if forward.any() or not turns.any():
            self.side = 0.0
            return None
        if not self.side:
            if float(ctx.dist[turns].max()) > need or not len(ctx.points):
                return None
            pts = ctx.points
            nearest = pts[int(np.argmin(np.hypot(pts[:, 0], pts[:, 1])))]
            self.side = -1.0 if np.arctan2(nearest[1], nearest[0]) > 0 else 1.0
        k = np.unravel_index(
            int(np.argmax(np.where(turns, self.side * ctx.w, -np.inf))), ctx.v.shape
        )
        return int(k[0]), int(k[1])


__all__ = ["Escape", "closed_circles", "wanted", "window_stop"]
