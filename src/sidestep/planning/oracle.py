"""An omniscient oracle: the earliest collision-free arrival of a unicycle disc robot through a
world whose obstacles' whole future it knows, found by a time-expanded A* over motion
primitives (a hybrid A* in space-time).

**The robot.** A disc of radius r, ẋ = v cos θ, ẏ = v sin θ, θ̇ = ω, 0 ≤ v ≤ v_max, |ω| ≤ ω_max,
as the simulator's unicycle integrates it (exactly, the command held over a step). No
acceleration limit is modelled (the simulator's plant has none either: it only saturates the
command), so speed changes are instant; a robot that must accelerate can only be later.

**The primitives.** Every primitive lasts τ (``step``, 0.2 s) with a constant command
(v, ω), v ∈ {0, v_max/2, v_max} and ω ∈ {−ω_p, 0, ω_p}: waiting in place, turning in place,
driving straight or on an arc. ω_p = Δθ / τ, where Δθ = 2π / n_θ with n_θ the least number of
headings for which ω_p ≤ ω_max (16 for ω_max = 2 rad/s and τ = 0.2 s: ω_p = 1.96 rad/s), so
the headings are exactly θ_0 + kΔθ. Over a primitive from (x, y, θ) at time t:

    θ(s) = θ + ω s,   x(s) = x + (v/ω)(sin θ(s) − sin θ),   y(s) = y − (v/ω)(cos θ(s) − cos θ)

(straight lines where ω = 0), s ∈ [0, τ]. Positions are continuous (each node keeps its exact
pose); nodes are merged when they share the cell (``cell`` m) of their position, their heading
and their time step — of those, only the first taken from the open list (the nearest the goal)
is expanded: a hybrid A*'s pruning, which keeps the search finite and may miss the
optimum (a later arrival, never an earlier one).

**Collisions.** Each primitive is checked in ``substeps`` bins of h = τ / substeps (0.025 s):
the robot's position at the bin's middle, r + v·h/2 from everything, against the static
shapes exactly and each moving disc's bounding disc over that bin (:mod:`.spacetime`: sampled
at h / ``fine``, plus the motion's top speed times that interval). The check is conservative:
nothing it accepts touches an obstacle at any time; it refuses some paths that would pass
within a few cm of contact.

**Arrival.** The goal is reached at the end of the first bin whose end position lies within
the tolerance of the goal; the arrival time is that time (to h). Time runs from 0 to ``t_max``;
the robot's centre stays within the world's bounds where it has them.

**The search.** A* on f = g + H with g the time and H = max(0, |p − goal| − tolerance) / v_max,
a lower bound (admissible and consistent), ties broken towards the smaller H. The answer is
one of three:

- ``solved``: a collision-free arrival at ``arrival_time``, with its ``path`` — a proof that
  one exists (the check is conservative), and an upper bound on the earliest;
- ``unsolvable``: either the goal is not reachable even ignoring time (a grid of the static
  shapes, each cell counted free if any point of it could be: a proof), or the search ran out
  of nodes before ``t_max`` (no arrival at this resolution);
- ``unknown``: the node limit or the time budget was hit first, which proves nothing.

Not modelled: accelerations, reversing, anything but discs moving; the arrival is the
limit of a robot that knows the future and turns and brakes at once, an optimistic bound on
what a controller can do, not a prediction.
"""

from __future__ import annotations

import heapq
import math
import time
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..world.obstacles import World
from .motions import Primitives, n_headings, sample_controls
from .spacetime import SpaceTime


@dataclass(frozen=True)
class OracleSettings:
    """The lattice and the search's limits (see the module's docstring)."""

    step: float = 0.2  # τ (s): every primitive's duration
    substeps: int = 8  # collision bins per primitive: h = τ / substeps
    fine: int = 10  # samples of a moving obstacle per bin
    cell: float = 0.25  # m: nodes in one cell, heading and time step are merged
    speeds: tuple[float, ...] = (0.0, 0.5, 1.0)  # fractions of v_max
    max_nodes: int = 400_000  # expansions before the answer is ``unknown``
    time_budget: float = 120.0  # s of computing before the answer is ``unknown``


@dataclass(frozen=True)
class OracleAnswer:
    """The oracle's answer: ``status`` (``solved``, ``unsolvable``, ``unknown``),
    ``arrival_time`` (s, where solved), ``path`` (n, 4) rows (t, x, y, θ) at the primitives'
    ends from the start, ``controls`` (n − 1, 2) the (v, ω) of each, ``expanded`` nodes,
    ``seconds`` of computing and a ``reason``."""

    status: str
    arrival_time: float | None = None
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    controls: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    expanded: int = 0
    seconds: float = 0.0
    reason: str = ""

    @property
    def solvable(self) -> bool | None:
        """True (solved), False (unsolvable) or None (unknown)."""
        return {"solved": True, "unsolvable": False}.get(self.status)

    def trajectory(self, dt: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
        """The path's times (k,) and positions (k, 2) every ``dt`` (s) up to the arrival: its
        controls integrated exactly from its start, each held over a step."""
        if not len(self.path):
            return np.zeros(0), np.zeros((0, 2))
        t_end = self.arrival_time if self.arrival_time is not None else self.path[-1, 0]
        step = float(self.path[1, 0]) if len(self.path) > 1 else 0.0
        return sample_controls(self.path[0, 1:], self.controls, step, dt, t_end)

    def as_dict(self) -> dict[str, object]:
        return {
            "status": self.status,
            "solvable": self.solvable,
            "arrival_time": self.arrival_time,
            "expanded": self.expanded,
            "seconds": round(self.seconds, 2),
            "reason": self.reason,
        }


def _reachable(
    space: SpaceTime, start: np.ndarray, goal: np.ndarray, tol: float, bounds: tuple
) -> bool:
    """Whether the goal could be reached ignoring time: a 4-connected flood over cells of
    0.1 m, a cell free where any point of it could hold the robot's centre (its centre's
    clearance of the static shapes > r − half its diagonal)."""
    res = 0.1
    x0, y0, x1, y1 = bounds
    nx, ny = int(math.ceil((x1 - x0) / res)), int(math.ceil((y1 - y0) / res))
    xs = x0 + (np.arange(nx) + 0.5) * res
    ys = y0 + (np.arange(ny) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    pts = np.stack([gx.ravel(), gy.ravel()], axis=1)
    free = (space.static_clearance(pts) > space.radius - res * math.sqrt(0.5)).reshape(nx, ny)
    near = (np.hypot(gx - goal[0], gy - goal[1]) <= tol + res).reshape(nx, ny)
    i = min(max(int((start[0] - x0) / res), 0), nx - 1)
    j = min(max(int((start[1] - y0) / res), 0), ny - 1)
    seen = np.zeros_like(free)
    seen[i, j] = True
    todo = deque([(i, j)])
    while todo:
        i, j = todo.popleft()
        if near[i, j]:
            return True
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < nx and 0 <= b < ny and free[a, b] and not seen[a, b]:
                seen[a, b] = True
                todo.append((a, b))
    return False


def oracle(
    world: World,
    start: Sequence[float],
    goal: Sequence[float],
    *,
    radius: float,
    max_speed: float,
    max_omega: float,
    goal_tolerance: float,
    t_max: float,
    settings: OracleSettings | None = None,
) -> OracleAnswer:
    """The earliest collision-free arrival from ``start`` (x, y, θ) at t = 0 to within
    ``goal_tolerance`` of ``goal`` by ``t_max``, for a disc robot of ``radius`` with the
    unicycle's limits, through ``world`` (its moving circles' whole future known): see the
    module's docstring."""
    cfg = settings or OracleSettings()
    t0 = time.perf_counter()
    s0 = np.asarray(start, dtype=float)
    g = np.asarray(goal, dtype=float)[:2]
    tau, sub = cfg.step, cfg.substeps
    h = tau / sub
    n_steps = int(math.floor(t_max / tau + 1e-9))
    space = SpaceTime.build(world, radius, h, n_steps * tau, cfg.fine)
    bounds = world.bounds
    box = bounds or (
        min(s0[0], g[0]) - 5.0,
        min(s0[1], g[1]) - 5.0,
        max(s0[0], g[0]) + 5.0,
        max(s0[1], g[1]) + 5.0,
    )

    def done(status: str, reason: str, **kw: object) -> OracleAnswer:
        return OracleAnswer(
            status,
            reason=reason,
            seconds=time.perf_counter() - t0,
            **kw,  # type: ignore[arg-type]
        )

    if not space.free(s0[None, :2], np.array([0]), np.array([0.0]))[0]:
        return done("unsolvable", "the start is in collision")
    if math.hypot(*(s0[:2] - g)) <= goal_tolerance:
        return done(
            "solved",
            "the start is within the tolerance",
            arrival_time=0.0,
            path=np.array([[0.0, *s0]]),
        )
    if not _reachable(space, s0, g, goal_tolerance, box):
        return done("unsolvable", "the static shapes wall the goal off")

    n_th = n_headings(max_omega, tau)
    prim = Primitives.build(float(s0[2]), n_th, max_speed, cfg.speeds, tau, sub)
    n_act = len(prim.controls)

    def heur(p: np.ndarray) -> np.ndarray:
        return np.maximum(np.hypot(p[..., 0] - g[0], p[..., 1] - g[1]) - goal_tolerance, 0) / (
            max_speed
        )

    # the nodes, by index: pose, heading index, time step, parent and the action from it
    xs: list[float] = [float(s0[0])]
    ys: list[float] = [float(s0[1])]
    ks: list[int] = [0]
    steps: list[int] = [0]
    parent: list[int] = [-1]
    action: list[int] = [-1]
    arrival: dict[int, float] = {}  # goal nodes: their arrival time
    h0 = float(heur(s0[:2]))
    open_: list[tuple[float, float, int]] = [(h0, h0, 0)]
    closed: set[tuple[int, int, int, int]] = set()
    expanded = 0
    bins_of = np.arange(sub)
    slack = np.repeat(prim.slack, sub)
    inv = 1.0 / cfg.cell
    while open_:
        _, _, node = heapq.heappop(open_)
        if node in arrival:  # the earliest: every open node's f bounds its arrival from below
            return done(
                "solved",
                "",
                arrival_time=arrival[node],
                path=_path(node, xs, ys, ks, steps, parent, arrival, s0[2], n_th, tau),
                controls=prim.controls[[action[n] for n in _chain(node, parent)[1:]]],
                expanded=expanded,
            )
        step, k = steps[node], ks[node]
        key = (int(round(xs[node] * inv)), int(round(ys[node] * inv)), k, step)
        if key in closed:  # a node of that cell, heading and time was expanded: merged
            continue
        closed.add(key)
        expanded += 1
        if expanded > cfg.max_nodes:
            return done("unknown", f"search limit hit: {cfg.max_nodes} nodes", expanded=expanded)
        if not expanded % 1000 and time.perf_counter() - t0 > cfg.time_budget:
            return done("unknown", f"search limit hit: {cfg.time_budget:g} s", expanded=expanded)
        if step >= n_steps:
            continue
        p = np.array([xs[node], ys[node]])
        mids = p + prim.mid[k]  # (a, sub, 2)
        ends = p + prim.end[k]
        ok = space.free(mids.reshape(-1, 2), np.tile(step * sub + bins_of, n_act), slack)
        ok = ok.reshape(n_act, sub)
        if bounds is not None:
            mx, my = mids[..., 0], mids[..., 1]
            ok &= (mx >= bounds[0]) & (mx <= bounds[2]) & (my >= bounds[1]) & (my <= bounds[3])
        # a primitive holds up to its first bad bin; it arrives at the end of the first bin of
        # that prefix whose end lies within the tolerance
        prefix = np.cumprod(ok, axis=1).astype(bool)
        arrive = prefix & (np.hypot(ends[..., 0] - g[0], ends[..., 1] - g[1]) <= goal_tolerance)
        if arrive.any():
            a, j = min(zip(*np.nonzero(arrive)), key=lambda aj: (aj[1], aj[0]))
            t_arr = step * tau + (int(j) + 1) * h
            xs.append(float(ends[a, j, 0]))
            ys.append(float(ends[a, j, 1]))
            ks.append(k)
            steps.append(step)
            parent.append(node)
            action.append(int(a))
            arrival[len(xs) - 1] = t_arr
            heapq.heappush(open_, (t_arr, -1.0, len(xs) - 1))
        for a in np.flatnonzero(prefix[:, -1]):
            q = ends[a, -1]
            kk = (k + int(prim.turn[a])) % n_th
            if (int(round(q[0] * inv)), int(round(q[1] * inv)), kk, step + 1) in closed:
                continue
            xs.append(float(q[0]))
            ys.append(float(q[1]))
            ks.append(kk)
            steps.append(step + 1)
            parent.append(node)
            action.append(int(a))
            hq = float(heur(q))
            heapq.heappush(open_, ((step + 1) * tau + hq, hq, len(xs) - 1))
    return done("unsolvable", f"no arrival by {t_max:g} s at this resolution", expanded=expanded)


def _chain(node: int, parent: list[int]) -> list[int]:
    """The nodes from the start to ``node``."""
    out = []
    while node >= 0:
        out.append(node)
        node = parent[node]
    return out[::-1]


def _path(
    node: int,
    xs: list[float],
    ys: list[float],
    ks: list[int],
    steps: list[int],
    parent: list[int],
    arrival: dict[int, float],
    theta0: float,
    n_th: int,
    tau: float,
) -> np.ndarray:
    """Rows (t, x, y, θ) from the start to the goal node ``node`` (its heading: its parent's,
    the last primitive's turn not counted)."""
    rows = [
        (
            arrival.get(n, steps[n] * tau),
            xs[n],
            ys[n],
            math.remainder(theta0 + 2 * math.pi * ks[n] / n_th, 2 * math.pi),
        )
        for n in _chain(node, parent)
    ]
    return np.array(rows)


__all__ = ["OracleAnswer", "OracleSettings", "oracle"]
