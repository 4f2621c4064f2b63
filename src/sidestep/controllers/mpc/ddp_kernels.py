"""Hand-written C for the chord points' terms of the Riccati–Newton solver (:mod:`.ddp`): the
stage cost at one point p, its gradient and Hessian, and its value alone — the functions
``point_cost`` and ``point_value`` of :mod:`.ddp_passes`, which take most of a pass's time
(every chord point against every disc slot). The compiled passes call these in place of the
CasADi expressions (``jit``, disc obstacles only: a problem with polygon slots keeps the
expressions); the expressions stay the definition, which the interpreted solver evaluates and
the tests compare these with.

At one point p, over the disc slots j (centre q_j, radius r_j: the robot's + the disc's) with
d_j = q_j − p, dist_j = √(‖d_j‖² + 10⁻⁹), ρ_j = dist_j − r_j, n_j = d_j / dist_j and U, U', U''
the repulsion of :mod:`..field.potential` (floor ρ_f, continued along its tangent below):

    c   = (w_g ‖p − x_t‖²,  β Σ_j U(ρ_j)) / S
    ∇c  = (2 w_g (p − x_t) − β Σ_j U'(ρ_j) n_j) / S
    ∇²c = (2 w_g I + β Σ_j [(U''(ρ_j) − b_j) n_j n_jᵀ + b_j I]) / S,   b_j = U'(ρ_j) / max(dist_j, r_j)

and the least clearance min_j ρ_j; S is the number of chord points per step. The clearances
are computed for every slot in a branch-free loop (vectorised by the compiler); the derivative
terms only for the slots within the influence (t = max(1/max(ρ_j, ρ_f) − 1/ρ_0, 0) > 0), below
the floor or not finite: beyond ρ_0 each of a slot's terms is a zero (±0), which leaves every
sum as it is; the sums are taken in slot order, as the expressions take them.
The functions follow CasADi's calling convention for external functions (``casadi_int``
sparsity arrays, ``name_n_in``, ``name_work`` …), so that the generated passes call them as
they would call a CasADi function.
"""

from __future__ import annotations

from dataclasses import fields

from ..field.potential import RHO_FLOOR
from .problem import OcpShape, OcpWeights


def names(shape: OcpShape) -> tuple[str, str]:
    """The C names of the two kernels of ``shape`` (by its disc slots and chord points)."""
    tag = f"m{shape.n_obstacles}_s{shape.substeps}"
    return f"sidestep_point_cost_{tag}", f"sidestep_point_value_{tag}"


def applies(shape: OcpShape) -> bool:
    """Whether the kernels stand for the expressions: disc obstacles only."""
    return shape.n_polygons == 0


def source(shape: OcpShape, n_par: int) -> str:
    """The C source of both kernels for ``shape`` with a parameter vector of ``n_par`` entries
    (the layout of :class:`.problem.OcpParameters`: x̂, goal, previous input, disc centres (x, y
    per slot), radii, then the weights)."""
    if not applies(shape):
        raise ValueError("the point kernels handle disc obstacles only (no polygon slots)")
    M, S = shape.n_obstacles, shape.substeps
    w0 = 7 + 3 * M
    if n_par != w0 + len(fields(OcpWeights)):
        raise ValueError(f"parameter vector of {n_par} entries, expected {w0 + len(fields(OcpWeights))}")
    cost, value = names(shape)
    rf = repr(float(RHO_FLOOR))
    rf2 = repr(float(RHO_FLOOR) ** 2)
    inv_rf = repr(1 / float(RHO_FLOOR))
    head = f"""#include <math.h>
#ifndef casadi_int
#define casadi_int long long int
#endif
#define M_ {M}
#define S_ {S}.0
#define Q0_ 7
#define R0_ {7 + 2 * M}
#define W0_ {w0}
#define NPAR_ {n_par}
/* C99's fmax and fmin (a NaN argument gives the other one) as selects, which vectorise */
#define SIDESTEP_FMAXC(x, c) ((x) > (c) ? (x) : (c))
#define SIDESTEP_FMINC(x, c) ((x) < (c) ? (x) : (c))
#define SIDESTEP_FMAX(x, y) ((x) != (x) ? (y) : (y) != (y) ? (x) : (x) > (y) ? (x) : (y))
static const casadi_int sidestep_sp_p[] = {{2, 1, 0, 2, 0, 1}};
static const casadi_int sidestep_sp_par[] = {{NPAR_, 1, 0, NPAR_, """ + ", ".join(map(str, range(n_par))) + f"""}};
static const casadi_int sidestep_sp_c[] = {{2, 1, 0, 2, 0, 1}};
static const casadi_int sidestep_sp_H[] = {{2, 2, 0, 2, 4, 0, 1, 0, 1}};
static const casadi_int sidestep_sp_s[] = {{1, 1, 0, 1, 0}};

/* every slot's repulsion U(rho) and clearance rho; with derivatives also U'(rho), the Hessian
   weights a = U'' - b, b = U' / max(dist, r), and the unit vector n to the disc. Straight-line
   loops without branches, which the compiler vectorises. */
static void sidestep_discs(const double* p, const double* par, double* U, double* rho) {{
  const double k = par[W0_ + 2], c0 = 1.0 / par[W0_ + 3];
  const double fs = (-k) * fmax(0.0, {inv_rf} - c0) / {rf2};
  const double px = p[0], py = p[1];
  int j;
  for (j = 0; j < M_; ++j) {{
    double dx = par[Q0_ + 2 * j] - px, dy = par[Q0_ + 2 * j + 1] - py;
    double rj = sqrt((dx * dx + dy * dy) + 1e-9) - par[R0_ + j];
    double t = SIDESTEP_FMAXC(1.0 / SIDESTEP_FMAXC(rj, {rf}) - c0, 0.0);
    U[j] = 0.5 * k * (t * t) + fs * SIDESTEP_FMINC(rj - {rf}, 0.0);
    rho[j] = rj;
  }}
}}

int {cost}(const double** arg, double** res, casadi_int* iw, double* w, int mem) {{
  const double *p = arg[0], *par = arg[1];
  double dxs[M_], dys[M_], dist[M_], tt[M_], rho[M_];
  const double w_g = par[W0_], beta = par[W0_ + 1];
  const double k = par[W0_ + 2], c0 = 1.0 / par[W0_ + 3];
  const double fs = (-k) * fmax(0.0, {inv_rf} - c0) / {rf2};
  const double px = p[0], py = p[1];
  const double ex = px - par[3], ey = py - par[4];
  const int every = !(k - k == 0.0);  /* k not finite: no slot is skipped */
  double sU = 0.0, sgx = 0.0, sgy = 0.0, hxx = 0.0, hxy = 0.0, hyy = 0.0, rmin;
  int j;
  for (j = 0; j < M_; ++j) {{  /* clearances (vectorised) */
    double dx = par[Q0_ + 2 * j] - px, dy = par[Q0_ + 2 * j + 1] - py;
    double dj = sqrt((dx * dx + dy * dy) + 1e-9);
    double rj = dj - par[R0_ + j];
    dxs[j] = dx;
    dys[j] = dy;
    dist[j] = dj;
    rho[j] = rj;
    tt[j] = SIDESTEP_FMAXC(1.0 / SIDESTEP_FMAXC(rj, {rf}) - c0, 0.0);
  }}
  /* the terms of the slots within the influence (t > 0), below the floor or not finite, in
     slot order as the expressions sum; beyond rho_0 every term is a zero, which adds nothing */
  for (j = 0; j < M_; ++j) {{
    double rj = rho[j], t = tt[j];
    if (every || t > 0.0 || !(rj >= {rf})) {{
      double dj = dist[j], rr = par[R0_ + j];
      double rc = SIDESTEP_FMAXC(rj, {rf});
      double rc2 = rc * rc;
      double slope = ((-k) * t) / rc2;
      double q4 = k / (rc2 * rc2);
      double curv = (t > 0.0 ? q4 : 0.0) + (2.0 * k) * t / (rc2 * rc);
      int below = rj < {rf};
      double d1 = below ? fs : slope;
      double d2 = below ? 0.0 : curv;
      double b = d1 / SIDESTEP_FMAX(dj, rr);
      double a = d2 - b;
      double nx = dxs[j] / dj, ny = dys[j] / dj;
      sU += 0.5 * k * (t * t) + fs * SIDESTEP_FMINC(rj - {rf}, 0.0);
      sgx += nx * d1;
      sgy += ny * d1;
      hxx += a * (nx * nx) + b;
      hxy += a * nx * ny;
      hyy += a * (ny * ny) + b;
    }}
  }}
  rmin = rho[0];
  for (j = 1; j < M_; ++j) rmin = fmin(rmin, rho[j]);
  if (res[0]) {{ res[0][0] = w_g * (ex * ex + ey * ey) / S_; res[0][1] = beta * sU / S_; }}
  if (res[1]) {{
    res[1][0] = (2.0 * w_g * ex - beta * sgx) / S_;
    res[1][1] = (2.0 * w_g * ey - beta * sgy) / S_;
  }}
  if (res[2]) {{
    res[2][0] = (2.0 * w_g + beta * hxx) / S_;
    res[2][1] = beta * hxy / S_;
    res[2][2] = beta * hxy / S_;
    res[2][3] = (2.0 * w_g + beta * hyy) / S_;
  }}
  if (res[3]) res[3][0] = rmin;
  return 0;
}}

int {value}(const double** arg, double** res, casadi_int* iw, double* w, int mem) {{
  const double *p = arg[0], *par = arg[1];
  double U[M_], rho[M_];
  const double w_g = par[W0_], beta = par[W0_ + 1];
  const double ex = p[0] - par[3], ey = p[1] - par[4];
  double sU = 0.0;
  int j;
  sidestep_discs(p, par, U, rho);
  for (j = 0; j < M_; ++j) sU += U[j];
  if (res[0]) {{ res[0][0] = w_g * (ex * ex + ey * ey) / S_; res[0][1] = beta * sU / S_; }}
  return 0;
}}
"""
    tail = ""
    for name, outs in ((cost, ("sidestep_sp_c", "sidestep_sp_c", "sidestep_sp_H", "sidestep_sp_s")),
                       (value, ("sidestep_sp_c",))):
        tail += f"""
casadi_int {name}_n_in(void) {{ return 2; }}
casadi_int {name}_n_out(void) {{ return {len(outs)}; }}
const casadi_int* {name}_sparsity_in(casadi_int i) {{
  return i == 0 ? sidestep_sp_p : i == 1 ? sidestep_sp_par : 0;
}}
const casadi_int* {name}_sparsity_out(casadi_int i) {{
  switch (i) {{
""" + "".join(f"    case {i}: return {sp};\n" for i, sp in enumerate(outs)) + f"""    default: return 0;
  }}
}}
int {name}_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w) {{
  if (sz_arg) *sz_arg = 2;
  if (sz_res) *sz_res = {len(outs)};
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}}
"""
    return head + tail


__all__ = ["applies", "names", "source"]
