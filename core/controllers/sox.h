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

#endif
