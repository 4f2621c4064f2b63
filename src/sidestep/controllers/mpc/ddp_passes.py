"""The two generated functions of the Riccati–Newton solver (:mod:`.ddp`), CasADi SX, one pair
per problem shape: the backward pass (rollout, derivatives, costates, the Riccati recursion with
the box QP of the control limits; it also returns the cost terms and the least clearance of the
chord points) and one forward trial at a step length α.

The derivatives of the repulsion at a point are written out (∇U = U'(ρ) ∇ρ,
∇²U = U''(ρ) ∇ρ∇ρᵀ + U'(ρ) ∇²ρ, with U', U'' of :mod:`..field.potential`); the chain through the
chord points and the model is exact.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from ..field.potential import repulsive_curvature, repulsive_potential, repulsive_slope
from .problem import OcpParameters, OcpShape, polygon_clearance_ca, unicycle_step_ca


def _flip(ca: Any, lam: Any, eps: Any) -> Any:
    """The shift that takes an eigenvalue λ < ε of Q_uu to |λ| + ε (none for λ ≥ ε): the
    negative curvature mirrored, not flattened to ε, so that the feedback gain K = −Q_uu⁻¹Q_uz
    and with it the cost-to-go P stay of the problem's own scale."""
    return ca.if_else(lam < eps, ca.fabs(lam) + eps - lam, 0)


def build(ca: Any, shape: OcpShape, kernels: Sequence[Any] | None = None) -> tuple[Any, Any]:
    """The backward pass ``ddp_backward(U, p, lo, hi, μ, r)`` and the forward trial
    ``ddp_forward(U, k, K, X̄, p, lo, hi, α, r)`` of ``shape`` (r (2, N): each input's largest
    change from the one before it, inf: none; :meth:`_Passes.box`); with ``kernels`` (the compiled
    ``point_cost`` and ``point_value`` of :mod:`.ddp_kernels`) the passes call those at the
    chord points instead of the expressions of :meth:`_Passes._point_cost`."""
    passes = _Passes(ca, shape, kernels)
    return passes.backward(), passes.forward()


def n_par(ca: Any, shape: OcpShape) -> int:
    """The length of the parameter vector of ``shape``."""
    return int(OcpParameters.symbols(ca, shape)[1].numel())


def point_functions(ca: Any, shape: OcpShape) -> tuple[Any, Any]:
    """The chord point's terms as CasADi functions of (p, par), the definition the kernels of
    :mod:`.ddp_kernels` are compared with: ``point_cost`` (terms, gradient, Hessian, least
    clearance) and ``point_value`` (terms)."""
    passes = _Passes(ca, shape)
    return passes.Fpt, passes.Fpv


class _Passes:
    """The symbols, the model and the stage costs both passes are written with."""

    def __init__(self, ca: Any, s: OcpShape, kernels: Sequence[Any] | None = None) -> None:
        self.ca, self.s = ca, s
        xs, us = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
        f_expr = unicycle_step_ca(ca, s, xs, us)
        xu = ca.vertcat(xs, us)
        lam_s = ca.SX.sym("lam", 3)
        self.F = ca.Function("F", [xs, us], [f_expr])
        self.Fd = ca.Function("Fd", [xs, us], [f_expr, ca.jacobian(f_expr, xu)])
        self.Fh = ca.Function("Fh", [xs, us, lam_s], [ca.hessian(ca.dot(lam_s, f_expr), xu)[0]])
        self.sym, self.par = OcpParameters.symbols(ca, s)
        self.lo, self.hi = ca.SX.sym("lo", 2), ca.SX.sym("hi", 2)
        W = self.sym.weights
        self.R = ca.vertcat(W.input_weight_v, W.input_weight_w)
        self.Sw = ca.vertcat(W.rate_weight_v, W.rate_weight_w)
        ps = ca.SX.sym("p", 2)
        if s.n_polygons:
            poly_rho = polygon_clearance_ca(ca, ps, self.sym.seg, self.sym.r_poly, s.n_edges)
            poly_c = ca.sum1(repulsive_potential(poly_rho, W.k_rep, W.rho_0))
            poly_g, poly_H = ca.gradient(poly_c, ps), ca.hessian(poly_c, ps)[0]
            self.Fpoly = ca.Function(
                "Fpoly", [ps, self.par], [poly_c, poly_g, poly_H, ca.mmin(poly_rho)]
            )
        # the chord points' terms as functions, called rather than inlined on long horizons:
        # the generated code then stays small enough to remain in cache
        call = {"never_inline": s.jit or s.horizon * s.substeps > 30}
        self.Fpt = ca.Function("point_cost", [ps, self.par], list(self._point_cost(ps, True)), call)
        self.Fpv = ca.Function(
            "point_value", [ps, self.par], [self._point_cost(ps, False)[0]], call
        )
        if kernels is not None:  # the same terms, hand-written C (:mod:`.ddp_kernels`)
            self.Fpt, self.Fpv = kernels
        self.U = ca.SX.sym("U", 2, s.horizon)
        self.mu = ca.SX.sym("mu")
        self.rate = ca.SX.sym("rate", 2, s.horizon)

    def box(self, k: int, before: Any) -> tuple[Any, Any]:
        """The bounds of u_k: the input box [lo, hi] within ±r_k of the input ``before`` it,
        [max(lo, u_{k−1} − r_k), min(hi, u_{k−1} + r_k)] (r_k = inf: the box itself, exactly)."""
        ca, r = self.ca, self.rate[:, k]
        return ca.fmax(self.lo, before - r), ca.fmin(self.hi, before + r)

    # ------------------------------------------------------------------------ stage costs
    def _point_cost(self, p: Any, grad: bool) -> tuple:
        """Stage cost at one chord point (weight 1/S): its goal and repulsion terms, and with
        grad the gradient and Hessian of their sum in p and the least clearance ρ."""
        ca, s, sym = self.ca, self.s, self.sym
        W, M, S = sym.weights, s.n_obstacles, s.substeps
        k_rep, rho_0, beta, w_g = W.k_rep, W.rho_0, W.beta, W.goal_weight
        d = sym.q_obs - ca.repmat(p, 1, M)  # (2, M)
        dist = ca.sqrt(ca.sum1(d**2) + 1e-9)  # (1, M)
        rho = dist.T - sym.r_obs
        rep = repulsive_potential(rho, k_rep, rho_0)
        c_rep = beta * ca.sum1(rep)
        if s.n_polygons:
            pc = self.Fpoly(p, self.par)
            c_rep += beta * pc[0]
        c = ca.vertcat(w_g * ca.sumsqr(p - sym.goal), c_rep)  # goal and repulsion terms
        if not grad:
            return c / S, None, None
        d1, d2 = repulsive_slope(rho, k_rep, rho_0), repulsive_curvature(rho, k_rep, rho_0)
        n = d / ca.repmat(dist, 2, 1)  # unit vectors p → q_j; ∇ρ = −n, ∇²ρ = (I − nnᵀ)/dist
        g = 2 * w_g * (p - sym.goal) - beta * ca.mtimes(n, d1)
        # U'(ρ)∇²ρ is singular at a disc's centre: inside a disc (dist < r_j, ρ < 0) its
        # curvature is taken at dist = r_j, which keeps Newton's step finite there
        b_ = d1.T / ca.fmax(dist, sym.r_obs.T)
        a_ = d2.T - b_  # U'' − U'/dist
        hxx = ca.sum2(a_ * n[0, :] ** 2 + b_)
        hxy = ca.sum2(a_ * n[0, :] * n[1, :])
        hyy = ca.sum2(a_ * n[1, :] ** 2 + b_)
        H = 2 * w_g * ca.SX.eye(2) + beta * ca.vertcat(ca.horzcat(hxx, hxy), ca.horzcat(hxy, hyy))
        rho_min = ca.mmin(rho)
        if s.n_polygons:
            g += beta * pc[1]
            H += beta * pc[2]
            rho_min = ca.fmin(rho_min, pc[3])
        return c / S, g / S, H / S, rho_min

    def stage_value(self, x: Any, up: Any, u: Any) -> tuple[Any, Any]:
        """ℓ_k(z, u) summed, and x_{k+1}."""
        ca, S = self.ca, self.s.substeps
        x1 = self.F(x, u)
        du = u - up
        l_val = ca.vertcat(0, 0, ca.dot(self.R, u**2), ca.dot(self.Sw, du**2))
        for j in range(1, S + 1):
            l_val[:2] += self.Fpv(x[:2] + (j / S) * (x1[:2] - x[:2]), self.par)
        return ca.sum1(l_val), x1

    def stage_derivatives(self, x: Any, up: Any, u: Any) -> tuple:
        """ℓ_k(z, u) as its terms (goal, repulsion, input, rate), x_{k+1}, f's Jacobian, ℓ_z (5),
        ℓ_u (2), the Hessian of ℓ over (x, up, u) without f's curvature, γ: the weight of
        f[:2]'s curvature, and the least clearance of the chord points."""
        ca, S, R, Sw = self.ca, self.s.substeps, self.R, self.Sw
        x1, Jf = self.Fd(x, u)
        du = u - up
        l_val = ca.vertcat(0, 0, ca.dot(R, u**2), ca.dot(Sw, du**2))
        l_xu = ca.SX.zeros(5)  # over (x, u)
        H_xu = ca.SX.zeros(5, 5)
        gamma = ca.SX.zeros(2)
        rho_pts: list[Any] = []  # least clearance at each chord point
        sel = ca.horzcat(ca.SX.eye(2), ca.SX.zeros(2, 3))  # ∂x[:2]/∂(x, u)
        for j in range(1, S + 1):
            tj = j / S
            c, g, Hp, rm = self.Fpt(x[:2] + tj * (x1[:2] - x[:2]), self.par)
            rho_pts.append(rm)
            l_val[:2] += c
            Jp = (1 - tj) * sel + tj * Jf[:2, :]
            l_xu += ca.mtimes(Jp.T, g)
            H_xu += ca.mtimes([Jp.T, Hp, Jp])
            gamma += tj * g
        l_xu[3:] += 2 * R * u + 2 * Sw * du
        l_up = -2 * Sw * du
        return l_val, x1, Jf, l_xu, l_up, H_xu, gamma, ca.mmin(ca.vertcat(*rho_pts))

    def rollout_cost(self, Useq: Any) -> tuple[Any, Any]:
        """V of the inputs Useq (2, N) and its states (3, N + 1)."""
        sym = self.sym
        x, up, J, X = sym.x_hat, sym.u_prev, 0, [sym.x_hat]
        for k in range(self.s.horizon):
            lv, x = self.stage_value(x, up, Useq[:, k])
            J += lv
            up = Useq[:, k]
            X.append(x)
        J += sym.weights.terminal_weight * self.ca.sumsqr(x[:2] - sym.goal)
        return J, self.ca.horzcat(*X)

    # ---------------------------------------------------------------------- backward pass
    def backward(self) -> Any:
        """Rollout, derivatives, costates, and the Riccati recursion with the box QP."""
        ca, sym, N, U = self.ca, self.sym, self.s.horizon, self.U
        w_T = sym.weights.terminal_weight
        X, data, rho_stages, up = [sym.x_hat], [], [], sym.u_prev
        T0 = ca.SX.zeros(4)
        for k in range(N):
            lv, x1, Jf, l_xu, l_up, H_xu, gamma, rm = self.stage_derivatives(X[k], up, U[:, k])
            rho_stages.append(rm)
            T0 += lv
            data.append((Jf, l_xu, l_up, H_xu, gamma))
            up = U[:, k]
            X.append(x1)
        eN = X[N][:2] - sym.goal
        terms = ca.vertcat(T0, w_T * ca.sumsqr(eN), 0)
        lam = ca.vertcat(2 * w_T * eN, 0)  # λ_N = m_x
        m_xx = ca.diagcat(2 * w_T * ca.SX.eye(2), ca.SX.zeros(1, 1))
        # the cost-to-go (P, s) over z = (x, up), λ, and ∂ℓ_{k+1}/∂u_k through the rate term
        state = (
            ca.diagcat(m_xx, ca.SX.zeros(2, 2)),
            ca.vertcat(lam, ca.SX.zeros(2)),
            lam,
            ca.SX.zeros(2),
        )
        kff, Kfb, grads, curv, dirs = [None] * N, [None] * N, [None] * N, [None] * N, [None] * N
        dJ1 = dJ2 = 0
        for k in reversed(range(N)):
            out, state = self._riccati_step(k, X[k], data[k], state)
            grads[k], kff[k], Kfb[k], curv[k], dirs[k], d1, d2 = out
            dJ1 += d1
            dJ2 += d2
        G = ca.horzcat(*grads)
        lo, hi = self.lo, self.hi
        # each input's bounds around the input before it in the plan (u_{−1}: the previous)
        boxes = [self.box(k, sym.u_prev if k == 0 else U[:, k - 1]) for k in range(N)]
        lo_k, hi_k = ca.horzcat(*(b[0] for b in boxes)), ca.horzcat(*(b[1] for b in boxes))
        pg = ca.mmax(ca.fabs(ca.fmin(hi_k, ca.fmax(lo_k, U - G)) - U))
        return ca.Function(
            "ddp_backward",
            [U, self.par, lo, hi, self.mu, self.rate],
            [
                ca.sum1(terms),
                pg,
                ca.horzcat(*kff),
                ca.horzcat(*Kfb),
                ca.horzcat(*X),
                dJ1,
                dJ2,
                terms,
                ca.vertcat(*curv),
                ca.horzcat(*dirs),
                ca.mmin(ca.vertcat(*rho_stages)),
            ],
            {"cse": True},
        )

    def _riccati_step(self, k: int, xk: Any, data: tuple, state: tuple) -> tuple[tuple, tuple]:
        """Stage k of the backward recursion: from the cost-to-go (P, s), the costate λ and
        ∂ℓ_{k+1}/∂u_k of stage k + 1, the reduced gradient in u_k, the step (k_k, K_k), the least
        curvature and its direction, the predicted decrease, and the same state for stage k."""
        ca, Sw, R = self.ca, self.Sw, self.R
        Pm, sv, lam, lam_up_next = state
        Jf, l_xu, l_up, H_xu, gamma = data
        f_x, f_u = Jf[:, :3], Jf[:, 3:]
        # reduced gradient of V in u_k, and the costate of x_k
        grad = l_xu[3:] + ca.mtimes(f_u.T, lam) + lam_up_next
        Hxu = H_xu + self.Fh(xk, self.U[:, k], lam + ca.vertcat(gamma, 0))
        # stage Hessian over (z, u) = (x, up, u); the rate term couples up and u
        H_zz = ca.diagcat(Hxu[:3, :3], ca.diag(2 * Sw))
        H_uz = ca.horzcat(Hxu[3:, :3], -ca.diag(2 * Sw))
        H_uu = Hxu[3:, 3:] + ca.diag(2 * R + 2 * Sw)
        l_z = ca.vertcat(l_xu[:3], l_up)
        A = ca.diagcat(f_x, ca.SX.zeros(2, 2))
        B = ca.vertcat(f_u, ca.SX.eye(2))
        PA, PB = ca.mtimes(Pm, A), ca.mtimes(Pm, B)
        Q_zz = H_zz + ca.mtimes(A.T, PA)
        Q_uz = H_uz + ca.mtimes(B.T, PA)
        Q_uu = H_uu + ca.mtimes(B.T, PB)
        q_z = l_z + ca.mtimes(A.T, sv)
        q_u = l_xu[3:] + ca.mtimes(B.T, sv)
        kk, K, Qr, curv, direction = self._box_step(k, Q_uu, Q_uz, q_u)
        KQ = ca.mtimes(K.T, Qr)
        Pm = Q_zz + ca.mtimes(KQ, K) + ca.mtimes(K.T, Q_uz) + ca.mtimes(Q_uz.T, K)
        Pm = 0.5 * (Pm + Pm.T)
        sv = q_z + ca.mtimes(KQ, kk) + ca.mtimes(K.T, q_u) + ca.mtimes(Q_uz.T, kk)
        # costates for the reduced gradient
        lam = l_xu[:3] + ca.mtimes(f_x.T, lam)
        out = (grad, kk, K, curv, direction, ca.dot(kk, q_u), 0.5 * ca.dot(kk, ca.mtimes(Qr, kk)))
        return out, (Pm, sv, lam, l_up)

    def _box_qp(self, k: int, a: Any, b: Any, c: Any, q_u: Any) -> tuple:
        """Which inputs the step clamps: the box QP ½δuᵀ[[a, b], [b, c]]δu + q_uᵀδu of the
        (convexified) model, with the bounds of δu around ū_k, solved exactly (the interior
        point, else the best of the four edges). The step (d1, d2), the interior point (e1, e2),
        its determinant, whether it is inside, and the bounds (l1, u1, l2, u2)."""
        ca, U = self.ca, self.U
        lo, hi = self.box(k, self.sym.u_prev if k == 0 else U[:, k - 1])
        l1, u1 = lo[0] - U[0, k], hi[0] - U[0, k]
        l2, u2 = lo[1] - U[1, k], hi[1] - U[1, k]
        q1, q2 = q_u[0], q_u[1]

        def val(d1: Any, d2: Any) -> Any:
            return q1 * d1 + q2 * d2 + 0.5 * (a * d1**2 + 2 * b * d1 * d2 + c * d2**2)

        det = a * c - b**2
        e1, e2 = (-c * q1 + b * q2) / det, (b * q1 - a * q2) / det
        free = (e1 >= l1) * (e1 <= u1) * (e2 >= l2) * (e2 <= u2)
        cands = []
        for bd in (l1, u1):
            cands.append((bd, ca.fmin(u2, ca.fmax(l2, -(q2 + b * bd) / c))))
        for bd in (l2, u2):
            cands.append((ca.fmin(u1, ca.fmax(l1, -(q1 + b * bd) / a)), bd))
        best = cands[0]
        for cd in cands[1:]:
            better = val(*cd) < val(*best)
            best = (ca.if_else(better, cd[0], best[0]), ca.if_else(better, cd[1], best[1]))
        d1 = ca.if_else(free, e1, best[0])
        d2 = ca.if_else(free, e2, best[1])
        return d1, d2, e1, e2, det, free, (l1, u1, l2, u2)

    def _box_step(self, k: int, Q_uu: Any, Q_uz: Any, q_u: Any) -> tuple:
        """The control-limited step of stage k: (k_k, K_k), the curvature Q_r it was taken
        with, and the least curvature of the model in the free inputs with its direction."""
        ca, mu = self.ca, self.mu
        a0, b, c0 = Q_uu[0, 0], 0.5 * (Q_uu[0, 1] + Q_uu[1, 0]), Q_uu[1, 1]
        eps = 1e-8 * (1 + ca.fabs(a0) + ca.fabs(c0))
        lmin = 0.5 * (a0 + c0) - ca.sqrt(0.25 * (a0 - c0) ** 2 + b**2)
        shift = _flip(ca, lmin, eps) + mu
        a, c = a0 + shift, c0 + shift
        d1, d2, e1, e2, det, free, (l1, u1, l2, u2) = self._box_qp(k, a, b, c, q_u)
        tiny = 1e-12
        f1 = 1 - ca.logic_or(d1 <= l1 + tiny, d1 >= u1 - tiny) * (1 - free)
        f2 = 1 - ca.logic_or(d2 <= l2 + tiny, d2 >= u2 - tiny) * (1 - free)
        # the Newton step in the free inputs, the clamped ones held at their bound; the model
        # convexified only where its free block is not positive definite
        q1, q2 = q_u[0], q_u[1]
        s1 = _flip(ca, a0, eps) + mu  # one input free
        s2 = _flip(ca, c0, eps) + mu
        k_both = ca.vertcat(e1, e2)  # both free: the interior point of the box QP
        K_both = -ca.mtimes(ca.vertcat(ca.horzcat(c, -b), ca.horzcat(-b, a)) / det, Q_uz)
        k_1 = ca.vertcat(-(q1 + b * d2) / (a0 + s1), d2)
        K_1 = ca.vertcat(-Q_uz[0, :] / (a0 + s1), ca.SX.zeros(1, 5))
        k_2 = ca.vertcat(d1, -(q2 + b * d1) / (c0 + s2))
        K_2 = ca.vertcat(ca.SX.zeros(1, 5), -Q_uz[1, :] / (c0 + s2))
        w_b, w_1, w_2 = f1 * f2, f1 * (1 - f2), (1 - f1) * f2
        w_0 = (1 - f1) * (1 - f2)
        kk = w_b * k_both + w_1 * k_1 + w_2 * k_2 + w_0 * ca.vertcat(d1, d2)
        K = w_b * K_both + w_1 * K_1 + w_2 * K_2
        sh1 = w_b * shift + w_1 * s1
        sh2 = w_b * shift + w_2 * s2
        Qr = ca.vertcat(ca.horzcat(a0 + sh1, b), ca.horzcat(b, c0 + sh2))
        # the least curvature of the model in the free inputs, and its direction: negative at
        # a saddle point of V, which a Newton step does not leave
        ev1, ev2 = ca.vertcat(b, lmin - a0), ca.vertcat(lmin - c0, b)
        ev = ca.if_else(ca.sumsqr(ev1) >= ca.sumsqr(ev2), ev1, ev2)
        ev = ev / ca.sqrt(ca.sumsqr(ev) + 1e-300)
        curv = w_b * lmin + w_1 * a0 + w_2 * c0 + w_0 * 1e30
        direction = w_b * ev + w_1 * ca.vertcat(1, 0) + w_2 * ca.vertcat(0, 1)
        return kk, K, Qr, curv, direction

    # ----------------------------------------------------------------------- forward trial
    def forward(self) -> Any:
        """The rollout at step length α: u_k = clip(ū_k + α k_k + K_k (z_k − z̄_k)) within the
        box around the trial's own u_{k−1} (:meth:`box`), its cost and states."""
        ca, sym, N, U = self.ca, self.sym, self.s.horizon, self.U
        lo, hi = self.lo, self.hi
        alpha = ca.SX.sym("alpha")
        kin, Kin = ca.SX.sym("k", 2, N), ca.SX.sym("K", 2, 5 * N)
        Xin = ca.SX.sym("Xbar", 3, N + 1)
        x, up_new, up_old = sym.x_hat, sym.u_prev, sym.u_prev
        Unew = []
        for k in range(N):
            dz = ca.vertcat(x - Xin[:, k], up_new - up_old)
            u = U[:, k] + alpha * kin[:, k] + ca.mtimes(Kin[:, 5 * k : 5 * k + 5], dz)
            lo_k, hi_k = self.box(k, up_new)
            u = ca.fmin(hi_k, ca.fmax(lo_k, u))
            Unew.append(u)
            x = self.F(x, u)
            up_new, up_old = u, U[:, k]
        Unew = ca.horzcat(*Unew)
        Jn, Xn = self.rollout_cost(Unew)
        return ca.Function(
            "ddp_forward",
            [U, kin, Kin, Xin, self.par, lo, hi, alpha, self.rate],
            [Unew, Jn, Xn],
            {"cse": True},
        )


__all__ = ["build"]
