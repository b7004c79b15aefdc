/* A scripted open-loop drive, a sine per motor (sine.py has the numpy reference and the
 * equations). Read by cffi: plain declarations only. */
#ifndef LETITROLL_SINE_H_
#define LETITROLL_SINE_H_

#include "loop.h"

typedef struct {       /* SineConfig as the step reads it */
  double amplitude;    /* a, the same for every driven motor */
  double period_steps; /* control steps per period */
  double phase_shift;  /* motor i lags by i * phase_shift * pi / 2 */
  double drive_x;      /* 1: drive the x mass, 0: leave it at rest */
  double drive_y;
  double drive_z;
} ltrSineParams;

/* y_i = amplitude * sin(phase + i * phase_shift * pi / 2) for the driven motors, then the
 * phase (the state row's one value) advances by 2 pi / period_steps. xi and E untouched. */
int ltr_sine_step(ltrRuleIO* io);

#endif
