/* DEP, differential extrinsic plasticity, as the closed loop runs it (dep.py has the numpy
 * reference and the equations). Read by cffi: plain declarations only. */
#ifndef LETITROLL_DEP_H_
#define LETITROLL_DEP_H_

#include "loop.h"

/* The rule-state row (dep.py's state_size and unpack): C_u (m x n), then the history of
 * LTR_DEP_HISTORY readings (n each), newest first. */
enum { LTR_DEP_MAX_TIME_DISTANCE = 10, LTR_DEP_HISTORY = 12 };

typedef struct {     /* DepConfig as the step reads it (c_init is used only at the start) */
  double kappa;      /* each motor's row of C_u A is normalised to 0.3 kappa */
  double urate;      /* update rate of the low-passed C_u */
  int time_distance; /* steps between the velocities in the product, 0..10 */
  double eps_h;      /* rate of the bias's push against y */
} ltrDepParams;

/* Shift the history, low-pass C_u, normalise it into C, update H, then y = tanh(C x + H);
 * writes chi to xi and E = chi^T chi to error. */
int ltr_dep_step(ltrRuleIO* io);

/* The constants the step uses, the same as dep.py's upper-case ones; closed_loop.py
 * checks the two at import. */
typedef struct {
  double norm_prefactor; /* kappa's factor in the row normalisation */
  double norm_regularization; /* keeps a zero row's normalisation finite */
  double bias_clip; /* bound on each element of a bias step */
  double bias_decay; /* the bias's slow decay per step */
} ltrDepConstants;
void ltr_dep_constants(ltrDepConstants* out);

#endif
