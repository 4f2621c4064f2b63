"""The Vector Field Histogram family (Mitjans 2014 §1.2.2): VFH, VFH+ and Mitjans 2014's own VFH (§2.2).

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
one; the chosen one minimises Mitjans 2014's eq. 1.1,

    g(c) = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1}),   Δ(c1, c2) = circular |c1 − c2|.

The histogram grid is :mod:`.grid`, the histograms and the valley rules :mod:`.histogram`.
**Mitjans 2014's VFH** (§2.2) is :class:`~.vfh_mitjans.MitjansVFH`; VFH* is in :mod:`.vfh_star`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.params import Spec, param, params_model
from ...world.geometry import wrap_angle
from ..base import Controller, Observation, register
from .grid import HistogramGrid
from .histogram import (
    TWO_PI,
    binary_histogram,
    density_speed,
    direction_cost,
    enlarged_histogram,
    masked_histogram,
    polar_histogram,
    sector_of,
    smooth,
    turning_limits,
    turning_radius,
    vfh_plus_candidates,
    vfh_steering,
)


# ----------------------------------------------------------------------------- parameters
@params_model
class GridParams(Spec):
    cell_size: float = param(0.1, "histogram-grid cell size (m)", gt=0)
    grid_size: int = param(
        101, "histogram grid side (cells); fixed, it scrolls with the robot", ge=1
    )
    increment: float = param(3.0, "certainty added to the cell of a return", gt=0)
    decrement: float = param(1.0, "certainty removed from the cells a beam crosses", ge=0)
    c_max: float = param(15.0, "maximum certainty value of a cell", gt=0)
    window_radius: float = param(
        1.5, "radius d_max of the active window (m)", gt=0, tune=(0.8, 3.0)
    )
    sectors: int = param(72, "number n of polar-histogram sectors (α = 360°/n)", ge=1)
    s_max: int = param(18, "sectors above which a valley is wide", ge=1)
    max_speed: float = param(
        1.0, "V_max (m/s), also capped by the robot's limit", gt=0, tune=(0.3, 2.0)
    )
    min_speed: float = param(0.05, "V_min (m/s) added after the density and turn reductions", ge=0)
    k_omega: float = param(
        3.0, "heading gain k_ω (1/s): Ω = k_ω·wrap(θ* − θ)", gt=0, tune=(1.0, 8.0), log=True
    )


@params_model
class VFHParams(GridParams):
    a: float = param(1.0, "magnitude constant a of m = c²(a − b·d); b = a/d_max", gt=0)
    smoothing: int = param(3, "smoothing half-width l (sectors)", ge=0)
    threshold: float = param(150.0, "valley threshold τ on the smoothed density", gt=0)
    h_m: float = param(600.0, "density h_m at which the speed drops to V_min", gt=0)


# ------------------------------------------------------------------------------------ info
@dataclass(frozen=True, eq=False, kw_only=True)
class HistogramInfo:
    """``controller.info`` of every member of the VFH family at one step: the polar histogram
    of n sectors (world directions) and the choice made on it."""

    sector_angles: np.ndarray  # (n,) world direction (rad) of each sector
    histogram: np.ndarray  # (n,) H: VFH's density, VFH+'s primary H^p, Mitjans 2014's ranges (m)
    threshold: float  # the level at which a sector is blocked (τ, τ_high, or the free range, m)
    blocked: np.ndarray  # (n,) bool: the sectors not open to the robot
    target_sector: int  # k_t, the sector toward the goal
    candidates: np.ndarray  # (m,) int: the candidate sectors
    chosen_sector: int | None  # the sector steered to; None when none is free
    chosen: float | None  # its world direction (rad)
    speed: float  # the commanded speed (m/s)


@dataclass(frozen=True, eq=False, kw_only=True)
class GridHistogramInfo(HistogramInfo):
    """:class:`HistogramInfo` of a member built on the histogram grid (vfh, vfh_plus, vfh_star)."""

    grid_shape: tuple[int, int]  # the histogram grid (cells); fixed, it scrolls
    grid_origin: np.ndarray  # (2,) world position (m) of its corner


@dataclass(frozen=True, eq=False, kw_only=True)
class VFHInfo(GridHistogramInfo):
    """``controller.info`` of :class:`VFH`: ``histogram`` is H, thresholded once smoothed."""

    smoothed: np.ndarray  # (n,) H', the smoothed histogram compared with τ = ``threshold``


@dataclass(frozen=True, eq=False, kw_only=True)
class VFHPlusInfo(GridHistogramInfo):
    """``controller.info`` of :class:`VFHPlus`: ``histogram`` is the primary H^p, ``blocked``
    the masked histogram, ``threshold`` τ_high."""

    binary: np.ndarray  # (n,) bool H^b, the hysteresis of τ_low, τ_high
    masked: np.ndarray  # (n,) bool H^m: H^b and what the robot cannot turn into
    tau_low: float
    tau_high: float
    phi_right: float  # the right and left turning limits φ_r, φ_l (rad, robot frame)
    phi_left: float
    turning_radius: float  # r (m) of the trajectory circles of the mask
    costs: np.ndarray  # (m,) g(c) of each candidate (eq. 1.1)


# ------------------------------------------------------------------------------ the grid base
class _GridController(Controller):
    """Keeps the histogram grid; subclasses turn its active window into a direction."""

    @property
    def needs(self) -> frozenset[str]:
        return frozenset({"scan"})

    def reset(self, goal: np.ndarray, robot: Any = None) -> None:
        super().reset(goal, robot)
        p = self.params
        self.grid = HistogramGrid(
            p.cell_size,
            p.grid_size,
            p.increment,
            p.decrement,
            p.c_max,
            recentre_distance=max(p.cell_size, 0.1 * p.grid_size * p.cell_size),
        )
        self.k_prev: int | None = None

    def sense(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        if obs.scan is None:
            raise ValueError(f"{self.name} needs a RangeFinder scan")
        self.grid.update(obs.pose, obs.scan)
        return self.grid.active_cells(obs.pose[:2], self.params.window_radius)

    def goal_sector(self, obs: Observation) -> int:
        d = self.goal - obs.pose[:2]
        return int(sector_of(np.arctan2(d[1], d[0]), self.params.sectors))

    def command(
        self, obs: Observation, k: int | None, h_ahead: float, h_m: float
    ) -> tuple[np.ndarray, float]:
        """Steer toward sector k at the density-reduced speed; turn in place without one. The
        input and the speed (m/s)."""
        p = self.params
        dyn = self.dynamics
        v_max = min(p.max_speed, float(getattr(dyn, "max_speed", p.max_speed)))
        w_max = float(getattr(dyn, "max_omega", 2.0))
        if k is None:  # no free valley: stop and turn toward the goal side
            d = self.goal - obs.pose[:2]
            err = wrap_angle(np.arctan2(d[1], d[0]) - obs.pose[2])
            return self.drive(obs, 0.0, float(np.sign(err) or 1.0) * w_max), 0.0
        heading = k * TWO_PI / p.sectors
        omega = float(np.clip(p.k_omega * wrap_angle(heading - obs.pose[2]), -w_max, w_max))
        v = min(density_speed(v_max, p.min_speed, h_ahead, h_m, omega, w_max), v_max)
        dist = float(np.hypot(*(self.goal - obs.pose[:2])))
        v = min(v, max(dist, p.min_speed))  # arrive rather than overshoot
        return self.steer(obs, v, heading, p.k_omega), v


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
        self.k_prev = k
        k_c = int(sector_of(obs.pose[2], p.sectors))
        u, v = self.command(obs, k, float(h_s[k_c]), p.h_m)
        self.info = VFHInfo(
            sector_angles=sectors,
            histogram=h,
            smoothed=h_s,
            threshold=p.threshold,
            blocked=blocked,
            target_sector=k_t,
            candidates=np.array([] if k is None else [k], int),
            chosen_sector=k,
            chosen=None if k is None else float(sectors[k]),
            speed=v,
            grid_shape=self.grid.cv.shape,
            grid_origin=self.grid.origin.copy(),
        )
        return u


# ---------------------------------------------------------------------------------- VFH+
@params_model
class VFHPlusParams(GridParams):
    safety: float = param(
        0.1, "safety distance d_s added to the robot radius (m)", ge=0, tune=(0.0, 0.3)
    )
    b: float = param(1.0, "magnitude constant b of m = c²(a − b·d²) (1/m²); a = 1 + b·d_max²", ge=0)
    tau_low: float = param(
        200.0, "lower threshold τ_low of the binary histogram", gt=0, tune=(50.0, 400.0), log=True
    )
    tau_high: float = param(
        400.0,
        "upper threshold τ_high of the binary histogram",
        gt=0,
        tune=(400.0, 2000.0),
        log=True,
    )
    mu1: float = param(
        5.0, "weight μ1 of the deviation from the goal direction", ge=0, tune=(1.0, 10.0)
    )
    mu2: float = param(2.0, "weight μ2 of the deviation from the heading", ge=0, tune=(0.0, 5.0))
    mu3: float = param(
        2.0, "weight μ3 of the deviation from the previous choice", ge=0, tune=(0.0, 5.0)
    )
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

    def histograms(
        self,
        offsets: np.ndarray,
        cv: np.ndarray,
        theta: float,
        v: float,
        previous: np.ndarray | None,
    ) -> MaskedHistogram:
        """Primary, binary and masked histograms at a pose, the cells given as offsets."""
        p = self.params
        a = 1.0 + p.b * p.window_radius**2
        h_p = enlarged_histogram(offsets, cv, p.sectors, self.r_rs, a, p.b)
        h_b = binary_histogram(h_p, p.tau_low, p.tau_high, previous)
        r = turning_radius(self.dynamics, v)
        phi_r, phi_l = turning_limits(offsets, theta, r, r, self.r_rs)
        return MaskedHistogram(
            h_p, h_b, masked_histogram(h_b, theta, phi_r, phi_l), phi_r, phi_l, r
        )

    def choose(
        self, blocked: np.ndarray, k_t: int, k_theta: int, k_prev: int | None
    ) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        cand = vfh_plus_candidates(blocked, k_t, p.s_max)
        cost = direction_cost(cand, k_t, k_theta, k_prev, p.sectors, (p.mu1, p.mu2, p.mu3))
        return cand, cost

    def stage_info(self, hm: MaskedHistogram) -> dict[str, Any]:
        """The fields of :class:`VFHPlusInfo` that come from the histogram stages."""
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
        self.k_prev = k
        u, v = self.command(obs, k, float(hm.primary[k_theta]), p.h_m)
        self.info = VFHPlusInfo(
            **self.stage_info(hm),
            target_sector=k_t,
            candidates=cand,
            costs=cost,
            chosen_sector=k,
            chosen=None if k is None else float(k * TWO_PI / p.sectors),
            speed=v,
        )
        return u


__all__ = [
    "VFH",
    "GridHistogramInfo",
    "GridParams",
    "HistogramInfo",
    "MaskedHistogram",
    "VFHInfo",
    "VFHParams",
    "VFHPlus",
    "VFHPlusInfo",
    "VFHPlusParams",
]
