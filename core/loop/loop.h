/* The closed loop's data: one plain struct per concern, every buffer owned by the caller.
 *
 * This header is read twice: by the C compiler, and at build time by core/loop/ffi_builder.py,
 * which hands the declarations (lines starting with '#' removed) to cffi, so Python fills these
 * structs by field name. Keep it plain C declarations: no macros in declarations, no includes
 * below.
 */
#ifndef LETITROLL_LOOP_H_
#define LETITROLL_LOOP_H_

#include <mujoco/mujoco.h>
#include <mujoco/mjbatch.h>

/* The largest sizes a step meets, for scratch on the stack (axis+ir: 9 sensors); config.py's
 * MAX_SENSORS and N_MOTORS, checked at import. */
enum { LTR_MAX_SENSORS = 9, LTR_MAX_MOTORS = 3 };

/* What a step of a rule returns. */
enum { LTR_STEP_OK = 0, LTR_STEP_DIVERGED = 1 };

/* The sensor kinds (SensorConfig.kind): LTR_SENSORS_ and the kind's name in upper case, '+'
 * as '_'; closed_loop.py checks at import that these are config.py's SENSOR_KINDS. */
enum { LTR_SENSORS_AXIS = 0, LTR_SENSORS_IR = 1, LTR_SENSORS_AXIS_IR = 2 };

/* What the axis values read (SensorConfig.axis_reading): row 2 of the shell's rotation, the
 * world z of its three axes (LpzRobots' ZProjection), or column 2, its z axis in world
 * coordinates (OnlyZAxis; the 2006 sphere's code). */
enum { LTR_AXIS_Z_PROJECTION = 0, LTR_AXIS_Z_AXIS = 1 };

/* The servo's form (RobotConfig.servo_kind): LpzRobots' PID of 2007 on (OneAxisServo), or
 * the 2005-06 slider servo (SliderServo with PID::stepWithD). */
enum { LTR_SERVO_PID_2007 = 0, LTR_SERVO_PID_2005 = 1 };

/* One servo's state, the last axis of the (R, 3, LTR_SERVO_STATE) servo array. */
enum {
  LTR_SERVO_TARGET = 0,
  LTR_SERVO_INTEGRAL = 1,
  LTR_SERVO_LAST_ERROR = 2,
  LTR_SERVO_STARTED = 3,
  LTR_SERVO_STATE = 4
};

typedef struct {           /* the physical and sensing constants of a run, from its configs */
  double radius;           /* of the shell (length) */
  double travel;           /* mass position at motor value +-1 (length) */
  double motor_sign;       /* +1: motor +1 puts the mass at +travel on its axis; -1: at -travel */
  double control_dt;       /* seconds per control step */
  double physics_dt;       /* seconds per physics step */
  int physics_per_control; /* physics steps per control step */
  double yaw_damping;      /* torque per rad/s against spin about the vertical */
  double yaw_threshold;    /* rad/s below which the yaw damping rests */
  double servo_kp;         /* PID gains of one slider servo (KP already times the mass) */
  double servo_kd;
  double servo_ki;
  double servo_force_limit;  /* LTR_SERVO_PID_2007 only: the 2005 servo has none */
  double servo_integral_bound;   /* LTR_SERVO_PID_2007: |I| bound (length; servo.py's) */
  double servo_derivative_bound; /* LTR_SERVO_PID_2007: |D| bound (length; servo.py's) */
  int servo_kind;           /* LTR_SERVO_PID_* */
  double servo_lowpass;     /* LTR_SERVO_PID_2005: share per step the I term moves to KI e */
  int sensor_kind;          /* LTR_SENSORS_* */
  int axis_reading;         /* LTR_AXIS_* */
  double ir_range;          /* reach of a ray beyond its start (length) */
  double ir_exponent;       /* value s ** exponent */
  double ir_inset;          /* rays start this far inside the shell */
  unsigned char ray_groups[6]; /* geom groups the rays see (not the masses' group) */
  int ir_order[6];          /* IR value i is ray ir_order[i] of x+, x-, y+, y-, z+, z- */
  double noise_std;         /* stationary std of the coloured sensor noise */
  double noise_correlation; /* its lag-one correlation */
} ltrPhysics;

typedef struct {           /* where one robot lives in the compiled model */
  int body;                /* the shell body */
  int qpos_adr;            /* first qpos index of its free joint */
  int qvel_adr;            /* first qvel index of its free joint */
  int ctrl_adr[3];         /* actuator of each servo */
  int slider_qpos[3];      /* qpos index of each mass's slider */
  int slider_dof[3];       /* qvel index of each mass's slider */
} ltrBody;

typedef struct {           /* every robot's learning state, stacked (ControllerArrays) */
  double* C;               /* (R, m, n) controller */
  double* H;               /* (R, m) controller bias */
  double* A;               /* (R, n, m) world model */
  double* B;               /* (R, n) world model bias */
  double* x_prev;          /* (R, n) sensor values of the last step */
  double* y_prev;          /* (R, m) motor values of the last step */
  unsigned char* has_prev; /* (R) 1 once a step was taken since (re)starting */
  double* xi;              /* (R, n) last model error */
  double* error;           /* (R) last value of the rule's error */
  long long* reinitialisations; /* (R) counted by the session, not by the loop */
  double* rule_state;      /* (R, rule_state_width) what each rule keeps beyond these */
} ltrLearning;

typedef struct {           /* what one rule's step reads and writes for one robot */
  int n;                   /* sensors */
  int m;                   /* motors */
  double* C;               /* (m, n) */
  double* H;               /* (m) */
  double* A;               /* (n, m) */
  double* B;               /* (n) */
  const double* x_prev;    /* (n) last step's sensor values (valid when has_prev) */
  const double* y_prev;    /* (m) last step's motor values (valid when has_prev) */
  int has_prev;
  const double* x;         /* (n) this step's sensor values, noise included */
  const double* draws;     /* this step's standard normal draws beyond the sensor noise */
  double* state;           /* the rule's own state row */
  const void* params;      /* the rule's parameter struct */
  double* y;               /* out (m): this step's motor values */
  double* xi;              /* out (n): the model error (left as it was when none) */
  double* error;           /* out: the rule's error (left as it was when none) */
} ltrRuleIO;

/* One step of a rule: learn from the last step, write this step's motor values. */
typedef int (*ltrRuleStep)(ltrRuleIO* io);

typedef struct {           /* the rule one robot runs */
  ltrRuleStep step;
  const void* params;      /* its parameter struct (the rule's own type) */
} ltrRule;

typedef struct {           /* the sensor noise: pre-drawn white noise and the AR(1) state */
  const double* white;     /* (steps, R, per_robot) standard normal draws for this call */
  int per_robot;           /* n plus the hungriest rule's draws */
  double* state;           /* (R, n) the coloured noise now */
} ltrNoise;

typedef struct {           /* room for recorded rows (Trajectory), and how often to record */
  int record_every;        /* a row every this many control steps (global count) */
  int capacity;            /* rows there is room for */
  double* t;               /* (rows) */
  double* position;        /* (rows, R, 3) sphere centres */
  double* sensors;         /* (rows, R, n) */
  double* motors;          /* (rows, R, m) */
  double* xi_norm;         /* (rows, R) */
  double* error;           /* (rows, R) */
  double* response;        /* (rows, R, m, m) the response matrix C A */
  double* body_rate;       /* (rows, R, 3) the shell's angular velocity in its own frame */
  double* mass_height;     /* (rows, R, 3) each mass's height above the centre */
  double* shell_contacts;  /* (rows, R) contacts the shell has (0: off the floor) */
} ltrRows;

typedef struct {           /* what the lab reads of each robot, per robot */
  double* speed;           /* (R) horizontal speed of the centre, diameters per second */
  double* xi_norm;         /* (R) |xi| */
} ltrStatus;

typedef struct {           /* one run's closed loop: everything but MuJoCo's model and data */
  int robots;              /* R */
  int n;                   /* sensors per robot */
  int m;                   /* motors per robot (3) */
  int rule_state_width;    /* floats per robot in learning.rule_state */
  long long step_count;    /* control steps done so far; ltr_run advances it */
  ltrPhysics physics;
  const ltrBody* bodies;   /* (R) */
  double* servo;           /* (R, 3, LTR_SERVO_STATE) */
  ltrNoise noise;
  ltrLearning learning;
  const ltrRule* rules;    /* (R) */
  ltrRows rows;
  unsigned char* diverged; /* (R) out: set for a robot whose state went non-finite */
  mjtNum* input_log;       /* NULL, or (the bench) room for each physics step's controls and
                            * applied forces, mj_getState(mjSTATE_CTRL | mjSTATE_XFRC_APPLIED),
                            * from the call's first step on */
  long long input_log_rows; /* physics steps input_log has room for */
  int steps_requested;     /* for ltr_run_batch: control steps to run */
  int steps_done;          /* out: control steps done by the last call */
  int rows_recorded;       /* out: rows written by the last call */
} ltrLoop;

/* The MuJoCo version the loop was compiled against (mjVERSION_HEADER). */
int ltr_mujoco_version(void);

/* The sizes of the structs above as the compiler laid them out, in this order: ltrPhysics,
 * ltrBody, ltrLearning, ltrRuleIO, ltrRule, ltrNoise, ltrRows, ltrStatus, ltrLoop (a check
 * that cffi reads the header as the compiler does). */
enum { LTR_STRUCTS = 9 };
void ltr_struct_sizes(long long* sizes);

/* A batch of nsim simulations of a copy of m on nthread threads (one mjData per thread, each
 * simulation its row of integration states); NULL with error written when MuJoCo refuses. */
mjBatch* ltr_make_batch(const mjModel* m, int nsim, int nthread, char* error, int error_size);

/* Run up to n_steps control steps; stop early after a step in which a robot diverged.
 * Returns the steps done (also in loop->steps_done). */
int ltr_run(const mjModel* m, mjData* d, ltrLoop* loop, int n_steps);

/* Run loops[sim]->steps_requested steps of every simulation on the batch's thread pool;
 * returns the number of simulations MuJoCo reported as failed. */
int ltr_run_batch(mjBatch* batch, ltrLoop* const* loops);

/* Physics alone for n_steps control steps, the servos driven towards targets
 * (n_rows, R, 3) in length units (the last row holds once they run out). */
void ltr_replay(const mjModel* m, mjData* d, ltrLoop* loop, const double* targets, int n_rows,
                int n_steps);

/* Rays from pnt along each unit vector of vec (nray x 3) against the geoms the groups mask
 * shows, but those of bodyexclude: the distance to the nearest hit, -1 for none; hits beyond
 * cutoff may read -1. mj_multiRay's answers (flg_static on), culled more cheaply. */
void ltr_cast_rays(const mjModel* m, mjData* d, const mjtNum* pnt, const mjtNum* vec, int nray,
                   const unsigned char* groups, int bodyexclude, mjtNum cutoff, mjtNum* dist);

/* The most characters one CSV cell takes: sign, 17 digits, point, exponent, separator. */
enum { LTR_CSV_CELL = 32 };

/* rows x columns values (row-major) as CSV lines of `digits` significant digits ("%.*g"),
 * into out; returns the characters written, or -1 when capacity is too small. */
long long ltr_format_rows(const double* table, int rows, int columns, int digits, char* out,
                          long long capacity);

/* Each robot's speed and |xi| now, from d and the learning state (n sensors per robot). */
void ltr_status(const mjData* d, const ltrBody* bodies, int robots, double radius,
                const double* xi, int n, ltrStatus* out);

/* Noise-free sensor values of one robot now (n values), from d's current kinematics. */
void ltr_read_sensors(const mjModel* m, mjData* d, const ltrLoop* loop, int robot, double* out);

#endif
