/* DEP, one step in place: dep.py's module docstring gives the equations, its ``step`` the
 * numpy reference this follows operation for operation. A is fixed (dep.fixed_model). */
#include "dep.h"

#include <math.h>

#include "linalg.h"

static const ltrDepConstants K = {
    .norm_prefactor = 0.3,
    .norm_regularization = 1e-12,
    .bias_clip = 0.05,
    .bias_decay = 0.001,
};

int ltr_dep_step(ltrRuleIO* io) {
  const ltrDepParams* p = (const ltrDepParams*)io->params;
  const int n = io->n, m = io->m, d = p->time_distance;
  const double *A = io->A, *x = io->x, *y_prev = io->y_prev;
  double *C = io->C, *H = io->H, *chi = io->xi;
  double* C_update = io->state;          /* (m, n) */
  double* history = io->state + m * n;   /* (LTR_DEP_HISTORY, n), newest reading first */

  if (io->has_prev) { /* shift the register one step back, this reading in front */
    for (int s = LTR_DEP_HISTORY - 1; s > 0; s--) {
      for (int i = 0; i < n; i++) history[s * n + i] = history[(s - 1) * n + i];
    }
    for (int i = 0; i < n; i++) history[i] = x[i];
  } else { /* a fresh start: every reading the same, so the first velocities are 0 */
    for (int s = 0; s < LTR_DEP_HISTORY; s++) {
      for (int i = 0; i < n; i++) history[s * n + i] = x[i];
    }
  }
  double error = 0.0;
  for (int i = 0; i < n; i++) { /* chi = x_t - x_{t-1}; E = chi^T chi */
    chi[i] = history[i] - history[n + i];
    error += chi[i] * chi[i];
  }
  for (int k = 0; k < m; k++) {
    double mu = 0.0; /* (A^T chi)_k */
    for (int i = 0; i < n; i++) mu += A[i * m + k] * chi[i];
    for (int j = 0; j < n; j++) { /* C_u += urate (mu v^T - C_u), v = x_{t-d} - x_{t-d-1} */
      double v = history[d * n + j] - history[(d + 1) * n + j];
      C_update[k * n + j] += p->urate * (mu * v - C_update[k * n + j]);
    }
    double norm = 0.0; /* |row k of C_u A|^2 */
    for (int b = 0; b < m; b++) {
      double total = 0.0;
      for (int j = 0; j < n; j++) total += C_update[k * n + j] * A[j * m + b];
      norm += total * total;
    }
    double scale = K.norm_prefactor * p->kappa / (sqrt(norm) + K.norm_regularization);
    for (int j = 0; j < n; j++) C[k * n + j] = C_update[k * n + j] * scale;
    /* y_prev is read even without a last step, as the reference does (it is 0 after a
     * 'know nothing', which clears it) */
    H[k] -= ltr_clip(p->eps_h * y_prev[k], K.bias_clip) + K.bias_decay * H[k];
  }
  for (int k = 0; k < m; k++) { /* y = tanh(C x + H) with the new C, H */
    double z = H[k];
    for (int j = 0; j < n; j++) z += C[k * n + j] * x[j];
    io->y[k] = tanh(z);
  }
  *io->error = error;
  return LTR_STEP_OK; /* the loop checks y, A, B and the state for non-finite values */
}

void ltr_dep_constants(ltrDepConstants* out) { *out = K; }
