"""VFH* (Ulrich & Borenstein 2000): VFH+ with look-ahead verification by A* (Mitjans 2014 §1.2.2).

VFH+ picks the locally cheapest valley, which may lead into a dead end. VFH* checks each
candidate by projecting the robot along it: from the robot's pose, every primary candidate
direction c of the masked histogram (:mod:`.vfh`) gives a projected position a step d_s away,

    p' = p + d_s·(cos c, sin c),    θ' = c,

at which the masked histogram is computed again from the same histogram grid (the robot's
memory), giving that node's projected candidates, down to depth n_g (a look-ahead distance
d_t = n_g·d_s). The tree is searched with A*, f = g + h. The cost of a node is its parent's plus
the discounted VFH+ cost of the direction that reached it,

    g(c_i) = g(c_{i−1}) + λ^{i−1}·[μ1·Δ(c_i, k_t,i) + μ2·Δ(c_i, θ_i/α) + μ3·Δ(c_i, c_{i−1})],

(the primary candidates, i = 1, use the robot's heading and previous choice), λ the discount
factor. The heuristic is the least cost the next step can have, reached by heading straight
for the goal,

    h(c_i) = λ^{i}·min(μ1, μ2 + μ3)·Δ(k_t,i, θ_i/α),

a lower bound (triangle inequality on Δ), so A* stays optimal. A node at depth n_g, or within d_s
of the goal, ends a branch; the first search to pop one stops, and the robot steers the *first*
direction of that branch. Projected histograms have no past, so their binary histogram
takes the conservative side of the hysteresis (blocked above τ_low).
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass

import numpy as np

from ...core.params import param, params_model
from ..base import Observation, register
from .histogram import TWO_PI, sector_distance, sector_of
from .vfh import VFHPlusInfo, VFHPlusParams, _VFHPlusBase


@dataclass(frozen=True, eq=False)
class LookAheadTree:
    """The searched look-ahead tree of one step, one entry per node, the root (the robot) first."""

    xy: np.ndarray  # (K, 2) projected positions (m)
    sector: np.ndarray  # (K,) int: the sector that reached each node (−1 at the root)
    depth: np.ndarray  # (K,) int: projected steps from the robot
    parent: np.ndarray  # (K,) int: index of the parent (−1 at the root)
    g: np.ndarray  # (K,) cost so far
    f: np.ndarray  # (K,) g + h
    expanded: np.ndarray  # (K,) bool
    path: np.ndarray  # the nodes of the chosen branch, root excluded
    reached_depth: bool  # the chosen branch reaches n_g (or the goal)
    first: int | None  # the branch's first sector: the direction steered; None without one


@dataclass(frozen=True, eq=False, kw_only=True)
class VFHStarInfo(VFHPlusInfo):
    """``controller.info`` of :class:`VFHStar`: VFH+'s of the robot's pose, and the tree."""

    tree: LookAheadTree


@params_model
class VFHStarParams(VFHPlusParams):
    n_g: int = param(3, "look-ahead depth n_g (projected steps)", ge=1)
    step: float = param(0.5, "projected step d_s (m); look-ahead d_t = n_g·d_s", gt=0)
    discount: float = param(0.8, "discount factor λ of deeper costs", gt=0)
    projected_speed: float = param(
        -1.0,
        "speed (m/s) of the projected robot, which sets its turning radius in the "
        "projected masks; negative: the robot's present speed",
    )
    max_expansions: int = param(200, "A* expansions per step before falling back", ge=1)


@register
class VFHStar(_VFHPlusBase):
    """VFH+ candidates verified by an A* search of projected positions."""

    name = "vfh_star"
    summary = "VFH*: VFH+ candidates checked by an A* look-ahead tree of projected positions"
    Params = VFHStarParams

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        n = p.sectors
        offsets, cv = self.sense(obs)
        theta = float(obs.pose[2])
        v = float(obs.velocity[0])
        hm = self.histograms(offsets, cv, theta, v, self.h_binary)
        self.h_binary = hm.binary
        k_t = self.goal_sector(obs)
        k_theta = int(sector_of(theta, n))
        cand, cost = self.choose(hm.masked, k_t, k_theta, self.k_prev)
        tree = self.search(obs.pose[:2].astype(float), cand, cost, v)
        k = tree.first
        self.k_prev = k
        u, speed = self.command(obs, k, float(hm.primary[k_theta]), p.h_m)
        self.info = VFHStarInfo(
            **self.stage_info(hm),
            target_sector=k_t,
            candidates=cand,
            costs=cost,
            chosen_sector=k,
            chosen=None if k is None else float(k * TWO_PI / n),
            speed=speed,
            tree=tree,
        )
        return u

    def search(self, xy: np.ndarray, cand: np.ndarray, cost: np.ndarray, v: float) -> LookAheadTree:
        """A* over the look-ahead tree; returns the nodes and the first direction of the best
        branch (``first``, None without candidates)."""
        p = self.params
        v_proj = v if p.projected_speed < 0 else p.projected_speed
        tree = _Tree(xy)
        self._add(tree, 0, cand, cost)
        goal_node = -1
        expansions = 0
        while tree.heap and expansions < p.max_expansions:
            _, i = heapq.heappop(tree.heap)
            near = float(np.hypot(*(self.goal - tree.pos[i]))) <= p.step
            if tree.depth[i] >= p.n_g and (near or tree.expanded[i]):
                goal_node = i
                break
            expansions += 1
            tree.expanded[i] = True
            self._expand(tree, i, v_proj)
        return self._branch(tree, goal_node)

    def _add(self, tree: _Tree, par: int, c: np.ndarray, step_cost: np.ndarray) -> None:
        """The children of node ``par`` in the directions ``c`` (sectors), a step d_s away, at
        the cost g of their parent plus ``step_cost``, and with their heuristic h."""
        p = self.params
        n = p.sectors
        mu_h = min(p.mu1, p.mu2 + p.mu3)
        d = tree.depth[par] + 1
        u = np.stack([np.cos(c * TWO_PI / n), np.sin(c * TWO_PI / n)], axis=1)
        new = tree.pos[par] + p.step * u
        to_goal = self.goal - new
        k_goal = sector_of(np.arctan2(to_goal[:, 1], to_goal[:, 0]), n)
        near = np.hypot(to_goal[:, 0], to_goal[:, 1]) <= p.step
        hh = np.where(
            (d >= p.n_g) | near, 0.0, p.discount**d * mu_h * sector_distance(k_goal, c, n)
        )
        for j in range(len(c)):
            i = len(tree.pos)
            tree.pos.append(new[j])
            tree.sector.append(int(c[j]))
            tree.depth.append(p.n_g if near[j] else d)
            tree.parent.append(par)
            tree.g.append(tree.g[par] + float(step_cost[j]))
            tree.h.append(float(hh[j]))
            tree.expanded.append(False)
            heapq.heappush(tree.heap, (tree.g[i] + tree.h[i], i))

    def _expand(self, tree: _Tree, i: int, v_proj: float) -> None:
        """Node i's projected candidates from the masked histogram at its position (the robot's
        grid, no past: the conservative side of the hysteresis), added as its children; a
        verified leaf goes back on the heap, where popping it ends the search."""
        p = self.params
        n = p.sectors
        offsets, cv = self.grid.active_cells(tree.pos[i], p.window_radius)
        th = tree.sector[i] * TWO_PI / n
        hm = self.histograms(offsets, cv, th, v_proj, np.ones(n, bool))
        to_goal = self.goal - tree.pos[i]
        k_t = int(sector_of(np.arctan2(to_goal[1], to_goal[0]), n))
        c, _ = self.choose(hm.masked, k_t, tree.sector[i], None)
        if len(c) == 0:
            return  # a dead end: this branch is dropped
        if tree.depth[i] >= p.n_g:
            heapq.heappush(tree.heap, (tree.g[i] + tree.h[i], i))  # a verified leaf
            return
        dev = sector_distance(c, tree.sector[i], n)
        step_cost = p.discount ** tree.depth[i] * (
            p.mu1 * sector_distance(c, k_t, n) + (p.mu2 + p.mu3) * dev
        )
        self._add(tree, i, c, step_cost)

    def _branch(self, tree: _Tree, goal_node: int) -> LookAheadTree:
        """The tree's arrays and the branch to ``goal_node`` (when no branch reached n_g: the
        deepest, cheapest node found)."""
        p = self.params
        depth_a = np.array(tree.depth)
        f = np.array(tree.g) + np.array(tree.h)
        if goal_node < 0 and len(tree.pos) > 1:
            deepest = depth_a[1:] == depth_a[1:].max()
            goal_node = 1 + int(np.flatnonzero(deepest)[np.argmin(f[1:][deepest])])
        path = []
        i = goal_node
        while i > 0:
            path.append(i)
            i = tree.parent[i]
        path.reverse()
        return LookAheadTree(
            xy=np.array(tree.pos),
            sector=np.array(tree.sector),
            depth=depth_a,
            parent=np.array(tree.parent),
            g=np.array(tree.g),
            f=f,
            expanded=np.array(tree.expanded),
            path=np.array(path, int),
            reached_depth=bool(goal_node > 0 and tree.depth[goal_node] >= p.n_g),
            first=tree.sector[path[0]] if path else None,
        )


class _Tree:
    """The look-ahead tree as growing lists, one entry per node (the root first): position,
    heading sector, depth, parent, cost g, heuristic h, whether expanded; and the A* heap."""

    def __init__(self, xy: np.ndarray) -> None:
        self.pos: list[np.ndarray] = [xy]
        self.sector = [-1]
        self.depth = [0]
        self.parent = [-1]
        self.g = [0.0]
        self.h = [0.0]
        self.expanded = [True]
        self.heap: list[tuple[float, int]] = []


__all__ = ["LookAheadTree", "VFHStar", "VFHStarInfo", "VFHStarParams"]
