"""The compiled form of the potential field's vectorised scan law
(:meth:`sidestep.controllers.field.potential_field.PotentialField.vectorised_compute`; numba,
the ``fast`` extra): the same formulas in the same order as the numpy path, one robot after
another in machine code (a crowd's N robots are a few array operations' worth of numpy calls
each, where the per-call overhead is most of the time).

Per robot, with q = (x, y), θ the heading, q_t the goal, r the radius and the scan's hits:

    i* = argmin_{i: hit} r_i,  q_i = q + r_i* (cos, sin)(θ + φ_i*),  ρ = r_i* − r
    F_att = −k_att (q − q_t),  F_rep = −U'_rep(ρ) (q − q_i)/‖q − q_i‖  (0 without a hit)
    F = F_att + F_rep,  v = k_v ‖F‖ · max(0, cos(∠F − θ)) (with the heading gate),
    ω = k_ω · wrap(∠F − θ),  both saturated

with U'_rep of :mod:`sidestep.controllers.field.potential` (its 5 mm floor included). Imported
only by the compiled backend (:mod:`sidestep.core.kernels`); cached on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .potential import RHO_FLOOR

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def _field(
    pose: np.ndarray,
    goal: np.ndarray,
    radius: np.ndarray,
    ranges: np.ndarray,
    hit: np.ndarray,
    angles: np.ndarray,
    k_att: float,
    k_rep: float,
    rho_0: float,
    k_v: float,
    k_omega: float,
    gate: bool,
    v_lo: float,
    v_hi: float,
    w_hi: float,
    u: np.ndarray,
    f_att: np.ndarray,
    f_rep: np.ndarray,
    force: np.ndarray,
    heading: np.ndarray,
    u_att: np.ndarray,
    u_rep: np.ndarray,
    q_i: np.ndarray,
    n_hit: np.ndarray,
) -> None:  # pragma: no cover - compiled
    floor_slope = -k_rep * max(0.0, 1.0 / RHO_FLOOR - 1.0 / rho_0) / RHO_FLOOR**2
    for k in range(pose.shape[0]):
        qx, qy, th = pose[k, 0], pose[k, 1], pose[k, 2]
        best, i = math.inf, 0
        for j in range(ranges.shape[1]):
            if hit[k, j] and ranges[k, j] < best:
                best, i = ranges[k, j], j
        found = best < math.inf
        r_i = ranges[k, i]
        a = th + angles[i]
        px, py = qx + r_i * math.cos(a), qy + r_i * math.sin(a)
        rho = r_i - radius[k]
        ax, ay = -k_att * (qx - goal[k, 0]), -k_att * (qy - goal[k, 1])
        rx = ry = 0.0
        ur = 0.0
        if found:
            dx, dy = qx - px, qy - py
            nrm = math.hypot(dx, dy)
            rc = max(rho, RHO_FLOOR)
            t = max(0.0, 1.0 / rc - 1.0 / rho_0)
            mag = -(floor_slope if rho < RHO_FLOOR else -k_rep * t / rc**2)
            if nrm > 0:
                rx, ry = mag * (dx / nrm), mag * (dy / nrm)
            ur = 0.5 * k_rep * t**2 + floor_slope * min(rho - RHO_FLOOR, 0.0)
        fx, fy = ax + rx, ay + ry
        h = math.atan2(fy, fx)
        speed = k_v * math.hypot(fx, fy)
        if gate:
            speed = speed * max(0.0, math.cos(h - th))
        err = math.pi - ((math.pi - (h - th)) % TWO_PI)
        u[k, 0] = min(max(speed, v_lo), v_hi)
        u[k, 1] = min(max(k_omega * err, -w_hi), w_hi)
        f_att[k, 0], f_att[k, 1] = ax, ay
        f_rep[k, 0], f_rep[k, 1] = rx, ry
        force[k, 0], force[k, 1] = fx, fy
        heading[k] = h
        u_att[k] = 0.5 * k_att * ((qx - goal[k, 0]) ** 2 + (qy - goal[k, 1]) ** 2)
        u_rep[k] = ur
        q_i[k, 0], q_i[k, 1] = px, py
        n_hit[k] = 1 if found else 0


def field_scan_compiled(
    pose: np.ndarray,
    goal: np.ndarray,
    radius: np.ndarray,
    ranges: np.ndarray,
    hit: np.ndarray,
    angles: np.ndarray,
    p,
    dyn,
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The commands (N, 2) of N unicycles (``dyn``) under the field's parameters ``p``, and the
    internals of each row (``f_att``, ``f_rep``, ``force``, ``heading``, ``u_att``,
    ``u_rep``, ``q_i``, ``n``: 1 where the scan has a hit)."""
    n = len(pose)
    u = np.empty((n, 2))
    out = {
        "f_att": np.empty((n, 2)),
        "f_rep": np.empty((n, 2)),
        "force": np.empty((n, 2)),
        "heading": np.empty(n),
        "u_att": np.empty(n),
        "u_rep": np.empty(n),
        "q_i": np.empty((n, 2)),
        "n": np.empty(n, dtype=np.int64),
    }
    _field(
        np.ascontiguousarray(pose, dtype=float),
        np.ascontiguousarray(goal, dtype=float),
        np.ascontiguousarray(radius, dtype=float),
        np.ascontiguousarray(ranges, dtype=float),
        np.ascontiguousarray(hit, dtype=np.bool_),
        np.ascontiguousarray(angles, dtype=float),
        float(p.k_att),
        float(p.k_rep),
        float(p.rho_0),
        float(p.k_v),
        float(p.k_omega),
        bool(p.heading_gate),
        float(dyn.min_speed),
        float(dyn.max_speed),
        float(dyn.max_omega),
        u,
        out["f_att"],
        out["f_rep"],
        out["force"],
        out["heading"],
        out["u_att"],
        out["u_rep"],
        out["q_i"],
        out["n"],
    )
    return u, out


__all__ = ["field_scan_compiled"]
