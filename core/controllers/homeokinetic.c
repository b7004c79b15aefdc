/* The paper's rule, one step in place: DESIGN.md, "The learning rule, exactly".
 * Gradient descent of E = xi^T Q^-1 xi on C, H; the delta rule on A, B. */
#include "homeokinetic.h"

#include <math.h>

#include "linalg.h"

/* One learning step from (x_prev, y_prev) to x; 0 when Q is not positive definite. Inlined
 * with constant sizes below, so that the compiler unrolls the small loops. */
static inline __attribute__((always_inline)) int learn_sized(ltrRuleIO* io,
    const ltrHomeokineticParams* p, const int n,
                              const int m) {
  const double *x = io->x, *x_prev = io->x_prev, *y_prev = io->y_prev;
  double *C = io->C, *H = io->H, *A = io->A, *B = io->B, *xi = io->xi;
  double L[LTR_MAX_SENSORS * LTR_MAX_SENSORS], Q[LTR_MAX_SENSORS * LTR_MAX_SENSORS];
  double factor[LTR_MAX_SENSORS * LTR_MAX_SENSORS];
  double eta[LTR_MAX_SENSORS], v[LTR_MAX_SENSORS];
  double zeta[LTR_MAX_MOTORS], rho[LTR_MAX_MOTORS], y[LTR_MAX_MOTORS];

  for (int i = 0; i < n; i++) { /* model error of the last step's prediction */
    double prediction = B[i];
    for (int k = 0; k < m; k++) prediction += A[i * m + k] * y_prev[k];
    xi[i] = x[i] - prediction;
  }
  /* y = tanh(C x_prev + H) with this C, H is the last step's output y_prev, computed by the
   * same operations (ltr_homeokinetic_step below): taken as it is, not again; its slope g'
   * goes to zeta for now */
  for (int k = 0; k < m; k++) {
    y[k] = y_prev[k];
    zeta[k] = 1.0 - y[k] * y[k];
  }
  for (int i = 0; i < n; i++) { /* L = A diag(g') C */
    for (int j = 0; j < n; j++) {
      double total = 0.0;
      for (int k = 0; k < m; k++) total += A[i * m + k] * zeta[k] * C[k * n + j];
      L[i * n + j] = total;
    }
  }
  ltr_gram_plus_ridge(L, n, n, p->regularization, Q); /* Q = L L^T + lambda I */
  if (!ltr_cholesky_solve(Q, xi, n, factor, eta)) return 0;
  double error = 0.0;
  for (int i = 0; i < n; i++) error += xi[i] * eta[i];
  for (int j = 0; j < n; j++) { /* v = L^T eta */
    double total = 0.0;
    for (int i = 0; i < n; i++) total += L[i * n + j] * eta[i];
    v[j] = total;
  }
  for (int k = 0; k < m; k++) { /* zeta = g' * (A^T eta); rho = C v */
    double total = 0.0;
    for (int i = 0; i < n; i++) total += A[i * m + k] * eta[i];
    zeta[k] *= total;
    total = 0.0;
    for (int j = 0; j < n; j++) total += C[k * n + j] * v[j];
    rho[k] = total;
  }
  for (int k = 0; k < m; k++) {
    double anti_hebbian = 2.0 * zeta[k] * rho[k] * y[k];
    for (int j = 0; j < n; j++) {
      C[k * n + j] +=
          ltr_clip(p->eps_c * (zeta[k] * v[j] - anti_hebbian * x_prev[j]), p->update_clip);
    }
    H[k] += ltr_clip(-p->eps_c * anti_hebbian, p->update_clip);
  }
  for (int i = 0; i < n; i++) {
    for (int k = 0; k < m; k++) {
      A[i * m + k] += ltr_clip(p->eps_a * xi[i] * y_prev[k], p->model_update_clip);
    }
    B[i] += ltr_clip(p->eps_a * xi[i], p->model_update_clip);
  }
  *io->error = error;
  return 1;
}

/* The sensor kinds' sizes (axis, IR, axis+IR with three motors) as constants, else any. */
static int learn(ltrRuleIO* io, const ltrHomeokineticParams* p) {
  if (io->m == 3) {
    switch (io->n) {
      case 3: return learn_sized(io, p, 3, 3);
      case 6: return learn_sized(io, p, 6, 3);
      case 9: return learn_sized(io, p, 9, 3);
      default: break;
    }
  }
  return learn_sized(io, p, io->n, io->m);
}

int ltr_homeokinetic_step(ltrRuleIO* io) {
  const ltrHomeokineticParams* p = (const ltrHomeokineticParams*)io->params;
  if (io->has_prev && !learn(io, p)) return LTR_STEP_DIVERGED;
  int finite = 1;
  for (int k = 0; k < io->m; k++) { /* y = tanh(C x + H) with the updated C, H */
    double z = io->H[k];
    for (int j = 0; j < io->n; j++) z += io->C[k * io->n + j] * io->x[j];
    io->y[k] = tanh(z);
    finite = finite && isfinite(io->y[k]);
  }
  return finite ? LTR_STEP_OK : LTR_STEP_DIVERGED;
}
