"""A receding-horizon search in space-time over the unicycle's motion primitives, against moving
discs predicted ahead and the static obstacles remembered: the planner of
:class:`~.space_time.SpaceTime`.

**The lattice** is the oracle's (:mod:`sidestep.planning.oracle`, a hybrid A* in space-time;
Dolgov, Thrun, Montemerlo & Diebel 2010 for the hybrid A*'s continuous poses merged by cell):
primitives of τ s at a constant command (v, ω), v ∈ {0, v_max/2, v_max}, ω ∈ {−ω_p, 0, ω_p}
with ω_p = Δθ/τ, so that the headings are θ_0 + kΔθ — waiting in place, turning in place (to
back away: the robot does not reverse), driving straight or on an arc
(:class:`sidestep.planning.motions.Primitives`). Time is part of the state, as in the
time-expanded searches of safe-interval path planning (Phillips & Likhachev, "SIPP: Safe
interval path planning for dynamic environments", ICRA 2011): waiting is a move, and a pose is
free or not at a time.

**The predicted discs** (:mod:`.space_time_discs`): disc j at c_j(t), on its arc of constant
turn rate and velocity (eq. (1) there; constant velocity where its heading rate is 0), and the
robot's centre kept R_j(t) from it (eq. (2) there: the disc's and the robot's radii, a margin
m_0, a margin growing by α |u_j| t and, with a bound a_max on the disc's acceleration, by
½ a_max t²).

**The check.** Each primitive is checked in ``substeps`` bins of h = τ/substeps at the bins'
middles, the robot within s = v h/2 of there over the bin: a bin at t is free when

    |p − c_j(t)| > R_j(t) + s   for every disc j,   ρ_s(p) > c_s + s,

ρ_s(p) the distance from the robot's boundary to the nearest remembered static return and c_s
the static clearance; a point off the memory's grid is not free (nothing is known there). A
primitive is kept when every bin is free.

**The search** is a beam search over the time-expanded lattice (a breadth-first A* whose
open list keeps the best B nodes of each time step; Lowerre's beam search, 1976): from the
current pose, every node of step d is expanded by every primitive; the free children are
scored

    f = Σ_bins h [w_m φ(δ_m / d_m) + w_s φ(δ_s / d_s)] + w_t |ω|/ω_p τ + D(p_end) / v_max,

with δ_m = min_j(|p − c_j(t)| − R_j(t)), δ_s = ρ_s(p) − c_s the margins left, φ(z) =
max(0, 1 − z)² a proximity cost within d_m, d_s of the limits, w_t a small cost of turning,
and D the cost-to-go to the goal (m) at the primitive's end; children that share a cell, a
heading and the time step are merged (the lowest f kept) and the B lowest go on. All nodes of
a step share its time, so the arrival (a bin's end within the goal's tolerance) at the
earliest step wins, else the lowest f at the horizon. Where nothing survives to the horizon,
the nodes that survived longest are taken (the latest collision, the most time to replan); where
no primitive is free even now, the one free for the most bins. The first primitive of the
chosen path is the command.

**Evasion** (``evade``). Where the least-cost path is struck within ``evade_within`` s, the
robot may already be in an inevitable collision state for the goal-directed paths the beam
kept (Fraichard & Asama, "Inevitable collision states — a step towards safer robots?",
Advanced Robotics 2004): the search is run again keeping, at the step where every child is
struck, the primitive struck latest (the most free bins T_c, then the widest disc margin), once
with f as above and once with f = g (no cost-to-go: the beam keeps the nodes farthest from the
discs, fleeing away from the goal if need be), and the path of the latest first contact T_c of
the three is followed — the one that leaves the most time for the discs to turn away and to
replan.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ...core.kernels import compiled
from ...planning.motions import Primitives, primitive_poses
from .space_time_discs import Discs, disc_margins, reach


@dataclass(frozen=True)
class SearchSettings:
    """The lattice and the beam (see the module's docstring)."""

    step: float = 0.2  # τ (s)
    substeps: int = 4  # bins per primitive
    horizon: float = 3.0  # s
    beam: int = 120  # B: nodes kept per time step
    cell: float = 0.25  # m: children in one cell, heading and step are merged
    speeds: tuple[float, ...] = (0.0, 0.5, 1.0)  # fractions of v_max
    margin: float = 0.05  # m_0 (m)
    growth: float = 0.1  # α: the margin grows by α·|u_j|·t
    accel: float = 0.0  # a_max (m/s²): the margin grows by ½·a_max·t²
    static_clearance: float = 0.05  # c_s (m)
    moving_weight: float = 5.0  # w_m
    moving_band: float = 0.4  # d_m (m)
    static_weight: float = 5.0  # w_s
    static_band: float = 0.2  # d_s (m)
    turn_weight: float = 0.02  # w_t
    evade: bool = True  # no path free to the horizon: the one whose first contact is latest
    evade_within: float = 2.0  # s: ... only where the least-cost path is struck this soon


@dataclass(frozen=True)
class Plan:
    """The search's answer: ``controls`` (n, 2) the (v, ω) of the chosen path's primitives,
    ``path`` (n + 1, 3) the poses at their ends from the start, ``arrives`` whether it reaches
    the goal, ``survived`` the primitives of it found free (n where all are), ``expanded``
    nodes."""

    controls: np.ndarray
    path: np.ndarray
    arrives: bool
    survived: int
    expanded: int


@dataclass(frozen=True, eq=False)
class Fields:
    """What the search reads of the static world, on one grid of ``resolution`` m cells from
    ``origin`` (m), indexed (x, y): ``distance`` (nx, ny) from each cell to the nearest
    remembered static return (m) and ``cost_to_go`` D (nx, ny) to the goal (m); a point reads
    the cell ⌊(p − origin)/resolution⌋, clipped to the grid."""

    distance: np.ndarray
    cost_to_go: np.ndarray
    origin: np.ndarray
    resolution: float

    def inside(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Whether each point lies on the grid (off it the search takes nothing as free)."""
        nx, ny = self.distance.shape
        i = np.floor((x - self.origin[0]) / self.resolution)
        j = np.floor((y - self.origin[1]) / self.resolution)
        return (i >= 0) & (i < nx) & (j >= 0) & (j < ny)

    def cells(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nx, ny = self.distance.shape
        i = np.floor((x - self.origin[0]) / self.resolution).astype(np.intp)
        j = np.floor((y - self.origin[1]) / self.resolution).astype(np.intp)
        return np.clip(i, 0, nx - 1), np.clip(j, 0, ny - 1)


@dataclass(frozen=True, eq=False)
class Expansion:
    """Every primitive a from every node n of a time step: ``ok`` (N, A) free in every bin,
    ``penalty`` (N, A) the proximity cost, ``arrive`` (N, A) within the goal's tolerance at a
    bin's end before any bad bin, ``lasting`` (N, A) the free bins before the first bad one plus
    10⁻³ × the least disc margin (clipped to ±1 m), ``qx``, ``qy`` (N, A) its end."""

    ok: np.ndarray
    penalty: np.ndarray
    arrive: np.ndarray
    lasting: np.ndarray
    qx: np.ndarray
    qy: np.ndarray


def expand(
    px: np.ndarray,
    py: np.ndarray,
    k: np.ndarray,
    prim: Primitives,
    t: np.ndarray,
    discs: Discs,
    fields: Fields,
    goal: np.ndarray,
    tolerance: float,
    robot_radius: float,
    cfg: SearchSettings,
) -> Expansion:
    """The primitives from the nodes at (``px``, ``py``) (N,) of heading indexes ``k`` over the
    bins at times ``t`` (S,) (the module's docstring); compiled where numba is
    (:mod:`._space_time_search_jit`)."""
    h = cfg.step / cfg.substeps
    jit = compiled("sidestep.controllers.mpc._space_time_search_jit")
    if jit is not None:
        N, A = len(px), len(prim.controls)
        c = discs.at(t)  # (S, M, 2)
        R = reach(discs, t, robot_radius, cfg.margin, cfg.growth, cfg.accel)  # (S, M)
        ok = np.empty((N, A), dtype=np.bool_)
        arrive = np.empty((N, A), dtype=np.bool_)
        pen, lasting, qx, qy = (np.empty((N, A)) for _ in range(4))
        jit.expand(
            np.ascontiguousarray(px, dtype=float), np.ascontiguousarray(py, dtype=float),
            np.ascontiguousarray(k, dtype=np.int64), prim.mid, prim.end,
            np.ascontiguousarray(prim.slack, dtype=float), h,
            np.ascontiguousarray(c, dtype=float), np.ascontiguousarray(R, dtype=float),
            np.ascontiguousarray(fields.distance, dtype=float),
            float(fields.origin[0]), float(fields.origin[1]), float(fields.resolution),
            robot_radius + cfg.static_clearance, float(goal[0]), float(goal[1]), tolerance,
            cfg.moving_weight, cfg.moving_band, cfg.static_weight, cfg.static_band,
            ok, pen, arrive, lasting, qx, qy,
        )  # fmt: skip
        return Expansion(ok, pen, arrive, lasting, qx, qy)
    mid = prim.mid[k]  # (N, A, S, 2)
    mx, my = px[:, None, None] + mid[..., 0], py[:, None, None] + mid[..., 1]
    end = prim.end[k]
    ex, ey = px[:, None, None] + end[..., 0], py[:, None, None] + end[..., 1]
    sl = prim.slack[None, :, None]
    dm = disc_margins(mx, my, t, discs, robot_radius, cfg) - sl  # (N, A, S)
    i, j = fields.cells(mx, my)
    ds = fields.distance[i, j] - robot_radius - cfg.static_clearance - sl
    ds = np.where(fields.inside(mx, my), ds, -1.0)  # off the grid nothing is known: not free
    free = (dm > 0) & (ds > 0)
    with np.errstate(invalid="ignore"):
        pen = h * (
            cfg.moving_weight * np.maximum(0.0, 1.0 - dm / cfg.moving_band) ** 2
            + cfg.static_weight * np.maximum(0.0, 1.0 - ds / cfg.static_band) ** 2
        ).sum(axis=2)
    near = np.hypot(ex - goal[0], ey - goal[1]) <= tolerance  # (N, A, S)
    prefix = np.cumprod(free, axis=2).astype(bool)
    lasting = prefix.sum(axis=2) + 1e-3 * np.clip(dm.min(axis=2), -1.0, 1.0)
    return Expansion(
        free.all(axis=2), pen, (prefix & near).any(axis=2), lasting, ex[..., -1], ey[..., -1]
    )


def search(
    pose: np.ndarray,
    goal: np.ndarray,
    tolerance: float,
    v_max: float,
    w_max: float,
    robot_radius: float,
    discs: Discs,
    fields: Fields,
    cfg: SearchSettings,
) -> Plan:
    """The path of primitives from ``pose`` (x, y, θ) of the module's docstring, on the
    static obstacles' distances and the cost-to-go of ``fields``. With ``cfg.evade``, where
    no path is free to the horizon the search is run again ranked by the proximity cost alone
    (no cost-to-go: the beam keeps the nodes farthest from the discs), and the path whose
    first contact is later is taken."""
    args = Problem(pose, goal, tolerance, v_max, w_max, robot_radius, discs, fields, cfg)
    plan, score = _search(args, to_go=True, evade=False)
    if not cfg.evade or plan.arrives or score >= cfg.evade_within / cfg.step * cfg.substeps:
        return plan
    expanded = plan.expanded
    for to_go in (True, False):
        other, other_score = _search(args, to_go=to_go, evade=True)
        expanded += other.expanded
        if other_score > score:
            plan, score = other, other_score
    return Plan(plan.controls, plan.path, plan.arrives, plan.survived, expanded)


class Problem(NamedTuple):
    """The arguments of :func:`search`, as its beam search takes them."""

    pose: np.ndarray
    goal: np.ndarray
    tolerance: float
    v_max: float
    w_max: float
    robot_radius: float
    discs: Discs
    fields: Fields
    cfg: SearchSettings


def _search(problem: Problem, to_go: bool, evade: bool) -> tuple[Plan, float]:
    """The beam search of :func:`search` (``to_go``: f includes D/v_max) and its path's free
    bins before the first contact (plus 10⁻³ × its least disc margin in the struck primitive)."""
    pose, goal, tolerance, v_max, w_max, robot_radius, discs, fields, cfg = problem
    tau, sub = cfg.step, cfg.substeps
    h = tau / sub
    n_th = max(4, int(np.ceil(2 * np.pi / (w_max * tau) - 1e-9)))
    prim = Primitives.build(float(pose[2]), n_th, v_max, cfg.speeds, tau, sub)
    depth = max(1, int(round(cfg.horizon / tau)))
    turn_cost = cfg.turn_weight * np.abs(prim.turn) * tau
    bins = (np.arange(sub) + 0.5) * h
    # only the discs that could come within reach of the robot over the horizon
    speed = np.hypot(discs.velocity[:, 0], discs.velocity[:, 1])
    T = cfg.horizon
    span = (v_max + speed * (1 + cfg.growth)) * T + cfg.accel * T * T + discs.radius
    close = np.hypot(discs.centre[:, 0] - pose[0], discs.centre[:, 1] - pose[1]) <= (
        span + robot_radius + 1.0
    )
    near_discs = discs.take(close)
    px, py = np.array([pose[0]], float), np.array([pose[1]], float)
    k = np.zeros(1, dtype=np.int64)
    g = np.zeros(1)
    f_now = np.zeros(1)
    parents: list[np.ndarray] = []
    actions: list[np.ndarray] = []
    expanded = 0
    arrival: tuple[int, int] | None = None  # (step, node) of the chosen arrival
    first_fallback = -1
    evaded = False  # the chain ends in the primitive struck latest (``evade``)
    score = float(depth * sub)
    for d in range(depth):
        expanded += len(px)
        e = expand(
            px, py, k, prim, d * tau + bins, near_discs, fields, goal, tolerance,
            robot_radius, cfg,
        )  # fmt: skip
        ok, arrive = e.ok, e.arrive
        gc = g[:, None] + e.penalty + turn_cost[None]
        if arrive.any():
            i, a = np.nonzero(arrive)
            j = int(np.argmin(gc[i, a]))
            arrival = (d, int(i[j]))
            parents.append(np.array([i[j]]))
            actions.append(np.array([a[j]]))
            break
        if not ok.any():
            if d == 0:  # nothing is free even now: the primitive free for the most bins
                first_fallback = int(np.argmax(e.lasting[0]))
                score = float(e.lasting[0, first_fallback])
            elif evade:  # every path is struck in this step: the latest first contact
                bi, ba = (int(v) for v in np.unravel_index(np.argmax(e.lasting), e.lasting.shape))
                parents.append(np.array([bi]))
                actions.append(np.array([ba]))
                evaded = True
                score = d * sub + float(e.lasting[bi, ba])
            else:
                score = d * sub + float(e.lasting.max())
            break
        i, a = np.nonzero(ok)
        qx, qy = e.qx[i, a], e.qy[i, a]
        kk = (k[i] + prim.turn[a]) % n_th
        gg = gc[i, a]
        f = gg + fields.cost_to_go[fields.cells(qx, qy)] / v_max if to_go else gg
        inv = 1.0 / cfg.cell
        key = (
            np.round(qx * inv).astype(np.int64) * 100003 + np.round(qy * inv).astype(np.int64)
        ) * (64) + kk
        order = np.lexsort((f, key))
        first = np.ones(len(order), bool)
        first[1:] = key[order][1:] != key[order][:-1]
        keep = order[first]
        keep = keep[np.argsort(f[keep], kind="stable")[: cfg.beam]]
        parents.append(i[keep])
        actions.append(a[keep])
        px, py, k, g, f_now = qx[keep], qy[keep], kk[keep], gg[keep], f[keep]
    if first_fallback >= 0:
        chain = [first_fallback]
    elif not actions:
        chain = [0]  # unreachable: the first step always has a fallback or a child
    else:
        node = 0 if arrival is not None or evaded else int(np.argmin(f_now))
        chain = []
        for par, act in zip(reversed(parents), reversed(actions)):
            chain.append(int(act[node]))
            node = int(par[node])
        chain.reverse()
    controls = prim.controls[chain]
    path = primitive_poses(pose, controls, tau)
    survived = 0 if first_fallback >= 0 else len(chain) - int(evaded)
    return Plan(controls, path, arrival is not None, survived, expanded), score


__all__ = [
    "Discs",
    "Expansion",
    "Fields",
    "Plan",
    "SearchSettings",
    "disc_margins",
    "expand",
    "reach",
    "search",
]
