/* sphere_corridor: the LpzRobots sphere (Sphererobot3Masses, three masses on sliders) driven by
 * InvertMotorNStep (or Sox, DEP, or an open-loop sine), in letitroll's circular corridor or on
 * the bare plane. Part of letitroll (tools/lpzrobots), built by tools/lpzrobots/build against an
 * LpzRobots tree; written against LpzRobots' public classes. `letitroll bench --peer` times it
 * against `letitroll run`; experiments/lpz_measured.py names the command of every stored
 * number it made.
 *
 * Options (besides LpzRobots' own: -nographics -simtime MIN -r SEED -threads N -set {k=v,...}):
 *   -sensors axis|ir|axis+ir  as letitroll's --sensors:
 *                     axis (default): the z-components of the body's three axes in world
 *                     coordinates (AxisOrientationSensor, ZProjection), 3 values;
 *                     ir: 6 IR rangefinders (IRSensor) looking along the body's
 *                     +y -y -x +x -z +z (the robot's irAxis1..3, in the order it mounts
 *                     them), range 2 diameters from just inside the shell, 6 values;
 *                     axis+ir: the 3 axis values, then the 6 IR values.
 *                     The motor values are not fed back as sensors (motorsensor off).
 *   -irexp E          IR value ((range - distance) / range)^E, 0 beyond range (default 1,
 *                     the robot's irCharacter; 1.5 with -robot era; letitroll's IR uses 1.5)
 *   -robot default|era  the robot: Sphererobot3Masses' stock configuration (default: shell
 *                     mass 0.3, masses 1.0 moving +-0.20 diameters), or the one letitroll
 *                     models (era: shell mass 1.0, masses 1.0 moving +-0.25, IR exponent 1.5)
 *   -ctrl default|era|sox|dep|sine  the rule: InvertMotorNStep with its stock parameters
 *                     (default), or with the set of the 2006 sphere experiments (era: steps 2,
 *                     epsC 0.01, epsA 0.005, adaptrate 0.001, rootE 3, logaE 2); Sox or DEP
 *                     with their stock configurations; sine: LpzRobots' SineController, open
 *                     loop, y_i = A sin(2 pi k / N + i pi / 2) at control step k
 *   -cinit X          InvertMotorNStep's start C = X I (its conf.cInit; default 1)
 *   -frozen           learning off, as letitroll's --frozen twin: InvertMotorNStep's epsC,
 *                     epsA, adaptrate and noiseB (B's own noise) 0, Sox's epsC and epsA 0,
 *                     so C, H, A and B stay at their start; not for dep or sine
 *   -param KEY=VALUE  set the rule's parameter KEY (its setParam; repeatable), after -ctrl
 *                     era's set and before -frozen; an unknown KEY stops the run
 *   -period N         sine: steps per period (default 50)
 *   -amplitude A      sine: amplitude A of the motor values (default 1)
 *   -noise X          strength of the uniform noise One2OneWiring adds to each sensor
 *                     (the global "noise" parameter; default 0.03)
 *   -noisekind white|colour  white uniform noise (default), or LpzRobots' coloured uniform
 *                     noise (ColorUniformNoise, time constant 0.05), as its sphericalrobot uses
 *   -corners N        straight wall segments per wall (default 60)
 *   -plane            no walls: the sphere on the ground plane alone
 *   -poslog FILE      write the sphere's centre every -logdt simulated seconds
 *   -statelog FILE    write its full state every -logdt simulated seconds (below)
 *   -logdt S          interval of the logs (default 0.1)
 *   -massinfo         print each body of the robot as ODE holds it, at the start: one line
 *                     "body I mass M inertia IXX IYY IZZ IXY IXZ IYZ" (kg, kg m^2; body 0 the
 *                     shell, then the three masses), so inertias are read from the running
 *                     simulator rather than its source
 *   -axislog FILE     write, every -logdt, how far each mass is off its slider's axis (the
 *                     line through the shell's centre along the body axis; ODE's joints are
 *                     soft, ERP 0.3, CFM 1e-4): "t d1 d2 d3" in sphere diameters
 *   -contactlift F    make the shell's contacts with the ground plane here, as LpzRobots
 *                     does (same substances, spring and friction), but F x the overlap above
 *                     ODE's point (the sphere's lowest point, centre minus radius): 0.5 puts
 *                     them at the middle of the overlap, where MuJoCo does, and 0 gives
 *                     LpzRobots' own contacts bit for bit; a test of the friction's lever
 *   -contactslip S    with -contactlift: ODE's force-dependent slip of those contacts, m/s per
 *                     N (LpzRobots: 0.02, the two substances' 0.01; 0 turns it off)
 *
 * Everything else is LpzRobots' default: sphere diameter 1 (the length unit; so letitroll's
 * diameters), physics step 0.01 s, the controller stepped every physics step, gravity -9.81.
 *
 * World: LpzRobots' ground plane (z = 0). Unless -plane, two walls of N boxes each (0.4 thick,
 * 1.5 high, fixed): a regular N-gon whose faces look outwards at distance 9 from the origin and
 * one whose faces look inwards at distance 11, so the corridor's centre line has radius 10
 * (diameter 20 sphere diameters) and its clear width is 2 diameters, as letitroll's corridor.
 * The sphere starts at rest, axes aligned with the world's, resting on the ground at (10, 0).
 *
 * Pose log (-poslog): plain text. One header line starting with '#', then one line per
 * interval, the first at t = 0:
 *   t x y z
 * t the simulated time in seconds, x y z the sphere centre in world coordinates in sphere
 * diameters (z = 0.5 when it rests on the ground), separated by single spaces.
 *
 * State log (-statelog): the same header line and times, then per line
 *   t x y z vx vy vz wx wy wz p1 p2 p3
 * v the centre's velocity, w the shell's angular velocity (world frame, rad/s) and p1..p3 the
 * three masses' places along their sliders (the joints' positions, sphere diameters), so slip
 * (v against w x r) and the masses' travel can be read against letitroll's.
 */
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <ode_robots/axisorientationsensor.h>
#include <ode_robots/irsensor.h>
#include <ode_robots/odeagent.h>
#include <ode_robots/passivebox.h>
#include <ode_robots/simulation.h>
#include <ode_robots/sphererobot3masses.h>
#include <selforg/dep.h>
#include <selforg/invertmotornstep.h>
#include <selforg/noisegenerator.h>
#include <selforg/one2onewiring.h>
#include <selforg/sinecontroller.h>
#include <selforg/sox.h>

using namespace lpzrobots;

namespace {

// The robot makes its six rangefinders by cloning a template; IRSensor does not override
// RaySensor::clone, so the clones would report raw distances. This one clones as itself.
class ClonedIRSensor : public IRSensor {
 public:
  explicit ClonedIRSensor(double exponent) : IRSensor(exponent) {}
  RaySensor* clone() const override { return new ClonedIRSensor(exponent); }
};

// The value after flag `name` on the command line, or 0 when the flag is absent.
const char* value_of(int argc, char** argv, const char* name) {
  for (int i = 1; i + 1 < argc; i++)
    if (strcmp(argv[i], name) == 0) return argv[i + 1];
  return 0;
}

bool has_flag(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; i++)
    if (strcmp(argv[i], name) == 0) return true;
  return false;
}

enum class Rule { invertmotornstep, sox, dep, sine };

struct Options {
  bool axis = true;
  bool ir = false;
  Rule rule = Rule::invertmotornstep;
  bool era = false;        // -ctrl era: InvertMotorNStep at the 2006 experiments' parameters
  bool robot_era = false;  // -robot era: the sphere letitroll models
  bool colour_noise = false;
  bool walls = true;
  int corners = 60;
  double noise = 0.03;
  double ir_exponent = -1;  // unset: the robot's choice
  double c_init = 1.0;
  bool frozen = false;
  std::vector<std::pair<std::string, double>> params;  // -param KEY=VALUE, in order
  double period = 50;
  double amplitude = 1.0;
  double log_dt = 0.1;
  const char* pose_log = 0;
  const char* state_log = 0;
  bool mass_info = false;
  const char* axis_log = 0;
  double contact_lift = -1;  // unset: LpzRobots' own ground contacts
  double contact_slip = -1;  // unset: the substances' own
};

// The robot with -contactlift: its shell's ground contacts made here, `lift` x the overlap
// above ODE's contact point.
class LiftedContactSphere : public Sphererobot3Masses {
 public:
  LiftedContactSphere(const OdeHandle& odeHandle, const OsgHandle& osgHandle,
                      const Sphererobot3MassesConf& conf, double step, double lift,
                      double slip)
      : Sphererobot3Masses(odeHandle, osgHandle, conf, "Sphere", 0.3),
        step(step), lift(lift), slip(slip) {}

  bool collisionCallback(void* data, dGeomID o1, dGeomID o2) override {
    const dGeomID mine = (dGeomID)odeHandle.space;
    if (o1 != mine && o2 != mine) return false;
    const dGeomID other = o1 == mine ? o2 : o1;
    if (dGeomGetClass(other) != dPlaneClass) return false;  // walls: LpzRobots' own callback
    dSpaceCollide2(o1, o2, this, &LiftedContactSphere::contacts);
    return true;
  }

 private:
  static void contacts(void* data, dGeomID o1, dGeomID o2) {
    LiftedContactSphere* me = static_cast<LiftedContactSphere*>(data);
    Primitive* p1 = dynamic_cast<Primitive*>((Primitive*)dGeomGetData(o1));
    Primitive* p2 = dynamic_cast<Primitive*>((Primitive*)dGeomGetData(o2));
    if (!p1 || !p2) return;
    const int most = 8;
    dContact contact[most];
    const int n = dCollide(o1, o2, most, &contact[0].geom, sizeof(dContact));
    if (n <= 0) return;
    dSurfaceParameters surface;
    Substance::getSurfaceParams(surface, p1->substance, p2->substance, me->step);
    if (me->slip >= 0) {
      surface.slip1 = surface.slip2 = me->slip;
      surface.mode &= ~(dContactSlip1 | dContactSlip2);
      if (me->slip > 0) surface.mode |= dContactSlip1 | dContactSlip2;
    }
    for (int i = 0; i < n; i++) {
      contact[i].surface = surface;
      contact[i].geom.pos[2] += me->lift * contact[i].geom.depth;  // the ground: z = 0
      dJointID joint = dJointCreateContact(me->odeHandle.world, me->odeHandle.jointGroup,
                                           &contact[i]);
      dJointAttach(joint, dGeomGetBody(contact[i].geom.g1), dGeomGetBody(contact[i].geom.g2));
    }
  }

  double step, lift, slip;
};

const double inner_face = 9.0, outer_face = 11.0;  // sphere diameters
const double wall_thickness = 0.4, wall_height = 1.5;

class CorridorSim : public Simulation {
 public:
  explicit CorridorSim(const Options& options) : options(options) {}

  void start(const OdeHandle& odeHandle, const OsgHandle& osgHandle, GlobalData& global) override {
    global.odeConfig.setParam("noise", options.noise);
    if (options.walls) {
      add_wall(odeHandle, osgHandle, global, inner_face, false);
      add_wall(odeHandle, osgHandle, global, outer_face, true);
    }

    Sphererobot3MassesConf conf = Sphererobot3Masses::getDefaultConf();
    if (options.robot_era) {
      conf.spheremass = 1.0;
      conf.pendularmass = 1.0;
      conf.pendularrange = 0.25;
    }
    const double ir_exponent =
        options.ir_exponent >= 0 ? options.ir_exponent : options.robot_era ? 1.5 : 1.0;
    conf.motorsensor = false;
    if (options.axis)
      conf.addSensor(new AxisOrientationSensor(AxisOrientationSensor::ZProjection));
    if (options.ir) {
      conf.irAxis1 = conf.irAxis2 = conf.irAxis3 = true;
      conf.irsensorscale = 2;  // range, in diameters
      conf.irCharacter = ir_exponent;
      conf.irSensorTempl = new ClonedIRSensor(ir_exponent);
    }
    const OsgHandle look = osgHandle.changeColor(Color(0, 0, 0.45));
    sphere = options.contact_lift >= 0
                 ? new LiftedContactSphere(odeHandle, look, conf, global.odeConfig.simStepSize,
                                           options.contact_lift, options.contact_slip)
                 : new Sphererobot3Masses(odeHandle, look, conf, "Sphere", 0.3);
    sphere->place(Pos(options.walls ? (inner_face + outer_face) / 2 : 0, 0, 0));

    AbstractController* controller = make_controller();
    NoiseGenerator* noise = options.colour_noise
                                ? static_cast<NoiseGenerator*>(new ColorUniformNoise())
                                : static_cast<NoiseGenerator*>(new WhiteUniformNoise());
    OdeAgent* agent = new OdeAgent(global);
    agent->init(controller, sphere, new One2OneWiring(noise));
    global.agents.push_back(agent);
    global.configs.push_back(controller);
    global.configs.push_back(sphere);

    if (options.mass_info) print_masses();
    log = open_log(options.pose_log, "t x y z (s, sphere diameters)");
    state = open_log(options.state_log,
                     "t x y z vx vy vz wx wy wz p1 p2 p3 (s, diameters, rad/s; world frame)");
    axes = open_log(options.axis_log, "t d1 d2 d3 (s; masses' distance off their axes, diameters)");
    write_logs(0.0);
    next_log = options.log_dt;
  }

  void addCallback(GlobalData& global, bool draw, bool pause, bool control) override {
    // t accumulates 0.01 steps: allow for the rounding when comparing with the next log time
    if ((log || state || axes) && global.time >= next_log - 1e-9) {
      write_logs(global.time);
      next_log += options.log_dt;
    }
  }

  void end(GlobalData& global) override {
    if (log) fclose(log);
    if (state) fclose(state);
    if (axes) fclose(axes);
    log = state = axes = 0;
  }

  void usage() const override {
    printf("  sphere_corridor: -sensors axis|ir|axis+ir  -irexp E  -robot default|era\n"
           "                   -ctrl default|era|sox|dep|sine  -cinit X  -frozen  -param K=V\n"
           "                   -period N  -amplitude A\n"
           "                   -noise X  -noisekind white|colour  -corners N  -plane\n"
           "                   -poslog FILE  -statelog FILE  -logdt S  -massinfo"
           "  -axislog FILE  -contactlift F  -contactslip S"
           "  (see the header of main.cpp)\n");
  }

 private:
  // The rule, then -param's settings and -frozen's rates; exits when the rule lacks one.
  AbstractController* make_controller() const {
    AbstractController* controller = make_rule();
    std::vector<std::pair<std::string, double>> settings = options.params;
    if (options.frozen) {
      if (options.rule != Rule::invertmotornstep && options.rule != Rule::sox) {
        fprintf(stderr, "sphere_corridor: -frozen is for InvertMotorNStep and Sox\n");
        exit(2);
      }
      for (const char* rate : {"epsC", "epsA"}) settings.push_back({rate, 0.0});
      if (options.rule == Rule::invertmotornstep)
        for (const char* rate : {"adaptrate", "noiseB"}) settings.push_back({rate, 0.0});
    }
    for (const auto& p : settings)
      if (!controller->setParam(p.first, p.second)) {
        fprintf(stderr, "sphere_corridor: the rule has no parameter %s\n", p.first.c_str());
        exit(2);
      }
    return controller;
  }

  AbstractController* make_rule() const {
    switch (options.rule) {
      case Rule::sox:
        return new Sox(Sox::getDefaultConf());
      case Rule::dep:
        return new DEP(DEP::getDefaultConf());
      case Rule::sine: {
        SineController* sine = new SineController(~0ul, SineController::Sine);
        sine->setParam("period", options.period);
        sine->setParam("amplitude", options.amplitude);
        sine->setParam("phaseshift", 1);  // i pi / 2 between neighbouring motors
        return sine;
      }
      case Rule::invertmotornstep:
        break;
    }
    InvertMotorNStepConf conf = InvertMotorNStep::getDefaultConf();
    conf.cInit = options.c_init;
    InvertMotorNStep* controller = new InvertMotorNStep(conf);
    if (options.era) {
      const struct { const char* key; double value; } era[] = {
          {"steps", 2}, {"epsC", 0.01}, {"epsA", 0.005},
          {"adaptrate", 0.001}, {"rootE", 3}, {"logaE", 2}};
      for (const auto& p : era)
        if (!controller->setParam(p.key, p.value))
          fprintf(stderr, "sphere_corridor: InvertMotorNStep has no parameter %s\n", p.key);
    }
    return controller;
  }

  // The robot's bodies as ODE holds them (dBodyGetMass), for -massinfo.
  void print_masses() const {
    int index = 0;
    for (Primitive* primitive : sphere->getAllPrimitives()) {
      if (!primitive || !primitive->getBody()) continue;
      dMass mass;
      dBodyGetMass(primitive->getBody(), &mass);
      printf("body %d mass %g inertia %g %g %g %g %g %g\n", index++, mass.mass, mass.I[0],
             mass.I[5], mass.I[10], mass.I[1], mass.I[2], mass.I[6]);
    }
  }

  static FILE* open_log(const char* path, const char* columns) {
    if (!path) return 0;
    FILE* file = fopen(path, "w");
    if (!file) {
      perror(path);
      exit(1);
    }
    fprintf(file, "# sphere_corridor log: %s\n", columns);
    return file;
  }

  // Each mass's distance from its slider's axis, for -axislog (body axis k is column k of R).
  void write_axis_log(double t) {
    const Primitives& parts = sphere->getAllPrimitives();
    const dReal* c = dBodyGetPosition(parts[0]->getBody());
    const dReal* R = dBodyGetRotation(parts[0]->getBody());
    fprintf(axes, "%.2f", t);
    for (int k = 0; k < 3; k++) {
      const dReal* m = dBodyGetPosition(parts[k + 1]->getBody());
      const double rel[3] = {m[0] - c[0], m[1] - c[1], m[2] - c[2]};
      const double a[3] = {R[k], R[4 + k], R[8 + k]};
      const double along = rel[0] * a[0] + rel[1] * a[1] + rel[2] * a[2];
      double off = 0;
      for (int i = 0; i < 3; i++) off += (rel[i] - along * a[i]) * (rel[i] - along * a[i]);
      fprintf(axes, " %.3e", sqrt(off));
    }
    fprintf(axes, "\n");
  }

  void write_logs(double t) {
    if (axes) write_axis_log(t);
    const Position p = sphere->getPosition();
    if (log) fprintf(log, "%.2f %.6f %.6f %.6f\n", t, p.x, p.y, p.z);
    if (!state) return;
    const Position v = sphere->getSpeed();
    const Position w = sphere->getAngularSpeed();
    fprintf(state, "%.2f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f %.6f", t, p.x, p.y, p.z, v.x, v.y,
            v.z, w.x, w.y, w.z);
    for (Joint* joint : sphere->getAllJoints()) {
      OneAxisJoint* slider = dynamic_cast<OneAxisJoint*>(joint);
      if (slider) fprintf(state, " %.6f", slider->getPosition1());
    }
    fprintf(state, "\n");
  }

  // A regular N-gon of fixed boxes whose faces towards the corridor lie at distance `face`.
  void add_wall(const OdeHandle& odeHandle, const OsgHandle& osgHandle, GlobalData& global,
                double face, bool outer) {
    const double half_angle = M_PI / options.corners;
    // The outer wall's boxes are as long as their outside face, so their corners overlap
    // behind the wall; the inner wall's end where their corridor faces meet.
    const double length = 2 * tan(half_angle) * (outer ? face + wall_thickness : face);
    const double centre = outer ? face + wall_thickness / 2 : face - wall_thickness / 2;
    const OsgHandle look = osgHandle.changeColor(Color(0.75, 0.62, 0.5));
    for (int i = 0; i < options.corners; i++) {
      const double a = 2 * half_angle * i;
      PassiveBox* box =
          new PassiveBox(odeHandle, look, osg::Vec3(wall_thickness, length, wall_height), 0.0);
      box->setPose(osg::Matrix::rotate(a, 0, 0, 1) *
                   osg::Matrix::translate(centre * cos(a), centre * sin(a), wall_height / 2));
      global.obstacles.push_back(box);
    }
  }

  Options options;
  Sphererobot3Masses* sphere = 0;
  FILE* log = 0;
  FILE* state = 0;
  FILE* axes = 0;
  double next_log = 0;
};

int fail(const char* message, const char* value) {
  fprintf(stderr, "sphere_corridor: %s%s\n", message, value ? value : "");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  Options options;
  const char* v;
  if ((v = value_of(argc, argv, "-sensors"))) {
    options.axis = strcmp(v, "axis") == 0 || strcmp(v, "axis+ir") == 0;
    options.ir = strcmp(v, "ir") == 0 || strcmp(v, "axis+ir") == 0;
    if (!options.axis && !options.ir)
      return fail("-sensors takes axis, ir or axis+ir, not ", v);
  }
  if ((v = value_of(argc, argv, "-ctrl"))) {
    if (strcmp(v, "era") == 0) options.era = true;
    else if (strcmp(v, "sox") == 0) options.rule = Rule::sox;
    else if (strcmp(v, "dep") == 0) options.rule = Rule::dep;
    else if (strcmp(v, "sine") == 0) options.rule = Rule::sine;
    else if (strcmp(v, "default") != 0)
      return fail("-ctrl takes default, era, sox, dep or sine, not ", v);
  }
  if ((v = value_of(argc, argv, "-robot"))) {
    if (strcmp(v, "era") == 0) options.robot_era = true;
    else if (strcmp(v, "default") != 0) return fail("-robot takes default or era, not ", v);
  }
  if ((v = value_of(argc, argv, "-noisekind"))) {
    if (strcmp(v, "colour") == 0) options.colour_noise = true;
    else if (strcmp(v, "white") != 0) return fail("-noisekind takes white or colour, not ", v);
  }
  if ((v = value_of(argc, argv, "-cinit"))) options.c_init = atof(v);
  options.frozen = has_flag(argc, argv, "-frozen");
  for (int i = 1; i + 1 < argc; i++) {
    if (strcmp(argv[i], "-param") != 0) continue;
    const char* equals = strchr(argv[i + 1], '=');
    if (!equals || equals == argv[i + 1]) return fail("-param takes KEY=VALUE, not ", argv[i + 1]);
    const std::string key(argv[i + 1], equals - argv[i + 1]);
    options.params.push_back({key, atof(equals + 1)});
  }
  if ((v = value_of(argc, argv, "-period"))) {
    options.period = atof(v);
    if (!(options.period > 0)) return fail("-period must be > 0, not ", v);
  }
  if ((v = value_of(argc, argv, "-amplitude"))) options.amplitude = atof(v);
  if ((v = value_of(argc, argv, "-corners"))) {
    options.corners = atoi(v);
    if (options.corners < 3) return fail("-corners must be 3 or more, not ", v);
  }
  if ((v = value_of(argc, argv, "-noise"))) options.noise = atof(v);
  if ((v = value_of(argc, argv, "-irexp"))) options.ir_exponent = atof(v);
  if ((v = value_of(argc, argv, "-logdt"))) {
    options.log_dt = atof(v);
    if (!(options.log_dt > 0)) return fail("-logdt must be > 0, not ", v);
  }
  options.pose_log = value_of(argc, argv, "-poslog");
  options.state_log = value_of(argc, argv, "-statelog");
  options.walls = !has_flag(argc, argv, "-plane");
  options.mass_info = has_flag(argc, argv, "-massinfo");
  options.axis_log = value_of(argc, argv, "-axislog");
  if ((v = value_of(argc, argv, "-contactlift"))) {
    options.contact_lift = atof(v);
    if (!(options.contact_lift >= 0 && options.contact_lift <= 1))
      return fail("-contactlift takes a share of the overlap from 0 to 1, not ", v);
  }
  if ((v = value_of(argc, argv, "-contactslip"))) {
    if (options.contact_lift < 0) return fail("-contactslip needs -contactlift", 0);
    options.contact_slip = atof(v);
    if (!(options.contact_slip >= 0)) return fail("-contactslip must be >= 0, not ", v);
  }

  CorridorSim sim(options);
  sim.setCaption(options.walls ? "letitroll: sphere in the circular corridor"
                               : "letitroll: sphere on the plane");
  return sim.run(argc, argv) ? 0 : 1;
}
