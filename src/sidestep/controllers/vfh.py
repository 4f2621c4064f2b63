"""The Vector Field Histogram family (seed §1.2.2): VFH, VFH+ and the seed's own VFH (§2.2).

**VFH** (Borenstein & Koren 1991). A *histogram grid* C of certainty values c_ij is updated from
every range reading (the cell of the return gains ``increment``, the cells the beam crossed lose
``decrement``, 0 ≤ c ≤ c_max) and kept in memory as the robot moves; here the grid is a fixed
square that scrolls with the robot, so its memory is bounded. The *active window* C* (the cells
within ``window_radius`` d_max of the robot) is mapped to a polar histogram H of n sectors of
α = 2π/n: each active cell is an obstacle vector of direction and magnitude

    β_ij = atan2(y_j − y_0, x_i − x_0),    m_ij = (c*_ij)² · (a − b·d_ij),    a − b·d_max = 0,

and h_k = Σ m_ij over the cells with ⌊β_ij/α⌉ = k. H is smoothed by the triangular filter

    h'_k = Σ_{i=−l..l} (l + 1 − |i|) · h_{k+i} / (2l + 1).

A *valley* is a run of consecutive sectors with h'_k < τ. The valley nearest the target sector
k_t is chosen; with k_n its border nearest k_t, a *wide* valley (more than s_max sectors) is
steered at k_n ± s_max/2 (or k_t itself when it is at least s_max/2 inside), a *narrow* one at
its centre (k_n + k_f)/2. The speed drops with the obstacle density ahead:

    V' = V_max · (1 − min(h'_c, h_m)/h_m),    V = V' · (1 − |Ω|/Ω_max) + V_min.

**VFH+** (Ulrich & Borenstein 1998). Cells are enlarged by r_{r+s} = robot radius + ``safety``:
a cell covers the sectors within γ_ij = arcsin(r_{r+s}/d_ij) of β_ij, with magnitude
m_ij = (c*_ij)²·(a − b·d_ij²), a − b·d_max² = 1. The *binary* histogram has two thresholds:
H^b_k = 1 if H^p_k > τ_high, 0 if H^p_k < τ_low, else its previous value. The *masked* histogram
blocks what the robot cannot turn into: with the trajectory circles of radius r (its minimum
turning radius at its speed, r = max(R_min, v/ω_max)) centred at Δ_r = (r sin θ, −r cos θ) and
Δ_l = (−r sin θ, r cos θ), an obstacle cell with ‖C_ij − Δ_{r,l}‖ < r + r_{r+s} blocks every
direction beyond its own on that side (limits φ_r, φ_l, initially θ + π). Candidate directions are
the centre of a narrow valley, and k_r + s_max/2, k_l − s_max/2 (and k_t if between) of a wide
one; the chosen one minimises the seed's eq. 1.1,

    g(c) = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1}),   Δ(c1, c2) = circular |c1 − c2|.

**The seed's VFH** (§2.2) is in :class:`SeedVFH`; VFH* is in :mod:`.vfh_star`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..params import Spec, param, params_model
from ..geometry import wrap_angle
from ..sensors import Scan
from .base import Controller, Observation, register

TWO_PI = 2.0 * np.pi


# ------------------------------------------------------------------------- histogram grid
class HistogramGrid:
    """The histogram grid C: ``size`` × ``size`` cells of ``cell_size`` m holding certainty
    values in [0, c_max]. It scrolls with the robot by whole cells (what falls off is forgotten),
    so the memory is fixed whatever the distance travelled."""

    def __init__(self, cell_size: float, size: int, increment: float, decrement: float,
                 c_max: float, recentre_distance: float) -> None:
        self.cell_size = cell_size
        self.size = size
        self.increment, self.decrement, self.c_max = increment, decrement, c_max
        self.recentre_distance = recentre_distance
        self.cv = np.zeros((size, size))
        self.origin = np.zeros(2)  # world position of the corner of cell (0, 0)
        self._centred = False

    @property
    def centre(self) -> np.ndarray:
        return self.origin + 0.5 * self.size * self.cell_size

    def recentre(self, xy: np.ndarray) -> None:
        """Scroll so that ``xy`` lies in the middle cell once it strays ``recentre_distance``."""
        if self._centred and np.max(np.abs(xy - self.centre)) < self.recentre_distance:
            return
        cs, n = self.cell_size, self.size
        new_origin = np.floor(xy / cs - 0.5 * n) * cs
        shift = np.rint((new_origin - self.origin) / cs).astype(int)
        if not self._centred or np.any(np.abs(shift) >= n):
            self.cv[:] = 0.0
        else:
            old = self.cv
            self.cv = np.zeros_like(old)
            sx, sy = int(shift[0]), int(shift[1])
            src_x = slice(max(sx, 0), n + min(sx, 0))
            dst_x = slice(max(-sx, 0), n + min(-sx, 0))
            src_y = slice(max(sy, 0), n + min(sy, 0))
            dst_y = slice(max(-sy, 0), n + min(-sy, 0))
            self.cv[dst_x, dst_y] = old[src_x, src_y]
        self.origin = new_origin
        self._centred = True

    def update(self, pose: np.ndarray, scan: Scan) -> None:
        """Fold one scan in: the beams' free cells lose ``decrement``, their return cells gain
        ``increment`` (each cell once per scan), all clipped to [0, c_max]."""
        self.recentre(pose[:2])
        n, cs = self.size, self.cell_size
        a = pose[2] + scan.angles
        cos, sin = np.cos(a) / cs, np.sin(a) / cs
        # pose in cell units; samples every 0.7 cell along each beam, up to a cell before its return
        gx, gy = (pose[0] - self.origin[0]) / cs, (pose[1] - self.origin[1]) / cs
        step = 0.7 * cs
        s = np.arange(0.5 * step, scan.max_range, step)
        fx = np.multiply.outer(cos, s)
        fx += gx
        fy = np.multiply.outer(sin, s)
        fy += gy
        keep = s[None, :] < (scan.ranges[:, None] - cs)
        keep &= (fx >= 0) & (fx < n) & (fy >= 0) & (fy < n)
        idx = fx[keep].astype(np.int64) * n + fy[keep].astype(np.int64)
        flat = self.cv.reshape(-1)
        flat[idx] = np.maximum(flat[idx] - self.decrement, 0.0)
        hit = scan.hit
        if np.any(hit):
            hx = gx + cos[hit] * scan.ranges[hit]
            hy = gy + sin[hit] * scan.ranges[hit]
            inside = (hx >= 0) & (hx < n) & (hy >= 0) & (hy < n)
            idx = hx[inside].astype(np.int64) * n + hy[inside].astype(np.int64)
            flat[idx] = np.minimum(flat[idx] + self.increment, self.c_max)

    def active_cells(self, xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
        """The active window around ``xy``: offsets (K, 2) of the occupied cell centres from
        ``xy`` and their certainty values (K,), for the cells within ``radius``."""
        cs, n = self.cell_size, self.size
        c = np.floor((xy - self.origin) / cs).astype(int)
        w = int(np.ceil(radius / cs)) + 1
        x0, x1 = max(c[0] - w, 0), min(c[0] + w + 1, n)
        y0, y1 = max(c[1] - w, 0), min(c[1] + w + 1, n)
        if x0 >= x1 or y0 >= y1:
            return np.zeros((0, 2)), np.zeros(0)
        sub = self.cv[x0:x1, y0:y1]
        ii, jj = np.nonzero(sub)
        off = np.stack([(ii + x0 + 0.5) * cs, (jj + y0 + 0.5) * cs], axis=1) + (self.origin - xy)
        keep = (off[:, 0] ** 2 + off[:, 1] ** 2) <= radius * radius
        return off[keep], sub[ii[keep], jj[keep]]


# -------------------------------------------------------------------------- polar histogram
def sector_of(angle: np.ndarray | float, n: int) -> np.ndarray:
    """The sector k (centre kα, α = 2π/n) holding world direction ``angle``."""
    return np.rint(np.asarray(angle) * (n / TWO_PI)).astype(int) % n


def sector_distance(c1: np.ndarray | int, c2: np.ndarray | int, n: int) -> np.ndarray:
    """Δ(c1, c2) = min(|c1 − c2|, |c1 − c2 − n|, |c1 − c2 + n|), in sectors."""
    d = np.abs(np.asarray(c1) - np.asarray(c2)) % n
    return np.minimum(d, n - d)


def polar_histogram(offsets: np.ndarray, certainty: np.ndarray, n: int, a: float, b: float) -> np.ndarray:
    """VFH's H: h_k = Σ (c*_ij)²·(a − b·d_ij) over the cells whose direction falls in sector k."""
    d = np.hypot(offsets[:, 0], offsets[:, 1])
    beta = np.arctan2(offsets[:, 1], offsets[:, 0])
    m = certainty**2 * np.maximum(a - b * d, 0.0)
    return np.bincount(sector_of(beta, n), weights=m, minlength=n)


def smooth(h: np.ndarray, l: int) -> np.ndarray:
    """h'_k = Σ_{i=−l..l} (l + 1 − |i|)·h_{k+i} / (2l + 1), circularly."""
    if l <= 0:
        return h.copy()
    w = (l + 1 - np.abs(np.arange(-l, l + 1))) / (2 * l + 1)
    padded = np.concatenate([h[-l:], h, h[:l]])
    return np.convolve(padded, w, mode="valid")


def enlarged_histogram(offsets: np.ndarray, certainty: np.ndarray, n: int, r_rs: float,
                       a: float, b: float) -> np.ndarray:
    """VFH+'s primary histogram: H^p_k = Σ m_ij over the cells whose enlarged arc
    [β_ij − γ_ij, β_ij + γ_ij], γ_ij = arcsin(r_{r+s}/d_ij), holds the sector centre kα."""
    if len(certainty) == 0:
        return np.zeros(n)
    d = np.hypot(offsets[:, 0], offsets[:, 1])
    beta = np.arctan2(offsets[:, 1], offsets[:, 0])
    m = certainty**2 * np.maximum(a - b * d * d, 0.0)
    gamma = np.arcsin(np.minimum(r_rs / np.maximum(d, 1e-9), 1.0))
    gamma = np.where(d <= r_rs, np.pi, gamma)  # a cell inside r_{r+s} blocks every direction
    k_per_rad = n / TWO_PI
    lo = np.ceil((beta - gamma) * k_per_rad - 1e-9).astype(int)
    hi = np.floor((beta + gamma) * k_per_rad + 1e-9).astype(int)
    length = np.clip(hi - lo + 1, 1, n)
    lo %= n
    end = lo + length  # exclusive, on the unwrapped circle [0, 2n)
    wraps = end > n
    # a difference array: +m where the arc starts, −m after it ends (split when it wraps)
    idx = np.concatenate([lo, np.where(wraps, n, end), np.zeros(int(wraps.sum()), int), end[wraps] - n])
    w = np.concatenate([m, -m, m[wraps], -m[wraps]])
    return np.cumsum(np.bincount(idx, weights=w, minlength=n + 1)[:n])


def binary_histogram(h_p: np.ndarray, tau_low: float, tau_high: float,
                     previous: np.ndarray | None) -> np.ndarray:
    """H^b_k = 1 above τ_high, 0 below τ_low, else its previous value (hysteresis)."""
    prev = np.zeros(len(h_p), bool) if previous is None else previous
    return np.where(h_p > tau_high, True, np.where(h_p < tau_low, False, prev))


def turning_limits(offsets: np.ndarray, theta: float, r_right: float, r_left: float,
                   r_rs: float) -> tuple[float, float]:
    """VFH+'s φ_r ≤ 0 ≤ φ_l (relative to θ): the right- and left-most directions the robot can
    still turn into on its trajectory circles past the obstacle cells ``offsets``."""
    phi_r, phi_l = -np.pi, np.pi
    if len(offsets) == 0:
        return phi_r, phi_l
    s, c = np.sin(theta), np.cos(theta)
    rel = wrap_angle(np.arctan2(offsets[:, 1], offsets[:, 0]) - theta)
    d_r = (offsets[:, 0] - r_right * s) ** 2 + (offsets[:, 1] + r_right * c) ** 2
    d_l = (offsets[:, 0] + r_left * s) ** 2 + (offsets[:, 1] - r_left * c) ** 2
    right = (rel < 0) & (d_r < (r_right + r_rs) ** 2)
    left = (rel > 0) & (d_l < (r_left + r_rs) ** 2)
    if np.any(right):
        phi_r = float(np.max(rel[right]))
    if np.any(left):
        phi_l = float(np.min(rel[left]))
    return phi_r, phi_l


def masked_histogram(h_b: np.ndarray, theta: float, phi_r: float, phi_l: float) -> np.ndarray:
    """H^m_k = 0 (free) iff H^b_k = 0 and kα lies in [θ + φ_r, θ + φ_l]; True where blocked."""
    n = len(h_b)
    rel = wrap_angle(np.arange(n) * (TWO_PI / n) - theta)
    return h_b | (rel < phi_r - 1e-12) | (rel > phi_l + 1e-12)


def valleys(blocked: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Runs of free sectors of a circular histogram: their first sectors and lengths (a
    length of n means every sector is free)."""
    n = len(blocked)
    if not blocked.any():
        return np.array([0]), np.array([n])
    shift = int(np.argmax(blocked))  # rotate so that sector 0 is blocked
    free = ~np.roll(blocked, -shift)
    edges = np.diff(np.concatenate([[0], free.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    lengths = np.flatnonzero(edges == -1) - starts
    return (starts + shift) % n, lengths


def vfh_steering(blocked: np.ndarray, k_t: int, s_max: int) -> int | None:
    """VFH's rule: in the valley nearest k_t, a wide valley is steered s_max/2 inside its near
    border k_n (or at k_t when k_t is that far inside), a narrow one at (k_n + k_f)/2."""
    n = len(blocked)
    starts, lengths = valleys(blocked)
    if len(starts) == 0:
        return None
    if lengths[0] == n:
        return int(k_t)
    # k_t on the unwrapped line of each valley, and its distance to the valley
    off = (k_t - starts) % n
    ends = lengths - 1
    inside = off <= ends
    dist = np.where(inside, 0, np.minimum(off - ends, n - off))
    i = int(np.argmin(dist))
    s, length = int(starts[i]), int(lengths[i])
    if length > s_max:
        lo, hi = s + s_max // 2, s + length - 1 - s_max // 2
        o = int(off[i])
        if not inside[i]:  # k_t outside: o is past the end or before the start
            o = length - 1 if (o - (length - 1)) <= (n - o) else 0
        k = min(max(s + o, lo), hi)
    else:
        k = s + (length - 1) // 2
    return k % n


def vfh_plus_candidates(blocked: np.ndarray, k_t: int, s_max: int) -> np.ndarray:
    """VFH+'s candidates: a narrow valley's centre; a wide one's k_r + s_max/2 and
    k_l − s_max/2, and k_t when it lies between them."""
    n = len(blocked)
    starts, lengths = valleys(blocked)
    if len(starts) == 0:
        return np.zeros(0, int)
    if lengths[0] == n:
        return np.array([k_t % n])
    narrow = lengths <= s_max
    out = [(starts[narrow] + (lengths[narrow] - 1) // 2)]
    ws, wl = starts[~narrow], lengths[~narrow]
    out += [ws + s_max // 2, ws + wl - 1 - s_max // 2]
    off = (k_t - ws) % n
    between = (off >= s_max // 2) & (off <= wl - 1 - s_max // 2)
    out.append(ws[between] + off[between])
    return np.unique(np.concatenate(out) % n)


def direction_cost(c: np.ndarray, k_t: int, k_theta: int, k_prev: int | None, n: int,
                   mu: tuple[float, float, float]) -> np.ndarray:
    """The seed's eq. 1.1: g = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1})."""
    g = mu[0] * sector_distance(c, k_t, n) + mu[1] * sector_distance(c, k_theta, n)
    if k_prev is not None:
        g = g + mu[2] * sector_distance(c, k_prev, n)
    return g.astype(float)


def turning_radius(robot_dynamics: Any, v: float) -> float:
    """The tightest circle the robot can turn on at speed v: max(R_min, v/ω_max)."""
    r_min = float(getattr(robot_dynamics, "min_turning_radius", 0.0))
    w_max = float(getattr(robot_dynamics, "max_omega", np.inf))
    return max(r_min, abs(v) / w_max if w_max > 0 else np.inf)


def density_speed(v_max: float, v_min: float, h_c: float, h_m: float, omega: float,
                  omega_max: float) -> float:
    """V = V_max·(1 − min(h_c, h_m)/h_m)·(1 − |Ω|/Ω_max) + V_min."""
    v = v_max * (1.0 - min(h_c, h_m) / h_m)
    turn = 1.0 - min(abs(omega), omega_max) / omega_max if omega_max > 0 else 1.0
    return v * turn + v_min


# ----------------------------------------------------------------------------- parameters
@params_model
class GridParams(Spec):
    cell_size: float = param(0.1, "histogram-grid cell size (m)", gt=0)
    grid_size: int = param(101, "histogram grid side (cells); fixed, it scrolls with the robot",
                           ge=1)
    increment: float = param(3.0, "certainty added to the cell of a return", gt=0)
    decrement: float = param(1.0, "certainty removed from the cells a beam crosses", ge=0)
    c_max: float = param(15.0, "maximum certainty value of a cell", gt=0)
    window_radius: float = param(1.5, "radius d_max of the active window (m)", gt=0)
    sectors: int = param(72, "number n of polar-histogram sectors (α = 360°/n)", ge=1)
    s_max: int = param(18, "sectors above which a valley is wide", ge=1)
    max_speed: float = param(1.0, "V_max (m/s), also capped by the robot's limit", gt=0)
    min_speed: float = param(0.05, "V_min (m/s) added after the density and turn reductions",
                             ge=0)
    k_omega: float = param(3.0, "heading gain k_ω (1/s): Ω = k_ω·wrap(θ* − θ)", gt=0)


@params_model
class VFHParams(GridParams):
    a: float = param(1.0, "magnitude constant a of m = c²(a − b·d); b = a/d_max", gt=0)
    smoothing: int = param(3, "smoothing half-width l (sectors)", ge=0)
    threshold: float = param(150.0, "valley threshold τ on the smoothed density", gt=0)
    h_m: float = param(600.0, "density h_m at which the speed drops to V_min", gt=0)


# ------------------------------------------------------------------------------ the grid base
class _GridController(Controller):
    """Keeps the histogram grid; subclasses turn its active window into a direction."""

    requires = frozenset({"scan"})

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        p = self.params
        self.grid = HistogramGrid(p.cell_size, p.grid_size, p.increment, p.decrement, p.c_max,
                                  recentre_distance=max(p.cell_size, 0.1 * p.grid_size * p.cell_size))
        self.k_prev: int | None = None

    def sense(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        if obs.scan is None:
            raise ValueError(f"{self.name} needs a RangeFinder scan")
        self.grid.update(obs.pose, obs.scan)
        return self.grid.active_cells(obs.pose[:2], self.params.window_radius)

    def goal_sector(self, obs: Observation) -> int:
        d = self.goal - obs.pose[:2]
        return int(sector_of(np.arctan2(d[1], d[0]), self.params.sectors))

    def command(self, obs: Observation, k: int | None, h_ahead: float, h_m: float) -> np.ndarray:
        """Steer toward sector k at the density-reduced speed; turn in place without one."""
        p = self.params
        dyn = self.dynamics
        v_max = min(p.max_speed, float(getattr(dyn, "max_speed", p.max_speed)))
        w_max = float(getattr(dyn, "max_omega", 2.0))
        if k is None:  # no free valley: stop and turn toward the goal side
            d = self.goal - obs.pose[:2]
            err = wrap_angle(np.arctan2(d[1], d[0]) - obs.pose[2])
            self.info["speed"] = 0.0
            return self.drive(obs, 0.0, float(np.sign(err) or 1.0) * w_max)
        heading = k * TWO_PI / p.sectors
        omega = float(np.clip(p.k_omega * wrap_angle(heading - obs.pose[2]), -w_max, w_max))
        v = min(density_speed(v_max, p.min_speed, h_ahead, h_m, omega, w_max), v_max)
        dist = float(np.hypot(*(self.goal - obs.pose[:2])))
        v = min(v, max(dist, p.min_speed))  # arrive rather than overshoot
        self.info["speed"] = v
        return self.steer(obs, v, heading, p.k_omega)


@register
class VFH(_GridController):
    """Borenstein & Koren's Vector Field Histogram (1991)."""

    name = "vfh"
    summary = "Vector Field Histogram: scrolling certainty grid, polar density histogram, valleys"
    Params = VFHParams

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        offsets, cv = self.sense(obs)
        b = p.a / p.window_radius
        h = polar_histogram(offsets, cv, p.sectors, p.a, b)
        h_s = smooth(h, p.smoothing)
        blocked = h_s >= p.threshold
        k_t = self.goal_sector(obs)
        k = vfh_steering(blocked, k_t, p.s_max)
        sectors = np.arange(p.sectors) * TWO_PI / p.sectors
        self.info = {
            "sector_angles": sectors,
            "histogram": h,
            "smoothed": h_s,
            "threshold": p.threshold,
            "blocked": blocked,
            "target_sector": k_t,
            "candidates": np.array([] if k is None else [k], int),
            "chosen_sector": k,
            "chosen": None if k is None else float(sectors[k]),
            "grid_shape": self.grid.cv.shape,
            "grid_origin": self.grid.origin.copy(),
        }
        self.k_prev = k
        k_c = int(sector_of(obs.pose[2], p.sectors))
        return self.command(obs, k, float(h_s[k_c]), p.h_m)


# ---------------------------------------------------------------------------------- VFH+
@params_model
class VFHPlusParams(GridParams):
    safety: float = param(0.1, "safety distance d_s added to the robot radius (m)", ge=0)
    b: float = param(1.0, "magnitude constant b of m = c²(a − b·d²) (1/m²); a = 1 + b·d_max²",
                     ge=0)
    tau_low: float = param(200.0, "lower threshold τ_low of the binary histogram", gt=0)
    tau_high: float = param(400.0, "upper threshold τ_high of the binary histogram", gt=0)
    mu1: float = param(5.0, "weight μ1 of the deviation from the goal direction", ge=0)
    mu2: float = param(2.0, "weight μ2 of the deviation from the heading", ge=0)
    mu3: float = param(2.0, "weight μ3 of the deviation from the previous choice", ge=0)
    h_m: float = param(1500.0, "primary density h_m at which the speed drops to V_min", gt=0)

    def __post_init__(self) -> None:
        if self.tau_low > self.tau_high:
            raise ValueError(f"tau_low ({self.tau_low}) must not exceed tau_high ({self.tau_high})")


@dataclass(frozen=True)
class MaskedHistogram:
    """The stages of VFH+ at one pose."""

    primary: np.ndarray
    binary: np.ndarray
    masked: np.ndarray
    phi_right: float
    phi_left: float
    radius: float


class _VFHPlusBase(_GridController):
    """The VFH+ histogram stages, shared with VFH*."""

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        self.h_binary: np.ndarray | None = None

    @property
    def r_rs(self) -> float:
        return self.robot.radius + self.params.safety

    def histograms(self, offsets: np.ndarray, cv: np.ndarray, theta: float, v: float,
                   previous: np.ndarray | None) -> MaskedHistogram:
        """Primary, binary and masked histograms at a pose, the cells given as offsets."""
        p = self.params
        a = 1.0 + p.b * p.window_radius**2
        h_p = enlarged_histogram(offsets, cv, p.sectors, self.r_rs, a, p.b)
        h_b = binary_histogram(h_p, p.tau_low, p.tau_high, previous)
        r = turning_radius(self.dynamics, v)
        phi_r, phi_l = turning_limits(offsets, theta, r, r, self.r_rs)
        return MaskedHistogram(h_p, h_b, masked_histogram(h_b, theta, phi_r, phi_l), phi_r, phi_l, r)

    def choose(self, blocked: np.ndarray, k_t: int, k_theta: int, k_prev: int | None
               ) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        cand = vfh_plus_candidates(blocked, k_t, p.s_max)
        cost = direction_cost(cand, k_t, k_theta, k_prev, p.sectors, (p.mu1, p.mu2, p.mu3))
        return cand, cost

    def stage_info(self, hm: MaskedHistogram) -> dict[str, Any]:
        p = self.params
        return {
            "sector_angles": np.arange(p.sectors) * TWO_PI / p.sectors,
            "histogram": hm.primary,
            "binary": hm.binary,
            "masked": hm.masked,
            "blocked": hm.masked,
            "tau_low": p.tau_low,
            "tau_high": p.tau_high,
            "threshold": p.tau_high,
            "phi_right": hm.phi_right,
            "phi_left": hm.phi_left,
            "turning_radius": hm.radius,
            "grid_shape": self.grid.cv.shape,
            "grid_origin": self.grid.origin.copy(),
        }


@register
class VFHPlus(_VFHPlusBase):
    """Ulrich & Borenstein's VFH+ (1998)."""

    name = "vfh_plus"
    summary = "VFH+: enlarged cells, binary hysteresis, turning-radius mask, cost over candidates"
    Params = VFHPlusParams

    def compute(self, obs: Observation) -> np.ndarray:
        p = self.params
        offsets, cv = self.sense(obs)
        theta = float(obs.pose[2])
        hm = self.histograms(offsets, cv, theta, float(obs.velocity[0]), self.h_binary)
        self.h_binary = hm.binary
        k_t = self.goal_sector(obs)
        k_theta = int(sector_of(theta, p.sectors))
        cand, cost = self.choose(hm.masked, k_t, k_theta, self.k_prev)
        k = int(cand[np.argmin(cost)]) if len(cand) else None
        self.info = self.stage_info(hm)
        self.info.update(
            target_sector=k_t, candidates=cand, costs=cost, chosen_sector=k,
            chosen=None if k is None else float(k * TWO_PI / p.sectors),
        )
        self.k_prev = k
        return self.command(obs, k, float(hm.primary[k_theta]), p.h_m)


__all__ = [
    "HistogramGrid", "VFH", "VFHPlus", "VFHParams", "VFHPlusParams", "polar_histogram", "smooth",
    "enlarged_histogram", "binary_histogram", "turning_limits", "masked_histogram", "valleys",
    "vfh_steering", "vfh_plus_candidates", "direction_cost", "sector_of", "sector_distance",
]
