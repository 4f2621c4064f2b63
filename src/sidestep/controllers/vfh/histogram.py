"""The polar histograms of the VFH family and the rules that pick a direction from them: VFH's
density histogram, smoothing and valley steering; VFH+'s enlarged, binary and masked histograms,
its candidates and the cost of Mitjans 2014's eq. 1.1 (the equations are in :mod:`.vfh`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ...world.geometry import wrap_angle

TWO_PI = 2.0 * np.pi


def sector_of(angle: np.ndarray | float, n: int) -> np.ndarray:
    """The sector k (centre kα, α = 2π/n) holding world direction ``angle``."""
    return np.rint(np.asarray(angle) * (n / TWO_PI)).astype(int) % n


def sector_distance(c1: np.ndarray | int, c2: np.ndarray | int, n: int) -> np.ndarray:
    """Δ(c1, c2) = min(|c1 − c2|, |c1 − c2 − n|, |c1 − c2 + n|), in sectors."""
    d = np.abs(np.asarray(c1) - np.asarray(c2)) % n
    return np.minimum(d, n - d)


def polar_histogram(
    offsets: np.ndarray, certainty: np.ndarray, n: int, a: float, b: float
) -> np.ndarray:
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


def enlarged_histogram(
    offsets: np.ndarray, certainty: np.ndarray, n: int, r_rs: float, a: float, b: float
) -> np.ndarray:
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
    idx = np.concatenate(
        [lo, np.where(wraps, n, end), np.zeros(int(wraps.sum()), int), end[wraps] - n]
    )
    w = np.concatenate([m, -m, m[wraps], -m[wraps]])
    return np.cumsum(np.bincount(idx, weights=w, minlength=n + 1)[:n])


def binary_histogram(
    h_p: np.ndarray, tau_low: float, tau_high: float, previous: np.ndarray | None
) -> np.ndarray:
    """H^b_k = 1 above τ_high, 0 below τ_low, else its previous value (hysteresis)."""
    prev = np.zeros(len(h_p), bool) if previous is None else previous
    return np.where(h_p > tau_high, True, np.where(h_p < tau_low, False, prev))


def turning_limits(
    offsets: np.ndarray, theta: float, r_right: float, r_left: float, r_rs: float
) -> tuple[float, float]:
    """VFH+'s φ_r ≤ 0 ≤ φ_l (relative to θ): the right- and left-most directions the robot can
    still turn into on its trajectory circles past the obstacle cells ``offsets``."""
    phi_r, phi_l = -np.pi, np.pi
    if len(offsets) == 0:
        return phi_r, phi_l
    s, c = np.sin(theta), np.cos(theta)
    rel = np.asarray(wrap_angle(np.arctan2(offsets[:, 1], offsets[:, 0]) - theta))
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


def direction_cost(
    c: np.ndarray,
    k_t: int,
    k_theta: int,
    k_prev: int | None,
    n: int,
    mu: tuple[float, float, float],
) -> np.ndarray:
    """Mitjans 2014's eq. 1.1: g = μ1·Δ(c, k_t) + μ2·Δ(c, θ/α) + μ3·Δ(c, k_{d,n−1})."""
    g = mu[0] * sector_distance(c, k_t, n) + mu[1] * sector_distance(c, k_theta, n)
    if k_prev is not None:
        g = g + mu[2] * sector_distance(c, k_prev, n)
    return g.astype(float)


def turning_radius(robot_dynamics: Any, v: float) -> float:
    """The tightest circle the robot can turn on at speed v: max(R_min, v/ω_max)."""
    r_min = float(getattr(robot_dynamics, "min_turning_radius", 0.0))
    w_max = float(getattr(robot_dynamics, "max_omega", np.inf))
    return max(r_min, abs(v) / w_max if w_max > 0 else np.inf)


def density_speed(
    v_max: float, v_min: float, h_c: float, h_m: float, omega: float, omega_max: float
) -> float:
    """V = V_max·(1 − min(h_c, h_m)/h_m)·(1 − |Ω|/Ω_max) + V_min."""
    v = v_max * (1.0 - min(h_c, h_m) / h_m)
    turn = 1.0 - min(abs(omega), omega_max) / omega_max if omega_max > 0 else 1.0
    return v * turn + v_min


__all__ = [
    "TWO_PI",
    "binary_histogram",
    "density_speed",
    "direction_cost",
    "enlarged_histogram",
    "masked_histogram",
    "polar_histogram",
    "sector_distance",
    "sector_of",
    "smooth",
    "turning_limits",
    "turning_radius",
    "valleys",
    "vfh_plus_candidates",
    "vfh_steering",
]
