/* InvertMotorNStep, one step in place: invertmotornstep.py's module docstring gives the
 * steps 1 to 3 and the letters a to f used below, its numpy ``step`` is the specification.
 * Everything beyond C, H, A, B lives in the robot's state row, laid out by ``row_layout``
 * in invertmotornstep_reference.py (mirrored by ``Layout`` here; the tests compare whole rows). */
#include "invertmotornstep.h"

#include <math.h>

#include "linalg.h"

/* Constants the source hard-codes (the same names, upper case, in invertmotornstep.py). */
static const double Z_CLIP = 3.0;             /* |z| bound inside g' and g''/g' */
static const double SHIFT_CLIP = 1.0;         /* |shift| bound inside g' and g''/g' */
static const double SHIFT_LIMIT = 1.0;        /* bound on shift = tanh(eta) + v and on v */
static const double R_REGULARIZATION = 0.001; /* lambda in chi = (R R^T + lambda I)^-1 zeta */
static const double EPS_C_MAX = 5.0;
static const double EPS_A_MAX = 2.0;
static const double ADAPT_C_DOWN = 10.0;
static const double ADAPT_A_DOWN = 5.0;
static const double ADAPT_A_LOW = 1.0 / 2500.0;
static const double ADAPT_A_HIGH = 1.0 / 250.0;
static const double ADAPT_H_WEIGHT = 0.05;
static const double XI_AVG_RATE = 0.001;
static const double XI_GUARD_FACTOR = 5.0;
static const double ROOT_E_SCALE = 0.1;
static const double LOGA_E_SCALE = 0.01;
static const double ERROR_OFFSET = 1e-6;
static const double RELATIVE_E_OFFSET = 0.1;

/* Where each part of the state row starts: scalars first, then v and the ring buffers. */
enum {
  ROW_T = 0,
  ROW_XI_NORM_AVG = 1,
  ROW_EPS_C = 2,
  ROW_EPS_A = 3,
  ROW_REINFORCE_FACTOR = 4,
  ROW_XI_NORM = 5,
  ROW_PAIN = 6,
  ROW_V = 7
};

typedef struct {
  int x_buf;   /* (bs, n) */
  int y_buf;   /* (bs, m) */
  int eta_buf; /* (bs, m) */
} Layout;

static Layout layout(int n, int m, int buffersize) {
  Layout o;
  o.x_buf = ROW_V + m;
  o.y_buf = o.x_buf + buffersize * n;
  o.eta_buf = o.y_buf + buffersize * m;
  return o;
}

/* dU/dE turning a squared-error gradient into the log or root one; root wins over log. */
static double error_factor(double e2, int loga, int root) {
  if (root) return ROOT_E_SCALE / sqrt(e2 + ERROR_OFFSET);
  if (loga) return LOGA_E_SCALE / (e2 + ERROR_OFFSET);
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
  const long long t = (long long)row[ROW_T];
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
  row[ROW_T] = (double)(t + 1);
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
  double* v = row + ROW_V;

  /* a. Model error of the last output. */
  double xi_norm = 0.0;
  for (int i = 0; i < n; i++) {
    double prediction = B[i];
    for (int k = 0; k < m; k++) prediction += A[i * m + k] * y_prev[k];
    xi[i] = x[i] - prediction;
    xi_norm += xi[i] * xi[i];
  }
  row[ROW_XI_NORM] = xi_norm;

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
    if (p->relative_e != 0.0) value = value / (fabs(y[k]) + RELATIVE_E_OFFSET);
    row[o.eta_buf + prev * m + k] = value;
  }

  /* c. Controller updates summed over the past steps; R = C A and M = R R^T + lambda I are
   * the same for every summand (C, H, A change only after the sum). */
  double eps_c = row[ROW_EPS_C];
  for (int a = 0; a < m; a++) {
    for (int b = 0; b < m; b++) {
      double total = 0.0;
      for (int j = 0; j < n; j++) total += C[a * n + j] * A[j * m + b];
      R[a * m + b] = total;
    }
  }
  ltr_gram_plus_ridge(R, m, m, R_REGULARIZATION, M);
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
      double shift = ltr_clip(tanh(eta_past[k]) + v[k], SHIFT_LIMIT);
      double g = tanh(ltr_clip(z, Z_CLIP) + ltr_clip(shift, SHIFT_CLIP));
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
      v[k] = ltr_clip(total, SHIFT_LIMIT);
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
  double scale = error_factor(E, (loga_e & 1) != 0, (root_e & 1) != 0) * row[ROW_REINFORCE_FACTOR];
  row[ROW_REINFORCE_FACTOR] = 1.0;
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
    double size = size_c / (m * n) + size_h / m * ADAPT_H_WEIGHT;
    if (size - norm_c / (m * n) * p->nom_update > 0) {
      eps_c = eps_c * (1.0 - ADAPT_C_DOWN * adapt_rate);
    } else {
      eps_c = eps_c * (1.0 + adapt_rate);
    }
    row[ROW_EPS_C] = fmin(EPS_C_MAX, eps_c);
  }

  /* e. Apply the clipped controller updates. */
  for (int k = 0; k < m; k++) {
    for (int j = 0; j < n; j++) C[k * n + j] += ltr_clip(dC[k * n + j], p->clip_c);
    H[k] += ltr_clip(dH[k], p->clip_h);
  }

  /* f. The model, unless the error is far above its running mean. */
  const double avg = (1.0 - XI_AVG_RATE) * row[ROW_XI_NORM_AVG] + XI_AVG_RATE * xi_norm;
  row[ROW_XI_NORM_AVG] = avg;
  if (xi_norm > XI_GUARD_FACTOR * avg) {
    row[ROW_PAIN] = 1.0;
  } else {
    row[ROW_PAIN] = 0.0;
    double eps_a = row[ROW_EPS_A];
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
      if (size_a < norm_a * ADAPT_A_LOW) {
        eps_a = eps_a * (1.0 + adapt_rate);
      } else if (size_a > norm_a * ADAPT_A_HIGH) {
        eps_a = eps_a * (1.0 - ADAPT_A_DOWN * adapt_rate);
      }
      row[ROW_EPS_A] = fmin(EPS_A_MAX, eps_a);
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
