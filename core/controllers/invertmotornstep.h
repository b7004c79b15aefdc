/* InvertMotorNStep, the authors' LpzRobots controller, as the closed loop runs it
 * (invertmotornstep.py has the numpy reference, the state row's layout and the equations).
 * Read by cffi: plain declarations only. */
#ifndef LETITROLL_INVERTMOTORNSTEP_H_
#define LETITROLL_INVERTMOTORNSTEP_H_

#include "loop.h"

/* Where each part of the state row starts: the scalars (invertmotornstep_reference.py's
 * SCALARS, in order; checked at import), then v and the ring buffers. */
enum {
  LTR_IMN_ROW_T = 0,
  LTR_IMN_ROW_XI_NORM_AVG = 1,
  LTR_IMN_ROW_EPS_C = 2,
  LTR_IMN_ROW_EPS_A = 3,
  LTR_IMN_ROW_REINFORCE_FACTOR = 4,
  LTR_IMN_ROW_XI_NORM = 5,
  LTR_IMN_ROW_PAIN = 6,
  LTR_IMN_ROW_V = 7
};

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

/* The constants the step uses, the same as invertmotornstep_maths.py's upper-case ones; closed_loop.py
 * checks the two at import. */
typedef struct {
  double z_clip; /* |z| bound inside g' and g''/g' */
  double shift_clip; /* |shift| bound inside g' and g''/g' */
  double shift_limit; /* bound on shift = tanh(eta) + v and on v */
  double r_regularization; /* lambda in chi = (R R^T + lambda I)^-1 zeta */
  double eps_c_max;
  double eps_a_max;
  double adapt_c_down;
  double adapt_a_down;
  double adapt_a_low;
  double adapt_a_high;
  double adapt_h_weight;
  double xi_avg_rate;
  double xi_guard_factor;
  double root_e_scale;
  double loga_e_scale;
  double error_offset;
  double relative_e_offset;
} ltrInvertMotorNStepConstants;
void ltr_invertmotornstep_constants(ltrInvertMotorNStepConstants* out);

#endif
