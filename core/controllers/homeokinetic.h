/* The paper's homeokinetic rule as the closed loop runs it (homeokinetic.py has the numpy
 * reference and DESIGN.md the equations). Read by cffi: plain declarations only. */
#ifndef LETITROLL_HOMEOKINETIC_H_
#define LETITROLL_HOMEOKINETIC_H_

#include "loop.h"

typedef struct {            /* HomeokineticConfig as the step reads it */
  double eps_c;
  double eps_a;
  double regularization;
  double update_clip;       /* infinite when the config has none */
  double model_update_clip; /* likewise */
} ltrHomeokineticParams;

/* Learn from the last step (when there is one), then y = tanh(C x + H). */
int ltr_homeokinetic_step(ltrRuleIO* io);

#endif
