/* The chord points' terms of sidestep's Riccati-Newton MPC solver (controllers/mpc/ddp.py):
   the stage cost at one point p, its gradient and Hessian (SIDESTEP_COST), and its value alone
   (SIDESTEP_VALUE), over the M_ disc slots of the parameter vector. The equations are in
   ddp_kernels.py, which prepends the definitions of one problem shape:

     SIDESTEP_COST, SIDESTEP_VALUE   the two functions' names
     M_, S_                          disc slots, chord points per step (S_ a double)
     Q0_, R0_, W0_, NPAR_            where the disc centres, radii and weights start; the length
     PAR_ROWS_                       0, 1, ..., NPAR_ - 1 (the parameter vector's sparsity)
     RF_, RF2_, INV_RF_              the repulsion's floor rho_f, rho_f^2 and 1 / rho_f
*/
#include <math.h>
#ifndef casadi_int
#define casadi_int long long int
#endif
/* C99's fmax and fmin (a NaN argument gives the other one) as selects, which vectorise */
#define SIDESTEP_FMAXC(x, c) ((x) > (c) ? (x) : (c))
#define SIDESTEP_FMINC(x, c) ((x) < (c) ? (x) : (c))
#define SIDESTEP_FMAX(x, y) ((x) != (x) ? (y) : (y) != (y) ? (x) : (x) > (y) ? (x) : (y))
static const casadi_int sidestep_sp_p[] = {2, 1, 0, 2, 0, 1};
static const casadi_int sidestep_sp_par[] = {NPAR_, 1, 0, NPAR_, PAR_ROWS_};
static const casadi_int sidestep_sp_c[] = {2, 1, 0, 2, 0, 1};
static const casadi_int sidestep_sp_H[] = {2, 2, 0, 2, 4, 0, 1, 0, 1};
static const casadi_int sidestep_sp_s[] = {1, 1, 0, 1, 0};

/* every slot's repulsion U(rho) and clearance rho; with derivatives also U'(rho), the Hessian
   weights a = U'' - b, b = U' / max(dist, r), and the unit vector n to the disc. Straight-line
   loops without branches, which the compiler vectorises. */
static void sidestep_discs(const double* p, const double* par, double* U, double* rho) {
  const double k = par[W0_ + 2], c0 = 1.0 / par[W0_ + 3];
  const double fs = (-k) * fmax(0.0, INV_RF_ - c0) / RF2_;
  const double px = p[0], py = p[1];
  int j;
  for (j = 0; j < M_; ++j) {
    double dx = par[Q0_ + 2 * j] - px, dy = par[Q0_ + 2 * j + 1] - py;
    double rj = sqrt((dx * dx + dy * dy) + 1e-9) - par[R0_ + j];
    double t = SIDESTEP_FMAXC(1.0 / SIDESTEP_FMAXC(rj, RF_) - c0, 0.0);
    U[j] = 0.5 * k * (t * t) + fs * SIDESTEP_FMINC(rj - RF_, 0.0);
    rho[j] = rj;
  }
}

int SIDESTEP_COST(const double** arg, double** res, casadi_int* iw, double* w, int mem) {
  const double *p = arg[0], *par = arg[1];
  double dxs[M_], dys[M_], dist[M_], tt[M_], rho[M_];
  const double w_g = par[W0_], beta = par[W0_ + 1];
  const double k = par[W0_ + 2], c0 = 1.0 / par[W0_ + 3];
  const double fs = (-k) * fmax(0.0, INV_RF_ - c0) / RF2_;
  const double px = p[0], py = p[1];
  const double ex = px - par[3], ey = py - par[4];
  const int every = !(k - k == 0.0);  /* k not finite: no slot is skipped */
  double sU = 0.0, sgx = 0.0, sgy = 0.0, hxx = 0.0, hxy = 0.0, hyy = 0.0, rmin;
  int j;
  for (j = 0; j < M_; ++j) {  /* clearances (vectorised) */
    double dx = par[Q0_ + 2 * j] - px, dy = par[Q0_ + 2 * j + 1] - py;
    double dj = sqrt((dx * dx + dy * dy) + 1e-9);
    double rj = dj - par[R0_ + j];
    dxs[j] = dx;
    dys[j] = dy;
    dist[j] = dj;
    rho[j] = rj;
    tt[j] = SIDESTEP_FMAXC(1.0 / SIDESTEP_FMAXC(rj, RF_) - c0, 0.0);
  }
  /* the terms of the slots within the influence (t > 0), below the floor or not finite, in
     slot order as the expressions sum; beyond rho_0 every term is a zero, which adds nothing */
  for (j = 0; j < M_; ++j) {
    double rj = rho[j], t = tt[j];
    if (every || t > 0.0 || !(rj >= RF_)) {
      double dj = dist[j], rr = par[R0_ + j];
      double rc = SIDESTEP_FMAXC(rj, RF_);
      double rc2 = rc * rc;
      double slope = ((-k) * t) / rc2;
      double q4 = k / (rc2 * rc2);
      double curv = (t > 0.0 ? q4 : 0.0) + (2.0 * k) * t / (rc2 * rc);
      int below = rj < RF_;
      double d1 = below ? fs : slope;
      double d2 = below ? 0.0 : curv;
      double b = d1 / SIDESTEP_FMAX(dj, rr);
      double a = d2 - b;
      double nx = dxs[j] / dj, ny = dys[j] / dj;
      sU += 0.5 * k * (t * t) + fs * SIDESTEP_FMINC(rj - RF_, 0.0);
      sgx += nx * d1;
      sgy += ny * d1;
      hxx += a * (nx * nx) + b;
      hxy += a * nx * ny;
      hyy += a * (ny * ny) + b;
    }
  }
  rmin = rho[0];
  for (j = 1; j < M_; ++j) rmin = fmin(rmin, rho[j]);
  if (res[0]) { res[0][0] = w_g * (ex * ex + ey * ey) / S_; res[0][1] = beta * sU / S_; }
  if (res[1]) {
    res[1][0] = (2.0 * w_g * ex - beta * sgx) / S_;
    res[1][1] = (2.0 * w_g * ey - beta * sgy) / S_;
  }
  if (res[2]) {
    res[2][0] = (2.0 * w_g + beta * hxx) / S_;
    res[2][1] = beta * hxy / S_;
    res[2][2] = beta * hxy / S_;
    res[2][3] = (2.0 * w_g + beta * hyy) / S_;
  }
  if (res[3]) res[3][0] = rmin;
  return 0;
}

int SIDESTEP_VALUE(const double** arg, double** res, casadi_int* iw, double* w, int mem) {
  const double *p = arg[0], *par = arg[1];
  double U[M_], rho[M_];
  const double w_g = par[W0_], beta = par[W0_ + 1];
  const double ex = p[0] - par[3], ey = p[1] - par[4];
  double sU = 0.0;
  int j;
  sidestep_discs(p, par, U, rho);
  for (j = 0; j < M_; ++j) sU += U[j];
  if (res[0]) { res[0][0] = w_g * (ex * ex + ey * ey) / S_; res[0][1] = beta * sU / S_; }
  return 0;
}

/* CasADi's calling convention for external functions: the number and sparsity of the inputs
   and outputs, and the work each needs (none) */
#define SIDESTEP_CAT_(a, b) a##b
#define SIDESTEP_CAT(a, b) SIDESTEP_CAT_(a, b)

casadi_int SIDESTEP_CAT(SIDESTEP_COST, _n_in)(void) { return 2; }
casadi_int SIDESTEP_CAT(SIDESTEP_COST, _n_out)(void) { return 4; }
const casadi_int* SIDESTEP_CAT(SIDESTEP_COST, _sparsity_in)(casadi_int i) {
  return i == 0 ? sidestep_sp_p : i == 1 ? sidestep_sp_par : 0;
}
const casadi_int* SIDESTEP_CAT(SIDESTEP_COST, _sparsity_out)(casadi_int i) {
  switch (i) {
    case 0: return sidestep_sp_c;
    case 1: return sidestep_sp_c;
    case 2: return sidestep_sp_H;
    case 3: return sidestep_sp_s;
    default: return 0;
  }
}
int SIDESTEP_CAT(SIDESTEP_COST, _work)(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                      casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 2;
  if (sz_res) *sz_res = 4;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}

casadi_int SIDESTEP_CAT(SIDESTEP_VALUE, _n_in)(void) { return 2; }
casadi_int SIDESTEP_CAT(SIDESTEP_VALUE, _n_out)(void) { return 1; }
const casadi_int* SIDESTEP_CAT(SIDESTEP_VALUE, _sparsity_in)(casadi_int i) {
  return i == 0 ? sidestep_sp_p : i == 1 ? sidestep_sp_par : 0;
}
const casadi_int* SIDESTEP_CAT(SIDESTEP_VALUE, _sparsity_out)(casadi_int i) {
  switch (i) {
    case 0: return sidestep_sp_c;
    default: return 0;
  }
}
int SIDESTEP_CAT(SIDESTEP_VALUE, _work)(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw,
                                       casadi_int* sz_w) {
  if (sz_arg) *sz_arg = 2;
  if (sz_res) *sz_res = 1;
  if (sz_iw) *sz_iw = 0;
  if (sz_w) *sz_w = 0;
  return 0;
}
