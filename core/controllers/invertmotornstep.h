/* InvertMotorNStep, the authors' LpzRobots controller, as the closed loop runs it
 * (invertmotornstep.py has the numpy reference, the state row's layout and the equations).
 * Read by cffi: plain declarations only. */
#ifndef LETITROLL_INVERTMOTORNSTEP_H_
#define LETITROLL_INVERTMOTORNSTEP_H_

#include "loop.h"

typedef struct {     /* InvertMotorNStepConfig as the step reads it (ints and bools as numbers) */
  double steps;      /* past steps whose controller updates are summed */
  double factor_b;   /* extra factor on the model bias's rate */
  double adapt_rate; /* rate of the learning-rate adaptation (0: off) */
  double nom_update; /* nominal controller update relative to mean|C| */
  double root_e;     /* root error: bit 1 controller, bit 2 model; overrides loga_e */
  double loga_e;     /* log error: bit 1 controller, bit 2 model */
  double relative_e; /* nonzero: eta divided by |y| + 0.1 */
  double noise_b;    /* amplitude of the uniform noise on each model-bias update */
  double buffersize; /* ring-buffer length; learning starts after buffersize + 1 steps */
  double clip_c;     /* per-element bounds on each update of C, H, A, B */
  double clip_h;
  double clip_a;
  double clip_b;
  double eta_clip;   /* bound on the motor-space error eta */
} ltrInvertMotorNStepParams; /* eps_c, eps_a run in the state row; c_init only starts C */

/* Output y = tanh(C x + H) with the last step's C, H, then (once the buffers are full) learn
 * the controller and the model; io->draws holds n standard normal draws for the bias noise. */
int ltr_invertmotornstep_step(ltrRuleIO* io);

#endif
