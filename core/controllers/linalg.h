/* Small dense arithmetic for the rules' C steps: solves, clips and checks that allocate
 * nothing. Matrices are row-major; every function says the shapes it takes. Internal to the
 * compiled loop (not read by cffi). */
#ifndef LETITROLL_LINALG_H_
#define LETITROLL_LINALG_H_

#include <math.h>

/* value bounded to +-bound (an infinite bound leaves it as it is; NaN stays NaN) */
static inline double ltr_clip(double value, double bound) {
  if (value > bound) return bound;
  if (value < -bound) return -bound;
  return value;
}

/* 1 when none of the size values is NaN or infinite */
static inline int ltr_all_finite(const double* values, int size) {
  for (int i = 0; i < size; i++) {
    if (!isfinite(values[i])) return 0;
  }
  return 1;
}

/* out (rows x rows) = M M^T + ridge I for M (rows x cols) */
static inline void ltr_gram_plus_ridge(const double* M, int rows, int cols, double ridge,
                                       double* out) {
  for (int i = 0; i < rows; i++) {
    for (int j = 0; j <= i; j++) {
      double total = 0.0;
      for (int k = 0; k < cols; k++) total += M[i * cols + k] * M[j * cols + k];
      out[i * rows + j] = total;
      out[j * rows + i] = total;
    }
    out[i * rows + i] += ridge;
  }
}

/* Solve Q out = b for symmetric positive definite Q (size x size), using factor (size x size)
 * as scratch; 0 when Q is not numerically positive definite. */
static inline int ltr_cholesky_solve(const double* Q, const double* b, int size, double* factor,
                                     double* out) {
  for (int j = 0; j < size; j++) {
    double total = Q[j * size + j];
    for (int k = 0; k < j; k++) total -= factor[j * size + k] * factor[j * size + k];
    if (!(total > 0.0)) return 0; /* also catches NaN */
    double diagonal = sqrt(total);
    factor[j * size + j] = diagonal;
    for (int i = j + 1; i < size; i++) {
      double sum = Q[i * size + j];
      for (int k = 0; k < j; k++) sum -= factor[i * size + k] * factor[j * size + k];
      factor[i * size + j] = sum / diagonal;
    }
  }
  for (int i = 0; i < size; i++) { /* forward: F w = b */
    double total = b[i];
    for (int k = 0; k < i; k++) total -= factor[i * size + k] * out[k];
    out[i] = total / factor[i * size + i];
  }
  for (int i = size - 1; i >= 0; i--) { /* backward: F^T out = w */
    double total = out[i];
    for (int k = i + 1; k < size; k++) total -= factor[k * size + i] * out[k];
    out[i] = total / factor[i * size + i];
  }
  return 1;
}

/* LU with partial pivoting of M (size x size) into lu and pivots (row indices); 0 when a
 * pivot is below tolerance times M's largest entry (singular for our purposes). */
static inline int ltr_lu_factor(const double* M, int size, double* lu, int* pivots,
                                double tolerance) {
  double scale = 0.0;
  for (int i = 0; i < size * size; i++) {
    lu[i] = M[i];
    if (fabs(M[i]) > scale) scale = fabs(M[i]);
  }
  if (!(scale > 0.0)) return 0; /* also catches NaN */
  for (int k = 0; k < size; k++) {
    double best = fabs(lu[k * size + k]);
    int best_row = k;
    for (int i = k + 1; i < size; i++) {
      if (fabs(lu[i * size + k]) > best) {
        best = fabs(lu[i * size + k]);
        best_row = i;
      }
    }
    if (!(best > tolerance * scale)) return 0;
    pivots[k] = best_row;
    if (best_row != k) {
      for (int j = 0; j < size; j++) {
        double swap = lu[k * size + j];
        lu[k * size + j] = lu[best_row * size + j];
        lu[best_row * size + j] = swap;
      }
    }
    for (int i = k + 1; i < size; i++) {
      lu[i * size + k] /= lu[k * size + k];
      for (int j = k + 1; j < size; j++) lu[i * size + j] -= lu[i * size + k] * lu[k * size + j];
    }
  }
  return 1;
}

/* Solve M out = b from ltr_lu_factor's factors. */
static inline void ltr_lu_solve(const double* lu, const int* pivots, int size, const double* b,
                                double* out) {
  for (int i = 0; i < size; i++) out[i] = b[i];
  for (int k = 0; k < size; k++) { /* the row swaps, in order */
    int p = pivots[k];
    if (p != k) {
      double swap = out[k];
      out[k] = out[p];
      out[p] = swap;
    }
  }
  for (int i = 0; i < size; i++) { /* L w = P b (unit diagonal) */
    for (int k = 0; k < i; k++) out[i] -= lu[i * size + k] * out[k];
  }
  for (int i = size - 1; i >= 0; i--) { /* U out = w */
    for (int k = i + 1; k < size; k++) out[i] -= lu[i * size + k] * out[k];
    out[i] /= lu[i * size + i];
  }
}

/* Solve M^T out = b from ltr_lu_factor's factors (M = P^T L U, so M^T = U^T L^T P). */
static inline void ltr_lu_solve_transposed(const double* lu, const int* pivots, int size,
                                           const double* b, double* out) {
  for (int i = 0; i < size; i++) out[i] = b[i];
  for (int i = 0; i < size; i++) { /* U^T w = b */
    for (int k = 0; k < i; k++) out[i] -= lu[k * size + i] * out[k];
    out[i] /= lu[i * size + i];
  }
  for (int i = size - 1; i >= 0; i--) { /* L^T u = w (unit diagonal) */
    for (int k = i + 1; k < size; k++) out[i] -= lu[k * size + i] * out[k];
  }
  for (int k = size - 1; k >= 0; k--) { /* out = P^T u: undo the swaps in reverse */
    int p = pivots[k];
    if (p != k) {
      double swap = out[k];
      out[k] = out[p];
      out[p] = swap;
    }
  }
}

#endif
