/* Sox (Der and Martius 2012) as the closed loop runs it: sox.py has the numpy reference and
 * the equations. Read by cffi: plain declarations only. */
#ifndef LETITROLL_SOX_H_
#define LETITROLL_SOX_H_

#include "loop.h"

typedef struct {         /* SoxConfig as the step reads it (s_init only matters at the start) */
  double eps_c;          /* controller learning rate */
  double eps_a;          /* model learning rate */
  double sense;          /* weight of the anti-Hebbian term */
  double damping;        /* forgetting of the model, pull of A and C back to their start */
  double c_init;         /* C's start is c_init I: where the damping pulls it */
  double extended_model; /* 1: learn the sensor branch S; 0: S stays as it is */
  double logarithmic;    /* 1: descend log E instead of E */
} ltrSoxParams;

/* y = tanh(C x + H) with the last step's C, H; then learn from the last step (when there is
 * one). The rule state row holds S (n x n, row-major). */
int ltr_sox_step(ltrRuleIO* io);

/* The constants the step uses, the same as sox.py's upper-case ones; closed_loop.py
 * checks the two at import. */
typedef struct {
  double clip_controller; /* per-element bound on each C, H update */
  double clip_model; /* per-element bound on each A, S, B update */
  double log_error_scale; /* log error: factor SCALE / (E + OFFSET) */
  double log_error_offset;
  double s_damping_factor; /* S forgets ten times as fast as B */
} ltrSoxConstants;
void ltr_sox_constants(ltrSoxConstants* out);

#endif
