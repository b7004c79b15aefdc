/* The sine drive, one step: sine.py's ``step`` is the reference, followed operation for
 * operation. Nothing is learnt; C, H, A, B and the sensors are not touched. */
#include "sine.h"

#include <math.h>

static const double PI = 3.14159265358979323846;

int ltr_sine_step(ltrRuleIO* io) {
  const ltrSineParams* p = (const ltrSineParams*)io->params;
  const double drive[3] = {p->drive_x, p->drive_y, p->drive_z};
  double phase = io->state[0];
  for (int i = 0; i < io->m; i++) {
    const double offset = (double)i * p->phase_shift * (PI / 2.0);
    io->y[i] = drive[i % 3] != 0.0 ? p->amplitude * sin(phase + offset) : 0.0;
  }
  phase += 2.0 * PI / p->period_steps;
  if (phase > 2.0 * PI) phase -= 2.0 * PI;
  io->state[0] = phase;
  return LTR_STEP_OK;
}
