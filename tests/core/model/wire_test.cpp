#include "core/model/wire.hpp"

#include "core/task/env.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <random>

using namespace ductile;

namespace {

// drives the moving grip at `speed` (m/s) for `seconds`
void drive(WireSolver& s, WireState& st, double speed, double seconds) {
  const int steps = static_cast<int>(std::lround(seconds / s.model().cfg.sim.dt));
  for (int k = 0; k < steps; ++k) s.step(st, speed);
}

double shape_difference(const WireState& a, const WireState& b) { return (a.x - b.x).lpNorm<Eigen::Infinity>(); }

double total_plastic_rotation(const WireState& s) {
  double sum = 0;
  for (const auto& p : s.plastic) sum += std::abs(p.rest);
  return sum;
}

// moves a kinematically held grip linearly to x1 (m) over `steps` simulation steps
void move_to(WireSolver& s, WireState& st, double x1, int steps = 50) {
  const double x0 = st.x[2 * s.model().n];
  for (int k = 1; k <= steps; ++k) s.step(st, x0 + (x1 - x0) * k / steps);
}

double mid_height(const WireSolver& s, const WireState& st) { return st.x[2 * (s.model().n / 2) + 1]; }

uint64_t hash_state(const WireState& s) {
  uint64_t h = 1469598103934665603ULL;
  auto mix = [&h](const void* p, size_t n) {
    const unsigned char* c = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  };
  mix(s.x.data(), sizeof(double) * s.x.size());
  mix(s.v.data(), sizeof(double) * s.v.size());
  mix(s.eps_p.data(), sizeof(double) * s.eps_p.size());
  for (const auto& p : s.plastic) {
    const double f[] = {p.cache.lo, p.cache.hi, p.cache.b, p.cache.c, p.rest, p.peak_strain, p.peak_moment};
    mix(f, sizeof f);
  }
  return h;
}

// gradient and Hessian of a substep's incremental potential at a point near state s against
// central finite differences
void expect_derivatives_match(WireSolver& solver, const WireState& s, unsigned seed, const std::string& what) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n01;
  Eigen::VectorXd x = s.x;
  for (int i = 0; i < x.size(); ++i) x[i] += 1e-5 * n01(rng);
  Eigen::VectorXd g;
  Eigen::MatrixXd H;
  solver.incremental_potential(s, 0.01, -0.01, x, &g, &H);
  const double eps = 1e-8;
  for (int i = 0; i < x.size(); ++i) {
    Eigen::VectorXd xp = x, xm = x, gp, gm;
    xp[i] += eps;
    xm[i] -= eps;
    const double fd = (solver.incremental_potential(s, 0.01, -0.01, xp, &gp) -
                       solver.incremental_potential(s, 0.01, -0.01, xm, &gm)) /
                      (2 * eps);
    EXPECT_NEAR(g[i], fd, 1e-6 * (1 + std::abs(g[i]))) << what << ": gradient dof " << i;
    const Eigen::VectorXd col = (gp - gm) / (2 * eps);
    for (int j = 0; j < x.size(); ++j)
      EXPECT_NEAR(H(j, i), col[j], 1e-5 * (1 + H.col(i).lpNorm<Eigen::Infinity>()))
          << what << ": hessian " << j << "," << i;
  }
}

}  // namespace

TEST(Wire, ModelDerivesJointConstantsFromTheSection) {
  const Config c;
  const WireModel m = WireModel::build(c);
  EXPECT_EQ(m.n, 100);
  const double I = kPi * std::pow(c.wire.radius, 4) / 4;
  EXPECT_NEAR(m.inner.stiffness, c.material.youngs_modulus * I / m.l, 1e-12 * m.inner.stiffness);
  EXPECT_DOUBLE_EQ(m.inner.length, m.l);
  EXPECT_DOUBLE_EQ(m.grip_a.length, 0.5 * m.l);
  const double kw = 2 * c.material.youngs_modulus * I / m.l;
  EXPECT_NEAR(m.grip_a.stiffness, c.grip.stiffness * kw / (c.grip.stiffness + kw), 1e-12);
  EXPECT_EQ(m.section.fibres(), c.material.fibres);
  EXPECT_NEAR(m.max_axial_strain, c.material.yield_stress / c.material.youngs_modulus, 1e-18);
  double total = 0;
  for (double v : m.mass) total += v;
  EXPECT_NEAR(total, c.material.density * kPi * c.wire.radius * c.wire.radius * c.wire.length, 1e-15);
}

TEST(Wire, GradientAndHessianMatchFiniteDifferences) {
  Config c;
  c.wire.segments_per_metre = 100;  // 10 segments keep the dense check small
  for (const char* law : {"perfect", "linear", "table"}) {
    c.material.hardening = law;
    c.material.hardening_modulus = 1e9;
    WireSolver solver(WireModel::build(c));
    WireState s = solver.initial_state();
    drive(solver, s, -0.02, 0.2);  // a buckled, partly plastic state with nonzero velocity
    expect_derivatives_match(solver, s, 3, law);
  }
}

TEST(Wire, AxialCouplingDerivativesMatchFiniteDifferences) {
  // the sections in equilibrium with the axial force lagged at the substep's start, pushed and
  // then pulled (tension and compression), cyclic hardening on too
  Config c;
  c.wire.segments_per_metre = 100;
  c.material.axial_coupling = true;
  c.material.cyclic_saturation = 0.3;
  WireSolver solver(WireModel::build(c));
  WireState s = solver.initial_state();
  drive(solver, s, -0.02, 0.2);
  expect_derivatives_match(solver, s, 5, "pushed");
  double most = 0;
  for (int j = 0; j <= solver.model().n; ++j) most = std::max(most, std::abs(s.plastic[j].cache.axial));
  EXPECT_GT(most, 0.1);  // the sections carry an axial force
  drive(solver, s, 0.02, 0.1);
  expect_derivatives_match(solver, s, 6, "pulled back");
}

TEST(Wire, AxialCouplingChangesThePushOnlyThroughTheAxialForce) {
  // the same push with and without coupling: close (the axial force is a few percent of the
  // squash load) but not equal, and a tension yields the section sooner
  Config c;
  Config a = c;
  a.material.axial_coupling = true;
  WireSolver s0(WireModel::build(c)), s1(WireModel::build(a));
  WireState w0 = s0.initial_state(), w1 = s1.initial_state();
  drive(s0, w0, -0.02, 0.3);
  drive(s1, w1, -0.02, 0.3);
  double diff = 0, scale = 0;
  for (int j = 0; j <= s0.model().n; ++j) {
    diff = std::max(diff, std::abs(s0.joint_curvature(w0, j) - s1.joint_curvature(w1, j)));
    scale = std::max(scale, std::abs(s0.joint_curvature(w0, j)));
  }
  EXPECT_GT(diff, 1e-6 * scale);
  EXPECT_LT(diff, 0.2 * scale);
}

TEST(Wire, ElasticPushAndReturnRestoresTheShape) {
  // 20 um in and back: below buckling-induced yield, the straight wire comes back within 1 um
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  const WireState start = st;
  drive(s, st, -0.001, 0.02);
  drive(s, st, +0.001, 0.02);
  drive(s, st, 0.0, 0.5);
  EXPECT_LT(WireSolver::max_plastic_rotation(st), 1e-9);
  EXPECT_LT(shape_difference(st, start), 1e-6);
}

TEST(Wire, PlasticFigureOneShapeDependsOnThePathAndStays) {
  // the paper's Fig. 1: push in past buckling, come back to an intermediate position
  const Config c;
  WireScene sc;
  sc.end_mode = EndMode::Kinematic;
  WireSolver s(WireModel::build(c, sc));
  WireState st = s.initial_state();
  move_to(s, st, 0.09);  // on the way in
  const WireState on_way_in = st;
  move_to(s, st, 0.08);
  move_to(s, st, 0.09);  // back at the same grip position
  ASSERT_DOUBLE_EQ(st.x[2 * s.model().n], on_way_in.x[2 * s.model().n]);
  const WireModel& m = s.model();
  const double L = curvature_distance(observed_curvature(m, st), observed_curvature(m, on_way_in));
  EXPECT_GT(L, 1.5 * c.task.threshold) << "plastic deformation changes the shape at the same grip position";
  EXPECT_GT(shape_difference(st, on_way_in), 3e-4);
  EXPECT_GT(WireSolver::max_plastic_rotation(st), 0.05);  // rad over 1 mm: a rest curvature of 50 1/m
  // holding still for 10 s keeps the shape: after the wire's momentum has died out (well under
  // 1 s, a sub-micrometre settling) nothing drifts any more
  const WireState returned = st;
  move_to(s, st, 0.09, 50);
  const WireState settled = st;
  move_to(s, st, 0.09, 450);
  EXPECT_LT(shape_difference(settled, returned), 1e-5);
  EXPECT_LT(shape_difference(st, settled), 1e-9);
  EXPECT_NEAR(total_plastic_rotation(st), total_plastic_rotation(returned), 1e-3);
  // and so does the motor commanded to stand still
  WireSolver motor(WireModel::build(c));
  drive(motor, st, 0.0, 10.0);
  EXPECT_LT(shape_difference(st, returned), 1e-5);
  EXPECT_NEAR(total_plastic_rotation(st), total_plastic_rotation(returned), 1e-3);
}

TEST(Wire, HigherYieldStressGivesLessPermanentDeformation) {
  // the same trajectory (1 cm in and half way back) leaves less total plastic rotation
  double prev = 1e9;
  for (double sy : {20e6, 35e6, 70e6, 140e6}) {
    Config c;
    c.material.yield_stress = sy;
    WireScene sc;
    sc.end_mode = EndMode::Kinematic;
    WireSolver s(WireModel::build(c, sc));
    WireState st = s.initial_state();
    move_to(s, st, 0.09);
    const double p = total_plastic_rotation(st);
    EXPECT_LT(p, prev) << sy;
    prev = p;
  }
}

TEST(Wire, HardeningSpreadsAndReducesPlasticRotation) {
  Config c;
  c.material.hardening = "perfect";
  WireSolver perfect(WireModel::build(c));
  c.material.hardening = "table";
  WireSolver hard(WireModel::build(c));
  WireState a = perfect.initial_state(), b = hard.initial_state();
  drive(perfect, a, -0.01, 1.0);
  drive(hard, b, -0.01, 1.0);
  EXPECT_LT(WireSolver::max_plastic_rotation(b), WireSolver::max_plastic_rotation(a));
  // with hardening the moment at the most deformed joint exceeds the full plastic moment, the
  // most a perfectly plastic section can carry
  int jmax = 0;
  for (int j = 0; j <= hard.model().n; ++j)
    if (std::abs(b.plastic[j].rest) > std::abs(b.plastic[jmax].rest)) jmax = j;
  const double Mp = c.material.yield_stress * round_section(c.wire.radius).plastic_modulus;
  EXPECT_GT(std::abs(hard.joint_moment(b, jmax)), Mp * 1.01);
  // (the strips' plastic modulus is 0.3 % above the circle's: their fibres sit at the strips' radii of gyration)
  for (int j = 0; j <= perfect.model().n; ++j) EXPECT_LT(std::abs(perfect.joint_moment(a, j)), Mp * 1.005);
}

TEST(Wire, GravitySagsAndBucklesDownwardReproducibly) {
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  EXPECT_LT(mid_height(s, st), 0.0);
  EXPECT_GT(mid_height(s, st), -1e-4);
  for (int trial = 0; trial < 2; ++trial) {
    WireState t = s.initial_state();
    drive(s, t, -0.02, 0.5);
    EXPECT_LT(mid_height(s, t), -5e-3);
  }
  Config up = c;
  up.sim.gravity = 0.0;
  WireSolver s0(WireModel::build(up));
  EXPECT_EQ(mid_height(s0, s0.initial_state()), 0.0);
}

TEST(Wire, MotorForceIsLimitedAndTravelLimitsHold) {
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  double worst = 0;
  // pull on the straight wire: the motor stalls at its limit
  for (int k = 0; k < 50; ++k) {
    s.step(st, +c.gripper.max_speed);
    worst = std::max(worst, std::abs(st.motor_force));
  }
  EXPECT_NEAR(std::abs(st.motor_force), c.gripper.max_force, 1e-9);
  const double lo = c.gripper.travel_min * c.wire.length, hi = c.gripper.travel_max * c.wire.length;
  EXPECT_LE(st.x[2 * s.model().n], hi + 1e-12);
  // push all the way in: the grip stops at the lower travel limit
  for (int k = 0; k < 400; ++k) {
    s.step(st, -c.gripper.max_speed);
    worst = std::max(worst, std::abs(st.motor_force));
    ASSERT_GE(st.x[2 * s.model().n], lo - 1e-12);
  }
  EXPECT_EQ(st.at_limit, -1);
  EXPECT_NEAR(st.x[2 * s.model().n], lo, 1e-12);
  EXPECT_LE(worst, c.gripper.max_force + 1e-12);
  // and leaves it again when commanded outwards
  drive(s, st, +c.gripper.max_speed, 0.2);
  EXPECT_EQ(st.at_limit, 0);
  EXPECT_GT(st.x[2 * s.model().n], lo + 1e-3);
}

TEST(Wire, RandomFullForceActionsNeverBlowUp) {
  // DUCTILE_STRESS_STEPS lowers the count for slow (sanitizer) builds; the default is 100,000
  const char* env = std::getenv("DUCTILE_STRESS_STEPS");
  const int control_steps = env ? std::atoi(env) : 100000;
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coin(0, 1);
  double worst_stretch = 0, worst_force = 0;
  for (int k = 0; k < control_steps; ++k) {
    const double v = (coin(rng) ? 1.0 : -1.0) * c.gripper.max_speed;
    for (int r = 0; r < c.sim.action_repeat; ++r) s.step(st, v);
    ASSERT_FALSE(st.blown_up) << "control step " << k;
    if (k % 100 == 0)
      for (int i = 0; i < s.model().n; ++i) {
        const double L = std::hypot(st.x[2 * i + 2] - st.x[2 * i], st.x[2 * i + 3] - st.x[2 * i + 1]);
        worst_stretch = std::max(worst_stretch, std::abs(L / s.model().l - 1));
      }
    worst_force = std::max(worst_force, std::abs(st.motor_force));
  }
  EXPECT_LT(worst_stretch, 1e-4) << "segment length error";
  EXPECT_LE(worst_force, c.gripper.max_force + 1e-9);
  EXPECT_TRUE(st.x.allFinite());
}

TEST(Wire, DeterministicAndSnapshotRestoreIsBitExact) {
  const Config c;
  WireSolver s(WireModel::build(c));
  auto run = [&](WireState st, int steps) {
    for (int k = 0; k < steps; ++k) s.step(st, (k % 37 < 20 ? -1.0 : 0.6) * c.gripper.max_speed);
    return st;
  };
  const WireState a = run(s.initial_state(), 200);
  const WireState b = run(s.initial_state(), 200);
  EXPECT_EQ(hash_state(a), hash_state(b));
  // snapshot halfway, continue twice from the copy
  const WireState half = run(s.initial_state(), 100);
  const WireState snap = half;
  WireState c1 = snap, c2 = snap;
  for (int k = 100; k < 200; ++k) {
    const double v = (k % 37 < 20 ? -1.0 : 0.6) * c.gripper.max_speed;
    s.step(c1, v);
    s.step(c2, v);
  }
  EXPECT_EQ(hash_state(c1), hash_state(c2));
  EXPECT_EQ(hash_state(c1), hash_state(a));
  EXPECT_EQ(0, std::memcmp(c1.x.data(), a.x.data(), sizeof(double) * a.x.size()));
}

TEST(Wire, FreeCantileverMatchesDiscreteBeamExactly) {
  // the discrete chain has a closed-form tip deflection: sum_j P d_j^2 / k_j
  Config c;
  c.wire.segments_per_metre = 200;
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.grip_a_stiffness = INFINITY;
  sc.gravity = false;
  const double P = 0.01 * c.material.yield_stress * round_section(c.wire.radius).elastic_modulus / c.wire.length;
  sc.tip_load = {0, -P};
  WireSolver s(WireModel::build(c, sc));
  WireState st = s.initial_state();
  for (int k = 0; k < 5; ++k) s.substep(st, 1.0, 0.0);
  double exact = 0;
  for (int j = 0; j < s.model().n; ++j) {
    const double d = c.wire.length - j * s.model().l;
    exact += P * d * d / (j == 0 ? s.model().grip_a.stiffness : s.model().inner.stiffness);
  }
  EXPECT_NEAR(-st.x[2 * s.model().n + 1] / exact, 1.0, 2e-3);  // geometric nonlinearity only
}

TEST(Wire, StraightWireWithoutGravityBucklesDownwardFromTheMechanics) {
  // no imperfection at all: the compressed straight wire is a saddle, which the solver leaves
  // along its direction of negative curvature, always to the same side (down)
  Config c;
  c.sim.gravity = 0.0;
  WireSolver s(WireModel::build(c));
  WireState st[2] = {s.initial_state(), s.initial_state()};
  for (auto& t : st) {
    ASSERT_EQ(mid_height(s, t), 0.0);
    int escapes = 0;
    for (int k = 0; k < 100; ++k) {
      const SolveStats r = s.substep(t, c.sim.dt, -c.gripper.max_speed);
      escapes += r.negative_curvature_steps;
      ASSERT_TRUE(r.positive_definite) << "substep " << k;
    }
    EXPECT_GT(escapes, 0);
    EXPECT_LT(mid_height(s, t), -5e-3);
    EXPECT_GT(WireSolver::max_plastic_rotation(t), 0.01);
  }
  EXPECT_EQ(hash_state(st[0]), hash_state(st[1]));
}

TEST(Wire, EveryAcceptedSubstepIsALocalMinimum) {
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double a = 0;
  for (int k = 0; k < 1500; ++k) {
    a = std::clamp(0.9 * a + 0.3 * u(rng), -1.0, 1.0);
    const SolveStats r = s.substep(st, c.sim.dt, a * c.gripper.max_speed);
    ASSERT_FALSE(st.blown_up);
    ASSERT_TRUE(r.converged);
    ASSERT_TRUE(r.positive_definite) << "substep " << k;
  }
}

TEST(Wire, PeakStrainAndRestAngleFollowThePlasticState) {
  const Config c;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  drive(s, st, -0.02, 1.0);
  double peak = 0;
  for (int j = 0; j <= s.model().n; ++j) {
    const JointPlastic& p = st.plastic[j];
    peak = std::max(peak, p.peak_strain);
    EXPECT_GE(p.peak_strain + 1e-15, c.wire.radius * std::abs(s.joint_curvature(st, j)));
    // the rest angle is where the joint's moment would vanish on elastic unloading
    if (j > 0 && j < s.model().n) {
      EXPECT_NEAR(p.rest, s.model().l * s.model().section.rest_curvature(p.cache), 1e-15);
    }
  }
  EXPECT_GT(peak, c.material.yield_stress / c.material.youngs_modulus);
  EXPECT_LT(peak, 0.15);
}

TEST(Wire, StretchBeyondAxialYieldIsABlowUp) {
  // a 10 kN motor pulling the wire against the travel limit stretches it far beyond sigma_y / E
  Config c;
  c.gripper.max_force = 1e4;
  c.gripper.max_speed = 1.0;
  WireSolver s(WireModel::build(c));
  WireState st = s.initial_state();
  for (int k = 0; k < 50 && !st.blown_up; ++k) s.step(st, 1.0);
  ASSERT_TRUE(st.blown_up);
  EXPECT_EQ(st.blowup, BlowUp::Stretch);
  EXPECT_TRUE(st.x.allFinite());  // the last valid state is kept
}

TEST(Wire, StateCheckFindsCrossingAndWrappedSegments) {
  Config c;
  c.wire.segments_per_metre = 100;  // 10 segments
  WireSolver s(WireModel::build(c));
  const WireState st = s.initial_state();
  const double l = s.model().l;
  // a loop: segments 2 and 7 cross, all lengths exact
  Eigen::VectorXd x = st.x;
  const double turn[] = {0, 0, 1.2, 1.2, 1.2, 1.2, 1.2, 1.2, 0, 0};
  double ang = 0;
  for (int i = 0; i < 10; ++i) {
    ang += turn[i];
    x[2 * i + 2] = x[2 * i] + l * std::cos(ang);
    x[2 * i + 3] = x[2 * i + 1] + l * std::sin(ang);
  }
  const BlowUp why = s.check_state(st, x);
  EXPECT_TRUE(why == BlowUp::Crossing || why == BlowUp::Wrap) << blowup_name(why);
  // a single fold of one joint past 0.9 pi
  Eigen::VectorXd y = st.x;
  for (int i = 6; i <= 10; ++i) y[2 * i] = y[2 * 5] - (i - 5) * l, y[2 * i + 1] = 1e-6 * (i - 5);
  EXPECT_EQ(s.check_state(st, y), BlowUp::Wrap);
  EXPECT_EQ(s.check_state(st, st.x), BlowUp::None);
}

TEST(Wire, RotatingGripDerivativesMatchFiniteDifferencesAlsoWhenItSlips) {
  // the moving grip's axis turned by the rotation motor, with its spring below and at its limit
  Config c;
  c.wire.segments_per_metre = 100;
  c.task.action = "linear_angular";
  for (double limit : {1.0, 2e-4}) {  // N m: never reached, and reached (the grip slips)
    c.gripper.max_torque = limit;
    WireSolver solver(WireModel::build(c));
    ASSERT_TRUE(solver.model().angular);
    WireState s = solver.initial_state();
    solver.set_angular_speed(0.5);
    drive(solver, s, -0.02, 0.2);
    EXPECT_GT(s.grip_angle, limit > 0.1 ? 0.099 : 0.0);
    expect_derivatives_match(solver, s, 5, limit > 0.1 ? "below the limit" : "slipping");
  }
}

TEST(Wire, RotationMotorTurnsTheGripAndSlipsAtItsTorqueLimit) {
  Config c;
  c.task.action = "linear_angular";
  c.grip.stiffness = 0.01;
  c.gripper.max_torque = 1e-3;  // below what bending the wire plastically takes at the grip
  WireSolver solver(WireModel::build(c));
  WireState s = solver.initial_state();
  solver.set_angular_speed(0.5);
  double peak = 0;
  for (int k = 0; k < 100; ++k) {  // 2 s: the axis is told to turn by 1 rad
    solver.step(s, 0.0);
    ASSERT_FALSE(s.blown_up);
    // the slipping spring's part of the torque (the joint's damping acts beside it)
    peak = std::max(peak, std::abs(solver.grip_load(s).torque + s.grip_viscous[1]));
    if (k == 4) { EXPECT_NEAR(s.grip_angle, 0.5 * 0.1, 1e-9); }  // below the limit: exactly the command
  }
  EXPECT_LE(peak, c.gripper.max_torque * (1 + 1e-9));
  EXPECT_GT(peak, 0.99 * c.gripper.max_torque);
  EXPECT_LT(s.grip_angle, 0.99);  // it slipped
  // the torque turns the wire's end: a grip angle with the wire straight would need no torque
  EXPECT_GT(std::abs(solver.joint_angle(s, solver.model().n)), 0.0);
  // a linear-mode model ignores the command
  Config lin;
  WireSolver fixed(WireModel::build(lin));
  WireState f = fixed.initial_state();
  fixed.set_angular_speed(0.5);
  for (int k = 0; k < 10; ++k) fixed.step(f, 0.0);
  EXPECT_EQ(f.grip_angle, 0.0);
}

TEST(Wire, CommandedGripStiffnessChangesTheTorque) {
  Config c;
  c.task.action = "linear_angular_compliance";
  auto torque_after_turn = [&](double k) {
    WireSolver solver(WireModel::build(c));
    WireState s = solver.initial_state();
    s.grip_stiffness = k;
    solver.set_angular_speed(0.5);
    for (int i = 0; i < 5; ++i) solver.step(s, 0.0);  // 0.05 rad, elastic
    return std::abs(solver.grip_load(s).torque);
  };
  const double soft = torque_after_turn(0.002), stiff = torque_after_turn(0.02);
  EXPECT_GT(stiff, 3 * soft);
  EXPECT_LT(soft, 0.002 * 0.05 * 1.001);  // at most the spring's k * angle
}

TEST(Wire, GripLoadIsTheWholeForceOfTheWireOnTheGripDampingIncluded) {
  // the first substeps of a push, where the joints' damping carries much of the moment: the
  // reported load equals minus the wire's part of the potential's gradient at the grip's node
  // (the gradient less the node's inertia and weight, and the motor's force along x)
  for (const EndMode mode : {EndMode::Motor, EndMode::Kinematic}) {
    Config c;
    WireScene scene;
    scene.end_mode = mode;
    WireSolver solver(WireModel::build(c, scene));
    const WireModel& m = solver.model();
    const int n = m.n;
    WireState s = solver.initial_state();
    const double h = c.sim.dt;
    for (int k = 0; k < 3; ++k) {
      const WireState s0 = s;
      const double command = mode == EndMode::Motor ? -0.5 * c.gripper.max_speed : s0.x[2 * n] - 2e-5;
      solver.substep(s, h, command);
      ASSERT_FALSE(s.blown_up);
      Eigen::VectorXd g;
      solver.incremental_potential(s0, h, command, s.x, &g);
      const double mass = m.mass[n] * c.sim.inertia_scale;
      const Eigen::Vector2d pred = s0.x.segment<2>(2 * n) + h * s0.v.segment<2>(2 * n);
      Eigen::Vector2d wire = g.segment<2>(2 * n);
      wire.x() -= (mass + c.gripper.mass) / (h * h) * (s.x[2 * n] - pred.x());
      wire.y() -= mass / (h * h) * (s.x[2 * n + 1] - pred.y()) + m.mass[n] * c.sim.gravity;
      const GripLoad load = solver.grip_load(s);
      const std::string what = std::string(mode == EndMode::Motor ? "motor" : "kinematic") + ", substep " +
                               std::to_string(k);
      EXPECT_NEAR(load.force.y(), -wire.y(), 1e-9 + 1e-6 * std::abs(wire.y())) << what;
      if (mode == EndMode::Kinematic) {
        EXPECT_NEAR(load.force.x(), -wire.x(), 1e-9 + 1e-6 * std::abs(wire.x())) << what;
      }
      if (k == 0) {
        EXPECT_GT(std::abs(s.grip_viscous[1]), 0.01 * std::abs(load.torque)) << what << ": no damping to check";
      }
    }
  }
}

TEST(Wire, CoilSetIsStraightenedIntoTheGripsAndLeavesResidualStress) {
  Config c;
  c.wire.coil_radius = 0.05;  // a 5 cm drum: 2 % strain at the surface, far past yield
  WireSolver solver(WireModel::build(c));
  WireState s = solver.initial_state();
  ASSERT_FALSE(s.blown_up);
  const int n = solver.model().n;
  double sag = 0, moment = 0, rest = 0;
  for (int i = 0; i <= n; ++i) sag = std::max(sag, std::abs(s.x[2 * i + 1]));
  for (int j = 1; j < n; ++j) {
    moment = std::max(moment, std::abs(solver.joint_moment(s, j)));
    rest = std::max(rest, std::abs(s.plastic[j].rest));
  }
  // held between the grips the wire cannot keep its arc: nearly straight, but plastically bent back
  // with moments locked in (a virgin wire sags by a few micrometres only)
  EXPECT_LT(sag, 2e-3);
  const double Me = solver.model().section.EI * c.material.yield_stress / (c.material.youngs_modulus * c.wire.radius);
  EXPECT_GT(moment, 0.05 * Me);
  EXPECT_GT(rest, 1e-4);
  // the wire differs from the straight one and still runs
  WireSolver plain(WireModel::build(Config{}));
  EXPECT_GT(shape_difference(s, plain.initial_state()), 1e-7);
  for (int k = 0; k < 100 && !s.blown_up; ++k) solver.step(s, -c.gripper.max_speed);
  EXPECT_FALSE(s.blown_up);
}

TEST(Wire, ImperfectionDecidesTheBucklingSide) {
  // a stress-free bow of 50 um, up or down: the pushed wire buckles to the bow's side, against
  // gravity for the upward one
  for (const double a : {5e-5, -5e-5}) {
    Config c;
    c.wire.imperfection = a;
    WireSolver solver(WireModel::build(c));
    WireState s = solver.initial_state();
    // it starts on its bow, flattened by the grips, which hold its ends level through their springs
    EXPECT_GT(mid_height(solver, s) / a, 0.3) << "imperfection " << a;
    drive(solver, s, -c.gripper.max_speed, 0.4);
    ASSERT_FALSE(s.blown_up);
    EXPECT_GT(mid_height(solver, s) * a, 0.0) << "imperfection " << a;
    EXPECT_GT(std::abs(mid_height(solver, s)), 1e-3);
  }
}

TEST(Wire, RestCurvatureIsStressFree) {
  // a wire formed and annealed to a uniform curvature, released (one end clamped, no gravity):
  // its joints carry no moment at their rest angle and it keeps that curvature exactly
  Config c;
  c.wire.rest_curvature = {4.0, 4.0};
  WireScene free;
  free.end_mode = EndMode::Free;
  free.grip_a_stiffness = std::numeric_limits<double>::infinity();
  free.gravity = false;
  WireSolver solver(WireModel::build(c, free));
  WireState s = solver.initial_state();
  ASSERT_FALSE(s.blown_up);
  for (int j = 1; j < solver.model().n; ++j) {
    EXPECT_NEAR(solver.joint_curvature(s, j), 4.0, 1e-6) << j;
    EXPECT_NEAR(solver.joint_moment(s, j), 0.0, 1e-12) << j;
  }
}
