/* The closed loop in C: servos and yaw damping at every physics step, sensors, coloured noise,
 * each robot's learning rule, motor targets, recorded rows and status values.
 *
 * One control step: mj_step1 (kinematics and collisions of the present state), then per robot
 * the yaw damping, the sensors, the noise and the rule's step, then the servo forces and
 * mj_step2 (and its substeps), then physics_per_control - 1 more physics steps with fresh servo
 * forces. Nothing here allocates: every buffer belongs to the caller (loop.h). */
#include "loop.h"

#include <math.h>
#include <stddef.h>

#include "linalg.h"

enum { SERVOS = 3, RAYS = 6 };

int ltr_mujoco_version(void) { return mjVERSION_HEADER; }

void ltr_struct_sizes(long long* sizes) {
  const long long all[LTR_STRUCTS] = {
      sizeof(ltrPhysics), sizeof(ltrBody), sizeof(ltrLearning), sizeof(ltrRuleIO),
      sizeof(ltrRule),    sizeof(ltrNoise), sizeof(ltrRows),    sizeof(ltrStatus),
      sizeof(ltrLoop)};
  for (int i = 0; i < LTR_STRUCTS; i++) sizes[i] = all[i];
}

mjBatch* ltr_make_batch(const mjModel* m, int nsim, int nthread, char* error, int error_size) {
  mjBatchConfig config;
  mjb_defaultConfig(&config);
  config.nthread = nthread;
  config.persistent = 0; /* each run is its row of integration states, as a session keeps */
  return mjb_makeBatch(m, nsim, &config, error, error_size);
}

/* LpzRobots' slider PID since 2007: F = clip(KP (e + I + D), +-limit), I += dt KI e bounded,
 * D = KD de/dt bounded; the first step after a reset pushes nothing. */
static double pid_2007(const ltrPhysics* p, double* servo, double error) {
  double force = 0.0;
  if (servo[LTR_SERVO_STARTED] != 0.0) {
    const double per_second = 1.0 / p->physics_dt; /* as before: bit for bit */
    double rate = (error - servo[LTR_SERVO_LAST_ERROR]) * per_second;
    double integral = servo[LTR_SERVO_INTEGRAL] + p->physics_dt * p->servo_ki * error;
    servo[LTR_SERVO_INTEGRAL] = ltr_clip(integral, p->servo_integral_bound);
    double derivative = ltr_clip(p->servo_kd * rate, p->servo_derivative_bound);
    force = p->servo_kp * (error + servo[LTR_SERVO_INTEGRAL] + derivative);
    force = ltr_clip(force, p->servo_force_limit);
  }
  return force;
}

/* The slider servo of 2005-06: F = KP (e + I - KD v), unbounded, where I is no integral but
 * a low-pass of KI e (it moves servo_lowpass of the way there each step) and v is the
 * slider's velocity, so a target that jumps does not kick. */
static double pid_2005(const ltrPhysics* p, double* servo, double error, double velocity) {
  double* lowpass = &servo[LTR_SERVO_INTEGRAL];
  *lowpass += p->servo_lowpass * (p->servo_ki * error - *lowpass);
  return p->servo_kp * (error + *lowpass - p->servo_kd * velocity);
}

static void drive_servos(mjData* d, const ltrLoop* loop) {
  const ltrPhysics* p = &loop->physics;
  for (int r = 0; r < loop->robots; r++) {
    const ltrBody* body = &loop->bodies[r];
    for (int k = 0; k < SERVOS; k++) {
      double* servo = loop->servo + (r * SERVOS + k) * LTR_SERVO_STATE;
      double error = servo[LTR_SERVO_TARGET] - d->qpos[body->slider_qpos[k]];
      double force = p->servo_kind == LTR_SERVO_PID_2005
                         ? pid_2005(p, servo, error, d->qvel[body->slider_dof[k]])
                         : pid_2007(p, servo, error);
      servo[LTR_SERVO_LAST_ERROR] = error;
      servo[LTR_SERVO_STARTED] = 1.0;
      d->ctrl[body->ctrl_adr[k]] = force;
    }
  }
}

/* One physics step after mj_step1 and the servo forces: mj_step2, then the MuJoCo substeps
 * that make up physics_dt (SessionConfig.physics_substeps sets the model's timestep to
 * physics_dt / substeps) with the servo forces held, as LpzRobots' servo holds its force for
 * its 0.01 s step. One substep (the default) is mj_step2 alone, bit for bit as before. */
static void integrate(const mjModel* m, mjData* d, const ltrPhysics* p) {
  mj_step2(m, d);
  const int substeps = (int)lround(p->physics_dt / m->opt.timestep);
  for (int k = 1; k < substeps; k++) mj_step(m, d);
}

/* LpzRobots' damping of spin about the vertical: a torque -gain w_z while |w_z| exceeds the
 * threshold, held for the control step (through xfrc_applied). */
static void damp_yaw(mjData* d, const ltrPhysics* p, const ltrBody* body) {
  const double* xmat = d->xmat + 9 * body->body;
  const double* omega = d->qvel + body->qvel_adr + 3; /* body frame */
  double w_z = 0.0;
  for (int k = 0; k < 3; k++) w_z += xmat[6 + k] * omega[k];
  d->xfrc_applied[6 * body->body + 5] = fabs(w_z) > p->yaw_threshold ? -p->yaw_damping * w_z : 0.0;
}

void ltr_read_sensors(const mjModel* m, mjData* d, const ltrLoop* loop, int robot, double* out) {
  const ltrPhysics* p = &loop->physics;
  const int body = loop->bodies[robot].body;
  const double* xmat = d->xmat + 9 * body;
  int offset = 0;
  if (p->sensor_kind != LTR_SENSORS_IR) {
    /* row 2 of the rotation (z of the body's axes) or column 2 (the body's z axis) */
    const int first = p->axis_reading == LTR_AXIS_Z_AXIS ? 2 : 6;
    const int stride = p->axis_reading == LTR_AXIS_Z_AXIS ? 3 : 1;
    for (int k = 0; k < 3; k++) out[k] = xmat[first + stride * k];
    offset = 3;
  }
  if (p->sensor_kind == LTR_SENSORS_AXIS) return;
  /* one ray per axis end (x+, x-, y+, y-, z+, z-) from the centre, which lies inside the
   * shell (the sphere's own geoms are excluded, the masses' group is hidden) */
  double directions[3 * RAYS], distances[RAYS];
  for (int axis = 0; axis < 3; axis++) {
    for (int side = 0; side < 2; side++) {
      double sign = side == 0 ? 1.0 : -1.0;
      for (int row = 0; row < 3; row++) {
        directions[3 * (2 * axis + side) + row] = sign * xmat[3 * row + axis];
      }
    }
  }
  const double start = p->radius - p->ir_inset; /* where a ray starts, from the centre */
  ltr_cast_rays(m, d, d->xpos + 3 * body, directions, RAYS, p->ray_groups, body,
                start + p->ir_range, distances);
  for (int i = 0; i < RAYS; i++) {
    const int ray = p->ir_order[i];
    double value = 0.0;
    if (distances[ray] >= 0.0) {
      double s = 1.0 - fmax(distances[ray] - start, 0.0) / p->ir_range;
      if (s > 0.0) value = pow(s, p->ir_exponent);
    }
    out[offset + i] = value;
  }
}

/* Row `row`: time, centres, sensors, motors, |xi|, E, R = C A, the shell's body-frame
 * angular velocity, the masses' heights above the centre and the shell's contacts. */
static void record_row(const mjModel* model, const mjData* d, const ltrLoop* loop, int row,
                       long long global_step) {
  const int n_robots = loop->robots, n = loop->n, m = loop->m;
  const ltrLearning* l = &loop->learning;
  const ltrRows* rows = &loop->rows;
  rows->t[row] = (double)global_step * loop->physics.control_dt;
  for (int r = 0; r < n_robots; r++) {
    const int at = row * n_robots + r;
    for (int c = 0; c < 3; c++) rows->position[3 * at + c] = d->qpos[loop->bodies[r].qpos_adr + c];
    for (int i = 0; i < n; i++) rows->sensors[n * at + i] = l->x_prev[n * r + i];
    for (int k = 0; k < m; k++) rows->motors[m * at + k] = l->y_prev[m * r + k];
    double norm = 0.0;
    for (int i = 0; i < n; i++) norm += l->xi[n * r + i] * l->xi[n * r + i];
    rows->xi_norm[at] = sqrt(norm);
    rows->error[at] = l->error[r];
    const double* C = l->C + r * m * n;
    const double* A = l->A + r * n * m;
    for (int a = 0; a < m; a++) { /* R = C A: its eigenvalues tell the feedback strength */
      for (int b = 0; b < m; b++) {
        double total = 0.0;
        for (int j = 0; j < n; j++) total += C[a * n + j] * A[j * m + b];
        rows->response[(at * m + a) * m + b] = total;
      }
    }
    const ltrBody* body = &loop->bodies[r];
    /* a free joint's angular velocity is in the body's own frame */
    for (int c = 0; c < 3; c++) rows->body_rate[3 * at + c] = d->qvel[body->qvel_adr + 3 + c];
    /* mass k slides along body axis k through the centre: its world height above the
     * centre is the world z component of that axis (xmat's row 2) times its travel */
    const double* xmat = d->xmat + 9 * body->body;
    for (int k = 0; k < 3; k++) {
      rows->mass_height[3 * at + k] = xmat[6 + k] * d->qpos[body->slider_qpos[k]];
    }
    int touching = 0;
    for (int c = 0; c < d->ncon; c++) {
      const mjContact* contact = d->contact + c;
      if (model->geom_bodyid[contact->geom[0]] == body->body ||
          model->geom_bodyid[contact->geom[1]] == body->body) {
        touching++;
      }
    }
    rows->shell_contacts[at] = touching;
  }
}

void ltr_status(const mjData* d, const ltrBody* bodies, int robots, double radius,
                const double* xi, int n, ltrStatus* out) {
  for (int r = 0; r < robots; r++) {
    const double* v = d->qvel + bodies[r].qvel_adr; /* the free joint's linear velocity */
    out->speed[r] = sqrt(v[0] * v[0] + v[1] * v[1]) / (2.0 * radius);
    double norm = 0.0;
    for (int i = 0; i < n; i++) norm += xi[n * r + i] * xi[n * r + i];
    out->xi_norm[r] = sqrt(norm);
  }
}

/* Sensors, noise and one rule step for robot r; 0 when its state went non-finite.
 * innovation is the noise's std of fresh noise per step, sigma sqrt(1 - c^2). */
static int control_robot(const mjModel* m, mjData* d, ltrLoop* loop, int r, int step,
                         double innovation) {
  const int n = loop->n, mm = loop->m;
  const ltrPhysics* p = &loop->physics;
  ltrLearning* l = &loop->learning;
  double x[LTR_MAX_SENSORS], y[LTR_MAX_MOTORS];
  damp_yaw(d, p, &loop->bodies[r]); /* with no damping it sets no torque */
  ltr_read_sensors(m, d, loop, r, x);
  const double* white =
      loop->noise.white + ((size_t)step * loop->robots + r) * loop->noise.per_robot;
  double* coloured = loop->noise.state + n * r;
  const double c = p->noise_correlation;
  for (int i = 0; i < n; i++) {
    coloured[i] = c * coloured[i] + innovation * white[i];
    x[i] += coloured[i];
  }
  double* state = l->rule_state + (size_t)r * loop->rule_state_width;
  ltrRuleIO io = {
      .n = n, .m = mm,
      .C = l->C + r * mm * n, .H = l->H + r * mm, .A = l->A + r * n * mm, .B = l->B + r * n,
      .x_prev = l->x_prev + r * n, .y_prev = l->y_prev + r * mm, .has_prev = l->has_prev[r],
      .x = x, .draws = white + n, .state = state, .params = loop->rules[r].params,
      .y = y, .xi = l->xi + r * n, .error = l->error + r,
  };
  int status = loop->rules[r].step(&io);
  int finite = status == LTR_STEP_OK && ltr_all_finite(x, n) && ltr_all_finite(y, mm) &&
               ltr_all_finite(io.C, mm * n) && ltr_all_finite(io.H, mm) &&
               ltr_all_finite(io.A, n * mm) && ltr_all_finite(io.B, n) &&
               ltr_all_finite(state, loop->rule_state_width);
  if (!finite) { /* nothing non-finite reaches the actuators: the masses go to the centre */
    for (int k = 0; k < SERVOS; k++) {
      loop->servo[(r * SERVOS + k) * LTR_SERVO_STATE + LTR_SERVO_TARGET] = 0.0;
    }
    return 0;
  }
  for (int i = 0; i < n; i++) l->x_prev[r * n + i] = x[i];
  for (int k = 0; k < mm; k++) {
    l->y_prev[r * mm + k] = y[k];
    loop->servo[(r * SERVOS + k) * LTR_SERVO_STATE + LTR_SERVO_TARGET] = p->motor_sign * p->travel * y[k];
  }
  l->has_prev[r] = 1;
  return 1;
}

/* The bench's record of what physics alone must be given to move the same way. */
static void log_inputs(const mjModel* m, const mjData* d, ltrLoop* loop, long long physics_step) {
  if (loop->input_log == NULL || physics_step >= loop->input_log_rows) return;
  const int spec = mjSTATE_CTRL | mjSTATE_XFRC_APPLIED;
  mj_getState(m, d, loop->input_log + physics_step * mj_stateSize(m, spec), spec);
}

int ltr_run(const mjModel* m, mjData* d, ltrLoop* loop, int n_steps) {
  loop->steps_done = 0;
  loop->rows_recorded = 0;
  int any_diverged = 0;
  const double c = loop->physics.noise_correlation;
  const double innovation = loop->physics.noise_std * sqrt(1.0 - c * c);
  for (int step = 0; step < n_steps && !any_diverged; step++) {
    /* kinematics and collisions of the present state first: the sensors see the present,
     * and a run resumed from a saved integration state continues bit for bit */
    mj_step1(m, d);
    for (int r = 0; r < loop->robots; r++) {
      if (!control_robot(m, d, loop, r, step, innovation)) {
        loop->diverged[r] = 1;
        any_diverged = 1; /* finish this step for every robot, then return */
      }
    }
    const int per_control = loop->physics.physics_per_control;
    drive_servos(d, loop);
    log_inputs(m, d, loop, (long long)step * per_control);
    integrate(m, d, &loop->physics);
    for (int k = 1; k < per_control; k++) {
      mj_step1(m, d);
      drive_servos(d, loop);
      log_inputs(m, d, loop, (long long)step * per_control + k);
      integrate(m, d, &loop->physics);
    }
    loop->step_count++;
    loop->steps_done++;
    if (loop->step_count % loop->rows.record_every == 0 &&
        loop->rows_recorded < loop->rows.capacity) {
      record_row(m, d, loop, loop->rows_recorded, loop->step_count);
      loop->rows_recorded++;
    }
  }
  return loop->steps_done;
}

static void run_one(const mjModel* m, mjData* d, int sim, void* arg) {
  ltrLoop* const* loops = (ltrLoop* const*)arg;
  ltr_run(m, d, loops[sim], loops[sim]->steps_requested);
}

int ltr_run_batch(mjBatch* batch, ltrLoop* const* loops) {
  return mjb_apply(batch, NULL, 0, run_one, (void*)loops, 1);
}

void ltr_replay(const mjModel* m, mjData* d, ltrLoop* loop, const double* targets, int n_rows,
                int n_steps) {
  const int n_robots = loop->robots;
  for (int step = 0; step < n_steps; step++) {
    const double* row = targets + (size_t)(step < n_rows ? step : n_rows - 1) * n_robots * SERVOS;
    for (int r = 0; r < n_robots; r++) {
      for (int k = 0; k < SERVOS; k++) {
        loop->servo[(r * SERVOS + k) * LTR_SERVO_STATE + LTR_SERVO_TARGET] = row[r * SERVOS + k];
      }
    }
    for (int k = 0; k < loop->physics.physics_per_control; k++) {
      mj_step1(m, d);
      drive_servos(d, loop);
      integrate(m, d, &loop->physics);
    }
  }
}
