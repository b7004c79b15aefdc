/* InvertMotorNStep, one step in place: invertmotornstep.py's module docstring gives the
 * steps 1 to 3 and the letters a to f used below, its numpy ``step`` is the specification.
 * Everything beyond C, H, A, B lives in the robot's state row, laid out by ``row_layout``
 * in invertmotornstep_reference.py (mirrored by ``Layout`` here; the tests compare whole rows). */
#include "invertmotornstep.h"

#include <math.h>

#include "linalg.h"

/* Constants the source hard-codes (in invertmotornstep.h; invertmotornstep_maths.py has the same). */
static const ltrInvertMotorNStepConstants K = {
    .z_clip = 3.0,
    .shift_clip = 1.0,
    .shift_limit = 1.0,
    .r_regularization = 0.001,
    .eps_c_max = 5.0,
    .eps_a_max = 2.0,
    .adapt_c_down = 10.0,
    .adapt_a_down = 5.0,
    .adapt_a_low = 1.0 / 2500.0,
    .adapt_a_high = 1.0 / 250.0,
    .adapt_h_weight = 0.05,
    .xi_avg_rate = 0.001,
    .xi_guard_factor = 5.0,
    .root_e_scale = 0.1,
    .loga_e_scale = 0.01,
    .error_offset = 1e-6,
    .relative_e_offset = 0.1,
};

typedef struct {
  int x_buf;   /* (bs, n) */
  int y_buf;   /* (bs, m) */
  int eta_buf; /* (bs, m) */
} Layout;

static Layout layout(int n, int m, int buffersize) {
  Layout o;
  o.x_buf = LTR_IMN_ROW_V + m;
  o.y_buf = o.x_buf + buffersize * n;
  o.eta_buf = o.y_buf + buffersize * m;
  return o;
}

/* dU/dE turning a squared-error gradient into the log or root one; root wins over log. */
static double error_factor(double e2, int loga, int root) {
  if (root) return K.root_e_scale / sqrt(e2 + K.error_offset);
  if (loga) return K.loga_e_scale / (e2 + K.error_offset);
  return 1.0;
}

int ltr_invertmotornstep_step(ltrRuleIO* io) {
  const ltrInvertMotorNStepParams* p = (const ltrInvertMotorNStepParams*)io->params;
  const int n = io->n, m = io->m;
  const int bs = (int)p->buffersize;
  const double* x = io->x;
  double *C = io->C, *H = io->H, *A = io->A, *B = io->B;
  double *row = io->state, *y = io->y, *xi = io->xi;
  const Layout o = layout(n, m, bs);
  const long long t = (long long)row[LTR_IMN_ROW_T];
  const int now = (int)(t % bs);

  /* 1. Output with the C, H of the last step, then buffer x and y. */
  int finite = 1;
  for (int j = 0; j < n; j++) row[o.x_buf + now * n + j] = x[j];
  for (int k = 0; k < m; k++) {
    double z = H[k];
    for (int j = 0; j < n; j++) z += C[k * n + j] * x[j];
    y[k] = tanh(z);
    row[o.y_buf + now * m + k] = y[k];
    finite = finite && isfinite(y[k]);
  }
  row[LTR_IMN_ROW_T] = (double)(t + 1);
  if (t <= bs) { /* the buffers are not full yet: no learning */
    for (int i = 0; i < n; i++) xi[i] = 0.0;
    *io->error = 0.0;
    return finite ? LTR_STEP_OK : LTR_STEP_DIVERGED;
  }

  const int prev = (int)((t - 1) % bs);
  const double* y_prev = row + o.y_buf + prev * m;
  /* scratch on the stack, zeroed so the compiler can see nothing is read unset */
  double dC[LTR_MAX_MOTORS * LTR_MAX_SENSORS] = {0};
  double R[LTR_MAX_MOTORS * LTR_MAX_MOTORS] = {0}, M[LTR_MAX_MOTORS * LTR_MAX_MOTORS] = {0};
  double factor[LTR_MAX_MOTORS * LTR_MAX_MOTORS] = {0};
  double eta[LTR_MAX_MOTORS] = {0}, rhs[LTR_MAX_MOTORS] = {0}, dH[LTR_MAX_MOTORS] = {0};
  double zeta[LTR_MAX_MOTORS] = {0}, chi[LTR_MAX_MOTORS] = {0}, g2[LTR_MAX_MOTORS] = {0};
  double Av[LTR_MAX_SENSORS] = {0};
  double* v = row + LTR_IMN_ROW_V;

  /* a. Model error of the last output. */
  double xi_norm = 0.0;
  for (int i = 0; i < n; i++) {
    double prediction = B[i];
    for (int k = 0; k < m; k++) prediction += A[i * m + k] * y_prev[k];
    xi[i] = x[i] - prediction;
    xi_norm += xi[i] * xi[i];
  }
  row[LTR_IMN_ROW_XI_NORM] = xi_norm;

  /* b. eta = clip((A^T A)^-1 A^T xi), optionally relative, into slot t - 1. */
  for (int a = 0; a < m; a++) {
    for (int b = 0; b <= a; b++) {
      double total = 0.0;
      for (int i = 0; i < n; i++) total += A[i * m + a] * A[i * m + b];
      M[a * m + b] = total;
      M[b * m + a] = total;
    }
    double total = 0.0;
    for (int i = 0; i < n; i++) total += A[i * m + a] * xi[i];
    rhs[a] = total;
  }
  if (!ltr_cholesky_solve(M, rhs, m, factor, eta)) {
    *io->error = NAN;
    return LTR_STEP_DIVERGED;
  }
  for (int k = 0; k < m; k++) {
    double value = ltr_clip(eta[k], p->eta_clip);
    if (p->relative_e != 0.0) value = value / (fabs(y[k]) + K.relative_e_offset);
    row[o.eta_buf + prev * m + k] = value;
  }

  /* c. Controller updates summed over the past steps; R = C A and M = R R^T + lambda I are
   * the same for every summand (C, H, A change only after the sum). */
  double eps_c = row[LTR_IMN_ROW_EPS_C];
  for (int a = 0; a < m; a++) {
    for (int b = 0; b < m; b++) {
      double total = 0.0;
      for (int j = 0; j < n; j++) total += C[a * n + j] * A[j * m + b];
      R[a * m + b] = total;
    }
  }
  ltr_gram_plus_ridge(R, m, m, K.r_regularization, M);
  for (int k = 0; k < m; k++) {
    v[k] = 0.0;
    dH[k] = 0.0;
    for (int j = 0; j < n; j++) dC[k * n + j] = 0.0;
  }
  const int steps = (int)p->steps;
  for (int s = 1; s <= steps; s++) {
    const int past = (int)((t - s) % bs);
    const double* x_past = row + o.x_buf + past * n;
    const double* eta_past = row + o.eta_buf + past * m;
    for (int k = 0; k < m; k++) {
      double z = H[k];
      for (int j = 0; j < n; j++) z += C[k * n + j] * x_past[j];
      double shift = ltr_clip(tanh(eta_past[k]) + v[k], K.shift_limit);
      double g = tanh(ltr_clip(z, K.z_clip) + ltr_clip(shift, K.shift_clip));
      zeta[k] = shift / (1.0 - g * g);
      g2[k] = -2.0 * g;
    }
    if (!ltr_cholesky_solve(M, zeta, m, factor, chi)) {
      *io->error = NAN;
      return LTR_STEP_DIVERGED;
    }
    for (int k = 0; k < m; k++) {
      double total = 0.0;
      for (int a = 0; a < m; a++) total += R[a * m + k] * chi[a];
      v[k] = ltr_clip(total, K.shift_limit);
    }
    for (int i = 0; i < n; i++) {
      double total = 0.0;
      for (int k = 0; k < m; k++) total += A[i * m + k] * v[k];
      Av[i] = total;
    }
    for (int k = 0; k < m; k++) {
      double rho = -(g2[k] * chi[k] * zeta[k]);
      for (int j = 0; j < n; j++) dC[k * n + j] += eps_c * (chi[k] * Av[j] - rho * x_past[j]);
      dH[k] += eps_c * -rho;
    }
  }
  double E = 0.0;
  for (int k = 0; k < m; k++) E += v[k] * v[k];
  const int root_e = (int)p->root_e, loga_e = (int)p->loga_e;
  double scale = error_factor(E, (loga_e & 1) != 0, (root_e & 1) != 0) * row[LTR_IMN_ROW_REINFORCE_FACTOR];
  row[LTR_IMN_ROW_REINFORCE_FACTOR] = 1.0;
  double size_c = 0.0, size_h = 0.0, norm_c = 0.0;
  for (int k = 0; k < m; k++) {
    for (int j = 0; j < n; j++) {
      dC[k * n + j] *= scale;
      size_c += fabs(dC[k * n + j]);
      norm_c += fabs(C[k * n + j]);
    }
    dH[k] *= scale;
    size_h += fabs(dH[k]);
  }

  /* d. eps_c adaptation (the new rate acts from the next step on). */
  const double adapt_rate = p->adapt_rate;
  if (adapt_rate > 0) {
    double size = size_c / (m * n) + size_h / m * K.adapt_h_weight;
    if (size - norm_c / (m * n) * p->nom_update > 0) {
      eps_c = eps_c * (1.0 - K.adapt_c_down * adapt_rate);
    } else {
      eps_c = eps_c * (1.0 + adapt_rate);
    }
    row[LTR_IMN_ROW_EPS_C] = fmin(K.eps_c_max, eps_c);
  }

  /* e. Apply the clipped controller updates. */
  for (int k = 0; k < m; k++) {
    for (int j = 0; j < n; j++) C[k * n + j] += ltr_clip(dC[k * n + j], p->clip_c);
    H[k] += ltr_clip(dH[k], p->clip_h);
  }

  /* f. The model, unless the error is far above its running mean. */
  const double avg = (1.0 - K.xi_avg_rate) * row[LTR_IMN_ROW_XI_NORM_AVG] + K.xi_avg_rate * xi_norm;
  row[LTR_IMN_ROW_XI_NORM_AVG] = avg;
  if (xi_norm > K.xi_guard_factor * avg) {
    row[LTR_IMN_ROW_PAIN] = 1.0;
  } else {
    row[LTR_IMN_ROW_PAIN] = 0.0;
    double eps_a = row[LTR_IMN_ROW_EPS_A];
    const double model_scale = error_factor(xi_norm, (loga_e & 2) != 0, (root_e & 2) != 0);
    const double rate_a = eps_a * model_scale;
    const double rate_b = eps_a * p->factor_b * model_scale;
    if (adapt_rate != 0) {
      double size_a = 0.0, norm_a = 0.0;
      for (int i = 0; i < n; i++) {
        for (int k = 0; k < m; k++) {
          size_a += fabs(rate_a * (xi[i] * y_prev[k]));
          norm_a += fabs(A[i * m + k]);
        }
      }
      size_a /= n * m;
      norm_a /= n * m;
      if (size_a < norm_a * K.adapt_a_low) {
        eps_a = eps_a * (1.0 + adapt_rate);
      } else if (size_a > norm_a * K.adapt_a_high) {
        eps_a = eps_a * (1.0 - K.adapt_a_down * adapt_rate);
      }
      row[LTR_IMN_ROW_EPS_A] = fmin(K.eps_a_max, eps_a);
    }
    for (int i = 0; i < n; i++) {
      for (int k = 0; k < m; k++) {
        A[i * m + k] += ltr_clip(rate_a * (xi[i] * y_prev[k]), p->clip_a);
      }
      double update_b = rate_b * xi[i];
      if (p->noise_b > 0) { /* uniform on [-1, 1) from a standard normal draw */
        update_b += p->noise_b * erf(io->draws[i] / sqrt(2.0));
      }
      B[i] += ltr_clip(update_b, p->clip_b);
    }
  }

  *io->error = E;
  finite = finite && isfinite(E) && ltr_all_finite(C, m * n) && ltr_all_finite(H, m);
  finite = finite && ltr_all_finite(A, n * m) && ltr_all_finite(B, n);
  return finite ? LTR_STEP_OK : LTR_STEP_DIVERGED;
}

void ltr_invertmotornstep_constants(ltrInvertMotorNStepConstants* out) { *out = K; }
