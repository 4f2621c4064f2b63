"""Newton's method for the potential-field MPC by a Riccati recursion, with control limits.

The problem of :mod:`.problem` (formulation "cost", the unicycle) in single shooting: the states
are the rollout x_{k+1} = f(x_k, u_k) of the inputs u_0 … u_{N−1}, which are the only unknowns,
boxed by u_lo ≤ u_k ≤ u_hi. With the previous input carried in the state, z_k = (x_k, u_{k−1}),
the cost is a sum of stage terms ℓ_k(z_k, u_k) (the chord points between x_k and x_{k+1}, the
input and the input-rate terms) and m(z_N).

Newton step (Dunn & Bertsekas 1989, "Efficient dynamic programming implementations of Newton's
method for unconstrained optimal control problems"): with the costate λ_N = m_x,
λ_k = ℓ_x + f_xᵀ λ_{k+1}, the stage Hessian of the Lagrangian H_k = ∇²(ℓ_k + λ_{k+1}ᵀ f) and the
linearisation A_k = ∂z_{k+1}/∂z_k, B_k = ∂z_{k+1}/∂u_k, the exact Newton step of the reduced
problem solves the LQ problem with these data, by the backward recursion (P_N, s_N = m_zz, m_z)

    Q_zz = H_zz + AᵀPA,  Q_uz = H_uz + BᵀPA,  Q_uu = H_uu + BᵀPB,  q_z = ℓ_z + Aᵀs,  q_u = ℓ_u + Bᵀs
    δu_k = k_k + K_k δz_k
    P ← Q_zz + KᵀQ_uuK + KᵀQ_uz + Q_uzᵀK,   s ← q_z + KᵀQ_uu k + Kᵀq_u + Q_uzᵀ k.

The repulsive field makes H indefinite: where Q_uu is not positive definite it is shifted by
(|λ_min| − λ_min + μ) I (its least eigenvalue mirrored), which is the LQ problem with H_uu
shifted at that stage only, so every step is a descent direction (the Levenberg–Marquardt
μ ≥ 0 grows when a line search fails). At a stationary point where a pivot Q_uu is still
indefinite (a saddle point: a symmetric plan into an obstacle) the iteration steps along that
pivot's eigenvector of negative curvature.

Control limits as in control-limited DDP (Tassa, Mansard & Todorov, ICRA 2014): k_k minimises
½δuᵀQ_uuδu + q_uᵀδu over the box u_lo − ū_k ≤ δu ≤ u_hi − ū_k (solved exactly: the interior
point or the best of the four edges), and the rows of K_k of the inputs it clamps are zero. The
forward pass rolls the nonlinear model out with u_k = clip(ū_k + α k_k + K_k (z_k − z̄_k)) and
backtracks on α until the cost falls (Armijo on the predicted decrease α Σ kᵀq_u + ½α² Σ kᵀQ_uu k).
It stops when the projected gradient ‖clip(u − ∇_u V) − u‖_∞ is below the tolerance.

Each iteration is two CasADi SX functions generated once per problem shape: the backward pass
(rollout, derivatives, Riccati; it also returns the cost terms and the least clearance of the
chord points) and one forward trial, called through CasADi's buffer interface on arrays bound
once, and optionally compiled to C (``jit``). The derivatives of the repulsion at a point are
written out (∇U = U'(ρ) ∇ρ, ∇²U = U''(ρ) ∇ρ∇ρᵀ + U'(ρ) ∇²ρ); the chain through the chord points
and the model is exact.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import threading
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..field.potential import repulsive_curvature, repulsive_potential, repulsive_slope
from .problem import WEIGHTS, OcpShape, _rk4, _unicycle_exact, polygon_clearance_ca

_CACHE: dict[OcpShape, "Ddp"] = {}
_ALPHAS = tuple(0.5**i for i in range(11))  # 1 … ~1e-3
_SADDLE_STEPS = tuple(0.5**i for i in range(15))  # of half the input range: 1 … ~6e-5
_ACCEPTABLE = 1e-3  # a stalled line search still counts as a solution below this gradient


def get(shape: OcpShape) -> "Ddp":
    if shape not in _CACHE:
        _CACHE[shape] = Ddp(shape)
    return _CACHE[shape]


def _cache_dir() -> Path:
    root = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(os.environ.get("SIDESTEP_CACHE", Path(root) / "sidestep"))


def _compiled(ca: Any, funcs: list) -> list:
    """The functions as C (CasADi's code generator), compiled with -O1 into a shared library
    cached by the hash of its source, and loaded back; the functions unchanged, with a warning,
    where no compiler is found or the compile fails."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    flags = ["-O1", "-fPIC", "-shared"]
    with tempfile.TemporaryDirectory() as tmp:
        gen = ca.CodeGenerator("ddp.c", {"with_header": False})
        for f in funcs:
            gen.add(f)
        gen.generate(tmp + os.sep)
        src = Path(tmp, "ddp.c").read_bytes()
    key = hashlib.sha256(src + " ".join([str(cc), *flags, ca.__version__]).encode()).hexdigest()[:24]
    lib = _cache_dir() / f"ddp_{key}.so"
    if not lib.exists():
        try:
            if cc is None:
                raise OSError("no C compiler ($CC, cc or gcc) found")
            lib.parent.mkdir(parents=True, exist_ok=True)
            with tempfile.TemporaryDirectory(dir=lib.parent) as tmp:
                c_file, so = Path(tmp, "ddp.c"), Path(tmp, "ddp.so")
                c_file.write_bytes(src)
                subprocess.run([cc, *flags, str(c_file), "-o", str(so), "-lm"], check=True,
                               capture_output=True, text=True)
                os.replace(so, lib)  # atomic: a concurrent process loads a whole library
        except (OSError, subprocess.CalledProcessError) as e:
            detail = getattr(e, "stderr", "") or str(e)
            warnings.warn(f"mpc jit: compiling failed ({detail.strip()[:200]}); the solver runs "
                          "interpreted", RuntimeWarning, stacklevel=3)
            return funcs
    return [ca.external(f.name(), str(lib)) for f in funcs]


def _flip(ca: Any, lam: Any, eps: Any) -> Any:
    """The shift that takes an eigenvalue λ < ε of Q_uu to |λ| + ε (none for λ ≥ ε): the
    negative curvature mirrored, not flattened to ε, so that the feedback gain K = −Q_uu⁻¹Q_uz
    and with it the cost-to-go P stay of the problem's own scale."""
    return ca.if_else(lam < eps, ca.fabs(lam) + eps - lam, 0)


class Ddp:
    """Generated functions of one problem shape and the Newton iteration around them."""

    def __init__(self, shape: OcpShape) -> None:
        if shape.model != "unicycle" or shape.formulation != "cost":
            raise ValueError("solver 'ddp' handles the unicycle with the repulsion as a cost")
        import casadi as ca

        self.shape = shape
        self.n_x, self.n_u = 3, 2
        self.n_w = (shape.horizon + 1) * 3 + shape.horizon * 2
        self._local = threading.local()
        self._build(ca)
        if shape.jit:
            self._direction, self._trial = _compiled(ca, [self._direction, self._trial])

    # the decision-vector layout of .problem, so that the controller treats both alike
    def x_index(self, k: int) -> slice:
        return slice(5 * k, 5 * k + 3)

    def u_index(self, k: int) -> slice:
        return slice(5 * k + 3, 5 * k + 5)

    def pack(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        N = self.shape.horizon
        w = np.zeros((N + 1, 5))
        w[:, :3] = X.T
        w[:N, 3:] = U.T
        return w.ravel()[: self.n_w]

    # ------------------------------------------------------------------------- generation
    def _build(self, ca: Any) -> None:
        s = self.shape
        N, h, M, S = s.horizon, s.step, s.n_obstacles, s.substeps
        P, E = s.n_polygons, s.n_edges
        xs, us = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
        if s.integrator == "exact":
            f_expr = _unicycle_exact(ca, xs, us, h)
        else:
            fc = ca.Function("f", [xs, us], [ca.vertcat(us[0] * ca.cos(xs[2]), us[0] * ca.sin(xs[2]), us[1])])
            f_expr = _rk4(fc, xs, us, h)
        xu = ca.vertcat(xs, us)
        lam_s = ca.SX.sym("lam", 3)
        F = ca.Function("F", [xs, us], [f_expr])
        Fd = ca.Function("Fd", [xs, us], [f_expr, ca.jacobian(f_expr, xu)])
        Fh = ca.Function("Fh", [xs, us, lam_s], [ca.hessian(ca.dot(lam_s, f_expr), xu)[0]])

        # parameters, in the order of .problem
        x_hat, goal, u_prev = ca.SX.sym("x_hat", 3), ca.SX.sym("goal", 2), ca.SX.sym("u_prev", 2)
        q_obs, r_obs = ca.SX.sym("q_obs", 2, M), ca.SX.sym("r_obs", M)
        seg, r_poly = ca.SX.sym("seg", 4, P * E), ca.SX.sym("r_poly", P)
        wts = ca.SX.sym("w", len(WEIGHTS))
        W = dict(zip(WEIGHTS, ca.vertsplit(wts)))
        par = ca.vertcat(x_hat, goal, u_prev, ca.vec(q_obs), r_obs, ca.vec(seg), r_poly, wts)
        lo, hi = ca.SX.sym("lo", 2), ca.SX.sym("hi", 2)
        k_rep, rho_0, beta, w_g = W["k_rep"], W["rho_0"], W["beta"], W["goal_weight"]
        R = ca.vertcat(W["input_weight_v"], W["input_weight_w"])
        Sw = ca.vertcat(W["rate_weight_v"], W["rate_weight_w"])

        ps = ca.SX.sym("p", 2)
        if P:
            poly_rho = polygon_clearance_ca(ca, ps, seg, r_poly, E)
            poly_c = ca.sum1(repulsive_potential(poly_rho, k_rep, rho_0))
            poly_g, poly_H = ca.gradient(poly_c, ps), ca.hessian(poly_c, ps)[0]
            Fpoly = ca.Function("Fpoly", [ps, par], [poly_c, poly_g, poly_H, ca.mmin(poly_rho)])

        def point_cost_expr(p: Any, grad: bool) -> tuple:
            """Stage cost at one chord point (weight 1/S): its goal and repulsion terms, and
            with grad the gradient and Hessian of their sum in p and the least clearance ρ."""
            d = q_obs - ca.repmat(p, 1, M)  # (2, M)
            dist = ca.sqrt(ca.sum1(d**2) + 1e-9)  # (1, M)
            rho = dist.T - r_obs
            rep = repulsive_potential(rho, k_rep, rho_0)
            c_rep = beta * ca.sum1(rep)
            if P:
                pc = Fpoly(p, par)
                c_rep += beta * pc[0]
            c = ca.vertcat(w_g * ca.sumsqr(p - goal), c_rep)  # goal and repulsion terms
            if not grad:
                return c / S, None, None
            d1, d2 = repulsive_slope(rho, k_rep, rho_0), repulsive_curvature(rho, k_rep, rho_0)
            n = d / ca.repmat(dist, 2, 1)  # unit vectors p → q_j; ∇ρ = −n, ∇²ρ = (I − nnᵀ)/dist
            g = 2 * w_g * (p - goal) - beta * ca.mtimes(n, d1)
            # U'(ρ)∇²ρ is singular at a disc's centre: inside a disc (dist < r_j, ρ < 0) its
            # curvature is taken at dist = r_j, which keeps Newton's step finite there
            b_ = d1.T / ca.fmax(dist, r_obs.T)
            a_ = d2.T - b_  # U'' − U'/dist
            hxx = ca.sum2(a_ * n[0, :] ** 2 + b_)
            hxy = ca.sum2(a_ * n[0, :] * n[1, :])
            hyy = ca.sum2(a_ * n[1, :] ** 2 + b_)
            H = 2 * w_g * ca.SX.eye(2) + beta * ca.vertcat(ca.horzcat(hxx, hxy), ca.horzcat(hxy, hyy))
            rho_min = ca.mmin(rho)
            if P:
                g += beta * pc[1]
                H += beta * pc[2]
                rho_min = ca.fmin(rho_min, pc[3])
            return c / S, g / S, H / S, rho_min

        # the chord points' terms as functions, called rather than inlined on long horizons:
        # the generated code then stays small enough to remain in cache
        call = {"never_inline": s.jit or N * S > 30}
        Fpt = ca.Function("point_cost", [ps, par], list(point_cost_expr(ps, True)), call)
        Fpv = ca.Function("point_value", [ps, par], [point_cost_expr(ps, False)[0]], call)

        def point_cost(p: Any, grad: bool) -> tuple:
            if grad:
                return Fpt(p, par)
            return Fpv(p, par), None, None

        def stage(x: Any, up: Any, u: Any, grad: bool) -> tuple:
            """ℓ_k(z, u) as its terms (goal, repulsion, input, rate) and, with grad, x_{k+1}, f's Jacobian, ℓ_z (5), ℓ_u (2), the Hessian of ℓ
            over (x, up, u) without f's curvature, and γ: the weight of f[:2]'s curvature."""
            if grad:
                x1, Jf = Fd(x, u)
            else:
                x1 = F(x, u)
            du = u - up
            l_val = ca.vertcat(0, 0, ca.dot(R, u**2), ca.dot(Sw, du**2))
            if not grad:
                for j in range(1, S + 1):
                    l_val[:2] += point_cost(x[:2] + (j / S) * (x1[:2] - x[:2]), False)[0]
                return ca.sum1(l_val), x1
            l_xu = ca.SX.zeros(5)  # over (x, u)
            H_xu = ca.SX.zeros(5, 5)
            gamma = ca.SX.zeros(2)
            rho_pts: list[Any] = []  # least clearance at each chord point
            sel = ca.horzcat(ca.SX.eye(2), ca.SX.zeros(2, 3))  # ∂x[:2]/∂(x, u)
            for j in range(1, S + 1):
                tj = j / S
                c, g, Hp, rm = point_cost(x[:2] + tj * (x1[:2] - x[:2]), True)
                rho_pts.append(rm)
                l_val[:2] += c
                Jp = (1 - tj) * sel + tj * Jf[:2, :]
                l_xu += ca.mtimes(Jp.T, g)
                H_xu += ca.mtimes([Jp.T, Hp, Jp])
                gamma += tj * g
            l_xu[3:] += 2 * R * u + 2 * Sw * du
            l_up = -2 * Sw * du
            return l_val, x1, Jf, l_xu, l_up, H_xu, gamma, ca.mmin(ca.vertcat(*rho_pts))

        U = ca.SX.sym("U", 2, N)
        mu = ca.SX.sym("mu")

        def rollout_cost(Useq: Any) -> tuple:
            x, up, J, X = x_hat, u_prev, 0, [x_hat]
            for k in range(N):
                lv, x = stage(x, up, Useq[:, k], False)
                J += lv
                up = Useq[:, k]
                X.append(x)
            J += W["terminal_weight"] * ca.sumsqr(x[:2] - goal)
            return J, ca.horzcat(*X)

        # ---- backward pass: rollout, derivatives, costates, Riccati with the box QP
        X = [x_hat]
        data = []
        T0 = ca.SX.zeros(4)
        rho_stages: list[Any] = []
        up = u_prev
        for k in range(N):
            lv, x1, Jf, l_xu, l_up, H_xu, gamma, rm = stage(X[k], up, U[:, k], True)
            rho_stages.append(rm)
            T0 += lv
            data.append((Jf, l_xu, l_up, H_xu, gamma))
            up = U[:, k]
            X.append(x1)
        eN = X[N][:2] - goal
        terms = ca.vertcat(T0, W["terminal_weight"] * ca.sumsqr(eN), 0)
        J0 = ca.sum1(terms)
        lam = ca.vertcat(2 * W["terminal_weight"] * eN, 0)  # λ_N = m_x
        m_xx = ca.diagcat(2 * W["terminal_weight"] * ca.SX.eye(2), ca.SX.zeros(1, 1))
        Pm = ca.diagcat(m_xx, ca.SX.zeros(2, 2))  # over z = (x, up)
        sv = ca.vertcat(lam, ca.SX.zeros(2))
        lam_up_next = ca.SX.zeros(2)  # ∂ℓ_{k+1}/∂u_k through the rate term
        kff, Kfb, grads, curv, dirs = [None] * N, [None] * N, [None] * N, [None] * N, [None] * N
        dJ1 = dJ2 = 0
        for k in reversed(range(N)):
            Jf, l_xu, l_up, H_xu, gamma = data[k]
            f_x, f_u = Jf[:, :3], Jf[:, 3:]
            # reduced gradient of V in u_k, and the costate of x_k
            grads[k] = l_xu[3:] + ca.mtimes(f_u.T, lam) + lam_up_next
            Hf = Fh(X[k], U[:, k], lam + ca.vertcat(gamma, 0))
            Hxu = H_xu + Hf
            # stage Hessian over (z, u) = (x, up, u); the rate term couples up and u
            H_zz = ca.diagcat(Hxu[:3, :3], ca.diag(2 * Sw))
            H_uz = ca.horzcat(Hxu[3:, :3], -ca.diag(2 * Sw))
            H_uu = Hxu[3:, 3:] + ca.diag(2 * R + 2 * Sw)
            l_z = ca.vertcat(l_xu[:3], l_up)
            l_u = l_xu[3:]
            A = ca.diagcat(f_x, ca.SX.zeros(2, 2))
            B = ca.vertcat(f_u, ca.SX.eye(2))
            PA, PB = ca.mtimes(Pm, A), ca.mtimes(Pm, B)
            Q_zz = H_zz + ca.mtimes(A.T, PA)
            Q_uz = H_uz + ca.mtimes(B.T, PA)
            Q_uu = H_uu + ca.mtimes(B.T, PB)
            q_z = l_z + ca.mtimes(A.T, sv)
            q_u = l_u + ca.mtimes(B.T, sv)
            a0, b, c0 = Q_uu[0, 0], 0.5 * (Q_uu[0, 1] + Q_uu[1, 0]), Q_uu[1, 1]
            eps = 1e-8 * (1 + ca.fabs(a0) + ca.fabs(c0))
            lmin = 0.5 * (a0 + c0) - ca.sqrt(0.25 * (a0 - c0) ** 2 + b**2)
            shift = _flip(ca, lmin, eps) + mu
            a, c = a0 + shift, c0 + shift
            # 1. which inputs the step clamps: the box QP of the (convexified) model, with the
            #    bounds of δu around ū_k, solved exactly (interior point, else the best edge)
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
            tiny = 1e-12
            f1 = 1 - ca.logic_or(d1 <= l1 + tiny, d1 >= u1 - tiny) * (1 - free)
            f2 = 1 - ca.logic_or(d2 <= l2 + tiny, d2 >= u2 - tiny) * (1 - free)
            # 2. the Newton step in the free inputs, the clamped ones held at their bound; the
            #    model convexified only where its free block is not positive definite
            s1 = _flip(ca, a0, eps) + mu  # one input free
            s2 = _flip(ca, c0, eps) + mu
            k_both = ca.vertcat(e1, e2)  # both free: the interior point of step 1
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
            kff[k], Kfb[k] = kk, K
            # the least curvature of the model in the free inputs, and its direction: negative
            # at a saddle point of V, which a Newton step does not leave
            ev1, ev2 = ca.vertcat(b, lmin - a0), ca.vertcat(lmin - c0, b)
            ev = ca.if_else(ca.sumsqr(ev1) >= ca.sumsqr(ev2), ev1, ev2)
            ev = ev / ca.sqrt(ca.sumsqr(ev) + 1e-300)
            curv[k] = w_b * lmin + w_1 * a0 + w_2 * c0 + w_0 * 1e30
            dirs[k] = w_b * ev + w_1 * ca.vertcat(1, 0) + w_2 * ca.vertcat(0, 1)
            dJ1 += ca.dot(kk, q_u)
            dJ2 += 0.5 * ca.dot(kk, ca.mtimes(Qr, kk))
            KQ = ca.mtimes(K.T, Qr)
            Pm = Q_zz + ca.mtimes(KQ, K) + ca.mtimes(K.T, Q_uz) + ca.mtimes(Q_uz.T, K)
            Pm = 0.5 * (Pm + Pm.T)
            sv = q_z + ca.mtimes(KQ, kk) + ca.mtimes(K.T, q_u) + ca.mtimes(Q_uz.T, kk)
            # costates for the reduced gradient
            lam = l_xu[:3] + ca.mtimes(f_x.T, lam)
            lam_up_next = l_up
        G = ca.horzcat(*grads)
        pg = ca.mmax(ca.fabs(ca.fmin(ca.repmat(hi, 1, N), ca.fmax(ca.repmat(lo, 1, N), U - G)) - U))
        Xb = ca.horzcat(*X)
        kmat, Kmat = ca.horzcat(*kff), ca.horzcat(*Kfb)
        opts = {"cse": True}
        self._direction = ca.Function("ddp_backward", [U, par, lo, hi, mu],
                                      [J0, pg, kmat, Kmat, Xb, dJ1, dJ2, terms,
                                       ca.vertcat(*curv), ca.horzcat(*dirs),
                                       ca.mmin(ca.vertcat(*rho_stages))], opts)

        # ---- forward trial at step length α
        alpha = ca.SX.sym("alpha")
        kin, Kin = ca.SX.sym("k", 2, N), ca.SX.sym("K", 2, 5 * N)
        Xin = ca.SX.sym("Xbar", 3, N + 1)
        x, up_new, up_old = x_hat, u_prev, u_prev
        Unew = []
        for k in range(N):
            dz = ca.vertcat(x - Xin[:, k], up_new - up_old)
            u = U[:, k] + alpha * kin[:, k] + ca.mtimes(Kin[:, 5 * k:5 * k + 5], dz)
            u = ca.fmin(hi, ca.fmax(lo, u))
            Unew.append(u)
            x = F(x, u)
            up_new, up_old = u, U[:, k]
        Unew = ca.horzcat(*Unew)
        Jn, Xn = rollout_cost(Unew)
        self._trial = ca.Function("ddp_forward", [U, kin, Kin, Xin, par, lo, hi, alpha],
                                  [Unew, Jn, Xn], opts)

    # ------------------------------------------------------------------------------ solve
    def _workspace(self) -> "_Workspace":
        ws = getattr(self._local, "ws", None)
        if ws is None:
            ws = self._local.ws = _Workspace(self)
        return ws

    def solve(self, U0: np.ndarray, par: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              max_iter: int, tol: float) -> tuple:
        """Projected Newton iterations from the inputs U0 (N, 2): (ok, status, iterations,
        the decision vector (x_0, u_0, …, x_N), cost, its terms, the least clearance ρ of
        its chord points); never raises."""
        ws = self._workspace()
        ws.U[:] = np.clip(np.asarray(U0, dtype=float), lo, hi).ravel()
        ws.par[:] = par
        ws.lo[:], ws.hi[:] = lo, hi
        ws.mu[0] = 0.0
        it, status, slow = 0, "max_iter", 0
        while True:
            ws.backward()
            J, pg, d1, d2 = ws.J0[0], ws.pg[0], ws.dJ1[0], ws.dJ2[0]
            if not (np.isfinite(J) and np.isfinite(pg)):
                return False, "non-finite cost or gradient", it, None, np.inf, None, np.nan
            if it >= max_iter:
                break
            if pg <= tol:
                if self._leave_saddle(ws, J):
                    it += 1
                    continue
                status = "success" if ws.curv.min() >= self._neg_curv(ws) else "saddle point"
                break
            it += 1
            for a in _ALPHAS:
                ws.alpha[0] = a
                ws.forward()
                Jn = ws.Jn[0]
                if Jn < J and J - Jn >= -1e-4 * min(a * d1 + a * a * d2, 0.0):
                    ws.U[:] = ws.Un
                    ws.mu[0] = ws.mu[0] / 10 if ws.mu[0] > 1e-6 else 0.0
                    slow = slow + 1 if J - Jn < 1e-10 * (1 + abs(J)) else 0
                    break
            else:  # no step length decreases the cost: convexify more (Levenberg–Marquardt)
                ws.mu[0] = max(10 * ws.mu[0], 1e-4 * (1 + abs(J)))
                if ws.mu[0] > 1e6 * (1 + abs(J)):
                    status = "acceptable" if pg <= _ACCEPTABLE else "line search failed"
                    break
            if slow >= 3:  # three steps in a row too short to matter
                ws.backward()  # the terms and plan of the point reached
                status = "acceptable" if ws.pg[0] <= _ACCEPTABLE else "no progress"
                J = ws.J0[0]
                break
        U, X = ws.U.reshape(-1, 2), ws.X.reshape(-1, 3)
        if it >= max_iter and pg <= tol:
            status = "success" if ws.curv.min() >= self._neg_curv(ws) else "saddle point"
        if not (np.all(np.isfinite(U)) and np.all(np.isfinite(X))):
            return False, "non-finite plan", it, None, np.inf, None, np.nan
        # the terms are those of the plan returned: the last backward pass was at U
        ok = status in ("success", "acceptable", "saddle point")
        return (ok, status, it, self.pack(X.T, U.T), float(J), ws.terms.tolist(),
                float(ws.clearance[0]))

    @staticmethod
    def _neg_curv(ws: "_Workspace") -> float:
        return -1e-6 * (1 + abs(ws.J0[0]))

    def _leave_saddle(self, ws: "_Workspace", J: float) -> bool:
        """At a stationary point with negative curvature (a symmetric plan into an obstacle,
        say), step along the direction of least curvature of the last stage whose Q_uu has a
        negative eigenvalue, the stages after it following the Riccati feedback — unmodified
        after that stage, so that V's curvature along the step is that eigenvalue — with either
        sign, the step halved until the cost falls."""
        neg = np.flatnonzero(ws.curv < self._neg_curv(ws))
        if neg.size == 0:
            return False
        j = int(neg[-1])
        k_saved = ws.k.copy()
        d = ws.dirs[2 * j:2 * j + 2] * 0.5 * (ws.hi - ws.lo)
        ws.alpha[0] = 1.0
        best, best_u = J, None
        for tau in _SADDLE_STEPS:
            for sign in (1.0, -1.0):
                ws.k[:] = 0.0
                ws.k[2 * j:2 * j + 2] = sign * tau * d
                ws.forward()
                if ws.Jn[0] < best:
                    best, best_u = ws.Jn[0], ws.Un.copy()
            if best_u is not None:
                break
        ws.k[:] = k_saved
        if best_u is None:
            return False
        ws.U[:] = best_u
        return True


class _Workspace:
    """Arrays bound to the generated functions' inputs and outputs (CasADi's buffer interface,
    no conversion per call); the backward pass writes the k, K, x̄ the forward trial reads.
    One per thread."""

    def __init__(self, ddp: Ddp) -> None:
        s = ddp.shape
        N, n_par = s.horizon, ddp._direction.nnz_in(1)
        z = np.zeros
        self.U, self.par, self.lo, self.hi, self.mu = z(2 * N), z(n_par), z(2), z(2), z(1)
        self.J0, self.pg, self.k, self.K, self.X = z(1), z(1), z(2 * N), z(10 * N), z(3 * (N + 1))
        self.dJ1, self.dJ2, self.terms, self.curv, self.dirs = z(1), z(1), z(6), z(N), z(2 * N)
        self.clearance = z(1)
        self.alpha, self.Un, self.Jn, self.Xn = z(1), z(2 * N), z(1), z(3 * (N + 1))
        self._fb, self.backward = ddp._direction.buffer()
        for i, a in enumerate((self.U, self.par, self.lo, self.hi, self.mu)):
            self._fb.set_arg(i, memoryview(a))
        for i, a in enumerate((self.J0, self.pg, self.k, self.K, self.X, self.dJ1, self.dJ2,
                                 self.terms, self.curv, self.dirs, self.clearance)):
            self._fb.set_res(i, memoryview(a))
        self._tb, self.forward = ddp._trial.buffer()
        for i, a in enumerate((self.U, self.k, self.K, self.X, self.par, self.lo, self.hi, self.alpha)):
            self._tb.set_arg(i, memoryview(a))
        for i, a in enumerate((self.Un, self.Jn, self.Xn)):
            self._tb.set_res(i, memoryview(a))
