"""The MPC's plans outside the solver: the prediction model rolled out over an input sequence,
and the input sequences a solve starts from — the previous plan shifted by the elapsed time, a
cold start toward the goal, and the detour guesses of the restarts."""

from __future__ import annotations

import numpy as np

from ...core import kernels


def rollout(x0: np.ndarray, u: np.ndarray, h: float, holonomic: bool) -> np.ndarray:
    """The prediction model over the inputs u (N, 2) at step h: states (N+1, 3), the unicycle by
    exact arcs of constant (v, ω) with the heading unwrapped as in the NLP, the single
    integrator (``holonomic``) by x_{k+1} = x_k + h u_k."""
    x0 = np.asarray(x0, dtype=float)[:3]
    u = np.asarray(u, dtype=float).reshape(-1, 2)
    n = len(u)
    xs = np.empty((n + 1, 3))
    xs[0] = x0
    if holonomic:
        np.cumsum(h * u, axis=0, out=xs[1:, :2])
        xs[1:, :2] += x0[:2]
        xs[1:, 2] = x0[2]
        return xs
    dth = u[:, 1] * h
    th = xs[:, 2]
    np.cumsum(dth, out=th[1:])
    th[1:] += x0[2]
    small = np.abs(dth) < 1e-6
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.sin(dth) / dth
        s2 = (1 - np.cos(dth)) / dth
    if small.any():
        s1[small] = 1 - dth[small] ** 2 / 6
        s2[small] = dth[small] / 2
    d = u[:, 0] * h
    c, sn = np.cos(th[:-1]), np.sin(th[:-1])
    np.cumsum(d * (c * s1 - sn * s2), out=xs[1:, 0])
    np.cumsum(d * (sn * s1 + c * s2), out=xs[1:, 1])
    xs[1:, :2] += x0[:2]
    return xs


def shifted(plan_u: np.ndarray | None, age: float, N: int, h: float) -> np.ndarray | None:
    """The plan ``plan_u`` (N, 2) of piecewise-constant inputs, computed ``age`` s ago, from
    now on, its last input held; None once the whole plan has been used up (or without one)."""
    if plan_u is None or age >= N * h - 1e-9:
        return None
    # the input in force at age + k h (k = 0 … N−1), in Python floats: a few dozen at most
    idx = [min(int((age + k * h) / h + 1e-9), N - 1) for k in range(N)]
    return plan_u[idx]


def cold_start(
    pose: np.ndarray,
    goal: np.ndarray,
    N: int,
    h: float,
    lo: np.ndarray,
    hi: np.ndarray,
    holonomic: bool,
) -> np.ndarray:
    """A cold start: head for the goal at half speed (the unicycle turning toward it)."""
    to_goal = goal - pose[:2]
    if holonomic:
        n = np.linalg.norm(to_goal)
        u = 0.5 * hi[0] * to_goal / n if n > 1e-9 else np.zeros(2)
        return np.tile(u, (N, 1))
    err = np.arctan2(to_goal[1], to_goal[0]) - pose[2]
    err = (err + np.pi) % (2 * np.pi) - np.pi
    w = np.clip(err / (N * h), lo[1], hi[1])
    return np.tile([np.clip(0.5 * hi[0], lo[0], hi[0]), w], (N, 1))


def detours(
    pose: np.ndarray,
    goal: np.ndarray,
    N: int,
    lo: np.ndarray,
    hi: np.ndarray,
    holonomic: bool,
    on_the_spot: bool,
) -> list[np.ndarray]:
    """Arcs turning left and right (holonomic: sideways moves), at half the bounds, and with
    ``on_the_spot`` turns on the spot, for when every moving guess leads back into the same
    basin."""
    if holonomic:
        to_goal = goal - pose[:2]
        n = to_goal / max(np.linalg.norm(to_goal), 1e-9)
        side = np.array([-n[1], n[0]]) * 0.5 * hi[0]
        return [np.tile(side, (N, 1)), np.tile(-side, (N, 1))]
    v = np.clip(0.5 * hi[0], lo[0], hi[0])
    guesses = [np.tile([v, 0.5 * hi[1]], (N, 1)), np.tile([v, 0.5 * lo[1]], (N, 1))]
    if on_the_spot:
        v0 = np.clip(0.0, lo[0], hi[0])
        guesses += [np.tile([v0, 0.5 * hi[1]], (N, 1)), np.tile([v0, 0.5 * lo[1]], (N, 1))]
    return guesses


def enters_within(
    pose: np.ndarray,
    us: np.ndarray,
    h: float,
    holonomic: bool,
    q: np.ndarray,
    r: np.ndarray,
    radius: float,
    distance: float,
    backend: str | None = None,
) -> bool:
    """The disc of ``radius`` following the inputs ``us`` (N, 2) from ``pose`` overlaps one of
    the discs (q (J, 2), r (J,)) before it has travelled ``distance`` m (its path sampled every
    2 cm; non-finite discs are left out). ``backend``: :mod:`sidestep.core.kernels` (numba's
    :mod:`._plans_jit` where installed, these array operations otherwise)."""
    jit = kernels.compiled("sidestep.controllers.mpc._plans_jit", backend)
    if jit is not None:
        return bool(
            jit.enters_within(
                np.asarray(pose, dtype=float),
                np.asarray(us, dtype=float),
                float(h),
                bool(holonomic),
                np.asarray(q, dtype=float),
                np.asarray(r, dtype=float),
                float(radius),
                float(distance),
            )
        )
    ok = np.all(np.isfinite(q), axis=1) & np.isfinite(r)
    q, r = q[ok], r[ok]
    v = float(np.hypot(*us[0])) if holonomic else abs(float(us[0, 0]))
    if not len(q) or v < 1e-9:
        return False
    n = max(int(np.ceil(h * v / 0.02)), 1)  # substeps per prediction step
    k = min(int(np.ceil(distance / (v * h))) + 1, len(us))
    # every point of the path lies within its length L from the pose: a disc farther than
    # radius + L cannot be met
    speeds = np.hypot(us[:k, 0], us[:k, 1]) if holonomic else np.abs(us[:k, 0])
    if not np.any(
        np.hypot(q[:, 0] - pose[0], q[:, 1] - pose[1]) - r < radius + h * speeds.sum() + 1e-9
    ):
        return False
    fine = rollout(pose, np.repeat(us[:k], n, axis=0), h / n, holonomic)
    upto = int(np.searchsorted(np.cumsum(np.hypot(*np.diff(fine[:, :2], axis=0).T)), distance)) + 2
    pts = fine[:upto, :2]
    # a disc farther than radius + reach from the pose (reach: the farthest point tested) is
    # farther than radius from every point (the triangle inequality): left out
    reach = float(np.max(np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1])))
    near = np.hypot(q[:, 0] - pose[0], q[:, 1] - pose[1]) - r < radius + reach + 1e-9
    q, r = q[near], r[near]
    if not len(q):
        return False
    gap = np.hypot(pts[:, None, 0] - q[None, :, 0], pts[:, None, 1] - q[None, :, 1]) - r
    return bool(gap.min() < radius)


__all__ = ["cold_start", "detours", "enters_within", "rollout", "shifted"]
