/* Sox, one step in place: the numpy reference is sox.step, the equations are in sox.py's
 * docstring. The loop's Jacobian L = A diag(g') C + S is inverted with its LU factors when
 * it is invertible (L^+ = L^-1), and with L^T (L L^T + ridge I)^-1, the pseudo-inverse's
 * limit, when a pivot says it is singular. */
#include "sox.h"

#include <math.h>

#include "linalg.h"

/* The constants of sox.py (K.clip_controller, K.clip_model, LOG_ERROR_*, K.s_damping_factor), and
 * the compiled solve's own: keep them equal to the Python ones. */
static const ltrSoxConstants K = {
    .clip_controller = 0.05,
    .clip_model = 0.1,
    .log_error_scale = 0.1,
    .log_error_offset = 0.001,
    .s_damping_factor = 10.0,
};
static const double PINV_RIDGE = 1e-9;       /* ridge of the singular fallback (rounding vs bias) */
static const double SINGULAR_PIVOT = 1e-9;   /* a pivot below this times L's largest entry */

/* v = L^+ xi and chi = (L^+)^T v for L (n x n); 0 when even the ridge's Gram matrix is not
 * positive definite (a non-finite L). */
static int pseudo_inverse_solves(const double* L, const double* xi, int n, double* v,
                                 double* chi) {
  double lu[LTR_MAX_SENSORS * LTR_MAX_SENSORS];
  int pivots[LTR_MAX_SENSORS];
  if (ltr_lu_factor(L, n, lu, pivots, SINGULAR_PIVOT)) { /* L invertible: L^+ = L^-1 */
    ltr_lu_solve(lu, pivots, n, xi, v);             /* v = L^-1 xi */
    ltr_lu_solve_transposed(lu, pivots, n, v, chi); /* chi = L^-T v */
    return 1;
  }
  /* Q is all written by ltr_gram_plus_ridge; zeroed so that gcc -O2 sees no unset read */
  double Q[LTR_MAX_SENSORS * LTR_MAX_SENSORS] = {0.0};
  double factor[LTR_MAX_SENSORS * LTR_MAX_SENSORS];
  double eta[LTR_MAX_SENSORS], rhs[LTR_MAX_SENSORS];
  ltr_gram_plus_ridge(L, n, n, PINV_RIDGE, Q); /* Q = L L^T + ridge I */
  if (!ltr_cholesky_solve(Q, xi, n, factor, eta)) return 0;
  for (int j = 0; j < n; j++) { /* v = L^T eta = L^+ xi */
    double total = 0.0;
    for (int i = 0; i < n; i++) total += L[i * n + j] * eta[i];
    v[j] = total;
  }
  for (int i = 0; i < n; i++) { /* chi = (L^+)^T v = Q^-1 L v */
    double total = 0.0;
    for (int j = 0; j < n; j++) total += L[i * n + j] * v[j];
    rhs[i] = total;
  }
  return ltr_cholesky_solve(Q, rhs, n, factor, chi);
}

/* One learning step from (x_prev, y_prev) to x, S being the state row; writes xi and E. */
static int learn(ltrRuleIO* io, const ltrSoxParams* p, double* S) {
  const int n = io->n, m = io->m;
  const double *x = io->x, *x_prev = io->x_prev, *y_prev = io->y_prev;
  double *C = io->C, *H = io->H, *A = io->A, *B = io->B, *xi = io->xi;
  double L[LTR_MAX_SENSORS * LTR_MAX_SENSORS], v[LTR_MAX_SENSORS], chi[LTR_MAX_SENSORS];
  double y[LTR_MAX_MOTORS], slope[LTR_MAX_MOTORS], mu[LTR_MAX_MOTORS], epsrel[LTR_MAX_MOTORS];

  for (int i = 0; i < n; i++) { /* xi = x_t - (A y_{t-1} + S x_{t-1} + B) */
    double prediction = B[i];
    for (int k = 0; k < m; k++) prediction += A[i * m + k] * y_prev[k];
    for (int j = 0; j < n; j++) prediction += S[i * n + j] * x_prev[j];
    xi[i] = x[i] - prediction;
  }
  for (int k = 0; k < m; k++) { /* y = tanh(C x_{t-1} + H) with the current C, and g' */
    double z = H[k];
    for (int j = 0; j < n; j++) z += C[k * n + j] * x_prev[j];
    y[k] = tanh(z);
    slope[k] = 1.0 - y[k] * y[k];
  }
  for (int i = 0; i < n; i++) { /* L = A diag(g') C + S */
    for (int j = 0; j < n; j++) {
      double total = S[i * n + j];
      for (int k = 0; k < m; k++) total += A[i * m + k] * slope[k] * C[k * n + j];
      L[i * n + j] = total;
    }
  }
  if (!pseudo_inverse_solves(L, xi, n, v, chi)) {
    *io->error = NAN;
    return 0;
  }
  double error = 0.0; /* E = v^T v */
  for (int j = 0; j < n; j++) error += v[j] * v[j];
  for (int k = 0; k < m; k++) { /* mu = g' (A^T chi); epsrel = 2 sense mu (C v) */
    double total = 0.0;
    for (int i = 0; i < n; i++) total += A[i * m + k] * chi[i];
    mu[k] = slope[k] * total;
    total = 0.0;
    for (int j = 0; j < n; j++) total += C[k * n + j] * v[j];
    epsrel[k] = 2.0 * p->sense * mu[k] * total;
  }
  double factor_c = p->eps_c;
  if (p->logarithmic != 0.0) factor_c *= K.log_error_scale / (error + K.log_error_offset);
  const double damping = p->damping;
  if (p->eps_a > 0.0) { /* the model, A learnt with the y of the current C */
    for (int i = 0; i < n; i++) {
      for (int k = 0; k < m; k++) {
        A[i * m + k] += ltr_clip(p->eps_a * xi[i] * y[k], K.clip_model);
        if (damping != 0.0) { /* pulled back towards its start, the identity */
          double gap = (i == k ? 1.0 : 0.0) - A[i * m + k];
          A[i * m + k] += ltr_clip(damping * gap * gap * gap, K.clip_model);
        }
      }
      if (p->extended_model != 0.0) {
        for (int j = 0; j < n; j++) {
          double update =
              p->eps_a * xi[i] * x_prev[j] - K.s_damping_factor * damping * S[i * n + j];
          S[i * n + j] += ltr_clip(update, K.clip_model);
        }
      }
      B[i] += ltr_clip(p->eps_a * xi[i] - damping * B[i], K.clip_model);
    }
  }
  if (p->eps_c > 0.0) { /* the controller */
    for (int k = 0; k < m; k++) {
      double anti_hebbian = epsrel[k] * y[k];
      for (int j = 0; j < n; j++) {
        C[k * n + j] += ltr_clip(factor_c * (mu[k] * v[j] - anti_hebbian * x_prev[j]),
                                 K.clip_controller);
        if (damping != 0.0) { /* pulled back towards its start, c_init I */
          double gap = (k == j ? p->c_init : 0.0) - C[k * n + j];
          C[k * n + j] += ltr_clip(damping * gap * gap * gap, K.clip_controller);
        }
      }
      H[k] += ltr_clip(-factor_c * anti_hebbian, K.clip_controller);
    }
  }
  *io->error = error;
  return isfinite(error) && ltr_all_finite(C, m * n) && ltr_all_finite(H, m) &&
         ltr_all_finite(A, n * m) && ltr_all_finite(B, n) && ltr_all_finite(S, n * n);
}

int ltr_sox_step(ltrRuleIO* io) {
  const ltrSoxParams* p = (const ltrSoxParams*)io->params;
  const int n = io->n, m = io->m;
  for (int k = 0; k < m; k++) { /* output first, with the C, H of the last step */
    double z = io->H[k];
    for (int j = 0; j < n; j++) z += io->C[k * n + j] * io->x[j];
    io->y[k] = tanh(z);
  }
  if (!io->has_prev) { /* the first step after a start: nothing to learn from */
    for (int i = 0; i < n; i++) io->xi[i] = 0.0;
    *io->error = 0.0;
    return LTR_STEP_OK;
  }
  if (!learn(io, p, io->state)) return LTR_STEP_DIVERGED;
  return ltr_all_finite(io->y, m) ? LTR_STEP_OK : LTR_STEP_DIVERGED;
}

void ltr_sox_constants(ltrSoxConstants* out) { *out = K; }
