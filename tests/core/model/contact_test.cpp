#include "core/model/contact.hpp"

#include "core/task/env.hpp"
#include "core/model/wire.hpp"
#include "tests/core/model/potential_check.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace ductile;

namespace {

// a pin below the middle of the wire that the sagging, pushed wire comes to rest on
Config pinned_config(double friction = 0.3) {
  Config c;
  c.scene.pins = {0.05, -0.006, 0.003, friction};
  return c;
}

// the contact part's derivatives against central differences (potential_check.hpp), with the
// potential without the scene's obstacles taken off
void expect_potential_derivatives(const Config& with, const WireState& s, double scale, double eps,
                                  const std::string& what) {
  Config without = with;
  without.scene = SceneDef{};
  without.scene.self_contact = with.scene.self_contact;
  expect_part_derivatives(with, without, s, scale, eps, what);
}

// the contact part of the potential: the potential with the scene minus the one without it
double contact_part(const Config& with, const WireState& s, const Eigen::VectorXd& x) {
  Config without = with;
  without.scene = SceneDef{};
  WireSolver a(WireModel::build(with)), b(WireModel::build(without));
  return a.incremental_potential(s, 0.01, -0.01, x) - b.incremental_potential(s, 0.01, -0.01, x);
}

}  // namespace

TEST(Contact, PairGapDerivativesMatchFiniteDifferences) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int interior = 0, ends = 0;
  for (int trial = 0; trial < 600; ++trial) {
    ContactPair p;
    p.kind = trial % 3 == 0   ? ContactPair::Kind::PointSegment
             : trial % 3 == 1 ? ContactPair::Kind::NodeEdge
                              : ContactPair::Kind::NodeSegment;  // node 1 against segment 3-4
    p.wire = 1;
    p.segment = 3;
    p.rho = 0.1;
    p.a = {u(rng), u(rng)};
    p.b = {u(rng), u(rng)};
    Eigen::VectorXd x(10);
    for (int i = 0; i < 10; ++i) x[i] = 2 * u(rng);
    Vector6d g;
    Matrix6d H;
    const double d = pair_gap(p, x, &g, &H);
    // the independent value: the closest point by dense sampling of the segment
    const Eigen::Vector2d A(x[2], x[3]), B(x[4], x[5]), S0(x[6], x[7]), S1(x[8], x[9]);
    Eigen::Vector2d o, from, to;  // the point and the segment
    switch (p.kind) {
      case ContactPair::Kind::PointSegment: o = p.a, from = A, to = B; break;
      case ContactPair::Kind::NodeEdge: o = A, from = p.a, to = p.b; break;
      default: o = A, from = S0, to = S1;
    }
    double best = 1e300;
    for (int k = 0; k <= 20000; ++k) best = std::min(best, (from + k / 20000.0 * (to - from) - o).norm());
    EXPECT_NEAR(d, best - p.rho, 1e-6) << trial;
    int nodes[3];
    const int m = p.nodes(nodes);
    const double eps = 1e-6;
    for (int i = 0; i < 2 * m; ++i) {
      const int dof = 2 * nodes[i / 2] + i % 2;
      Eigen::VectorXd xp = x, xm = x;
      xp[dof] += eps;
      xm[dof] -= eps;
      Vector6d gp, gm;
      const double fd = (pair_gap(p, xp, &gp) - pair_gap(p, xm, &gm)) / (2 * eps);
      EXPECT_NEAR(g[i], fd, 1e-6) << trial << " dof " << i;
      for (int j = 0; j < 2 * m; ++j)
        EXPECT_NEAR(H(j, i), (gp[j] - gm[j]) / (2 * eps), 1e-4 * (1 + H.topLeftCorner(2 * m, 2 * m).norm())) << trial;
    }
    const double t = (o - from).dot(to - from) / (to - from).squaredNorm();
    (t > 0 && t < 1 ? interior : ends)++;
  }
  EXPECT_GT(interior, 80);  // both regions of the distance were exercised, for all three kinds
  EXPECT_GT(ends, 80);
}

TEST(Contact, BarrierIsSmoothAtItsReachAndItsDerivativesMatch) {
  const Barrier b{1e-5, 1e5};
  EXPECT_EQ(b.value(1e-5), 0.0);
  EXPECT_EQ(b.value(2e-5), 0.0);
  EXPECT_TRUE(std::isinf(b.value(0.0)));
  EXPECT_TRUE(std::isinf(b.value(-1e-6)));
  // C2 at dhat: value, slope and curvature tend to 0 (as delta^3, delta^2 and delta at
  // d = dhat (1 - delta)), against their size at dhat / 2
  const double near = 1e-5 * (1 - 1e-4);
  EXPECT_LT(b.value(near), 1e-9 * b.value(5e-6));
  EXPECT_LT(std::abs(b.d1(near)), 1e-6 * std::abs(b.d1(5e-6)));
  EXPECT_LT(std::abs(b.d2(near)), 1e-3 * b.d2(5e-6));
  for (double d : {1e-8, 1e-7, 1e-6, 3e-6, 9e-6}) {
    const double e = 1e-4 * d;
    EXPECT_NEAR(b.d1(d), (b.value(d + e) - b.value(d - e)) / (2 * e), 1e-6 * std::abs(b.d1(d))) << d;
    EXPECT_NEAR(b.d2(d), (b.d1(d + e) - b.d1(d - e)) / (2 * e), 1e-6 * std::abs(b.d2(d))) << d;
    EXPECT_LT(b.d1(d), 0.0);  // repulsive
    EXPECT_GT(b.d2(d), 0.0);  // convex
  }
  // the closed form written out: kappa (d - dhat)^2 ln(dhat / d)
  EXPECT_NEAR(b.value(2e-6), 1e5 * 8e-6 * 8e-6 * std::log(5.0), 1e-18);
  const FrictionSmoothing f{1e-6};
  EXPECT_DOUBLE_EQ(f.value(3e-6), 3e-6);
  EXPECT_DOUBLE_EQ(f.d1(-3e-6), -1.0);
  EXPECT_NEAR(f.value(1e-6), 1e-6, 1e-20);  // continuous at eps
  EXPECT_NEAR(f.d1(1e-6), 1.0, 1e-12);      // C1 at eps
  for (double u : {-9e-7, -3e-7, 1e-8, 5e-7}) {
    const double e = 1e-10;
    EXPECT_NEAR(f.d1(u), (f.value(u + e) - f.value(u - e)) / (2 * e), 1e-6);
    EXPECT_NEAR(f.d2(u), (f.d1(u + e) - f.d1(u - e)) / (2 * e), 1e-3 * f.d2(u));
  }
}

TEST(Contact, IncrementalPotentialDerivativesMatchWithPinsBoxesTheFloorAndFriction) {
  // a pin, a box and the table all in contact, friction in its sticking and its sliding range
  for (double friction_speed : {1e-4, 1e-6}) {
    Config c;
    c.scene.pins = {0.03, -0.0045, 0.002, 0.4};
    c.scene.boxes = {0.07, -0.0045, 0.004, 0.002, 0.3, 0.5};
    c.scene.floor = true;
    c.scene.floor_height = -0.012;
    c.scene.friction_speed = friction_speed;
    WireSolver solver(WireModel::build(c));
    // push; check where the pin and the box touch at once (early), then the pin and the table
    WireState s = solver.initial_state();
    bool box_checked = false, floor_checked = false;
    for (int k = 0; k < 200 && !(box_checked && floor_checked) && !s.blown_up; ++k) {
      solver.step(s, -c.gripper.max_speed);
      auto touching = [&](int o) { return s.contacts[o].pairs > 0; };
      bool& done = touching(1) ? box_checked : floor_checked;
      if (done || !touching(0) || !(touching(1) || touching(2))) continue;
      done = true;
      double gap = 1e300;
      for (const ContactForce& f : s.contacts) gap = std::min(gap, f.gap);
      // perturbations well inside the smallest gap; difference steps well inside the friction's
      // smoothing width friction_speed h (its second derivative has kinks at 0 and there)
      const double fd = std::min(1e-4 * gap, 1e-3 * friction_speed * 0.01);
      expect_potential_derivatives(c, s, 0.02 * gap, fd,
                                   std::string(touching(1) ? "pin and box" : "pin and table") + ", friction speed " +
                                       std::to_string(friction_speed));
      // and the contact part is really there: positive, and no mere rounding
      EXPECT_GT(contact_part(c, s, s.x), 1e-12);
    }
    ASSERT_FALSE(s.blown_up);
    EXPECT_TRUE(box_checked) << "the pin and the box never touched at once";
    EXPECT_TRUE(floor_checked) << "the pin and the table never touched at once";
  }
}

TEST(Contact, AnObstacleFarAwayChangesNothing) {
  Config c;
  const Config far = [&] {
    Config f = c;
    f.scene.pins = {0.05, 0.5, 0.01, 0.5};  // half a metre above
    f.scene.boxes = {0.05, -0.5, 0.01, 0.01, 0.0, 0.5};
    return f;
  }();
  WireEnv a(c, {}), b(far, {});
  for (int k = 0; k < 200; ++k) {
    Eigen::VectorXd act(1);
    act[0] = k < 60 ? -1.0 : (k < 120 ? 0.7 : 0.0);
    const StepResult ra = a.step(act), rb = b.step(act);
    ASSERT_EQ(ra.observation, rb.observation) << "step " << k;
  }
  EXPECT_EQ(a.state().x, b.state().x);
  ASSERT_EQ(b.state().contacts.size(), 2u);
  EXPECT_EQ(b.state().contacts[0].pairs, 0);
  EXPECT_GT(b.state().contacts[0].gap, 0.4);
}

TEST(Contact, RunsAreDeterministicAndSnapshotsRestoreExactly) {
  const Config c = pinned_config();
  auto run = [&](WireEnv& env, int from, int to) {
    for (int k = from; k < to; ++k) {
      Eigen::VectorXd act(1);
      act[0] = std::sin(0.05 * k);
      env.step(act);
    }
  };
  WireEnv a(c, {}), b(c, {});
  run(a, 0, 150);
  run(b, 0, 80);
  const WireEnv::Snapshot snap = b.snapshot();
  run(b, 80, 150);
  EXPECT_EQ(a.state().x, b.state().x);
  ASSERT_FALSE(a.state().contacts.empty());
  EXPECT_EQ(a.state().contacts[0].normal, b.state().contacts[0].normal);
  b.restore(snap);
  run(b, 80, 150);
  EXPECT_EQ(a.state().x, b.state().x);
  EXPECT_EQ(a.state().contacts[0].friction, b.state().contacts[0].friction);
  // and through the flattened state of checkpoints
  WireEnv d(c, {});
  run(d, 0, 80);
  const std::vector<double> flat = d.save_state();
  WireEnv e(c, {});
  e.load_state(flat);
  run(e, 80, 150);
  EXPECT_EQ(a.state().x, e.state().x);
}

TEST(Contact, BadObstaclesAreRefusedNamingTheKey) {
  auto refusal = [](const std::string& set) {
    try {
      resolve_config(std::string(), {set});
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refusal("scene.pins=[0.05, -0.01, 0.002, 0.3]"), "accepted");
  EXPECT_NE(refusal("scene.pins=[0.05, -0.01, -0.002, 0.3]").find("scene.pins[2]"), std::string::npos);
  EXPECT_NE(refusal("scene.pins=[0.05, -0.01, 0.002]").find("4 per pin"), std::string::npos);
  EXPECT_NE(refusal("scene.pins=[0.05, nan, 0.002, 0.3]").find("scene.pins"), std::string::npos);
  EXPECT_NE(refusal("scene.pins=[0.05, -0.01, 0.002, -1]").find("scene.pins[3]"), std::string::npos);
  EXPECT_NE(refusal("scene.pins=[0.05, -0.01, 0.002, 0.3, 0.05, 0.001, 0.001, 0.3]").find("scene.pins[4]"),
            std::string::npos);  // the second pin touches the wire
  EXPECT_NE(refusal("scene.pins=[0.05, -0.01, 0.002, 0.3, 0.05, 0.001, 0.001, 0.3]").find("overlaps"),
            std::string::npos);
  EXPECT_NE(refusal("scene.boxes=[0.05, 0.0, 0.01, 0.01, 0, 0.3]").find("scene.boxes[0]"), std::string::npos);
  // a thin box the straight wire passes through between two nodes (50 um from each)
  EXPECT_NE(refusal("scene.boxes=[0.0505, 0.0, 1e-4, 5e-3, 0, 0.3]").find("overlaps"), std::string::npos);
  EXPECT_NE(refusal("scene.boxes=[0.05, -0.05, 0.0, 0.01, 0, 0.3]").find("scene.boxes[2]"), std::string::npos);
  EXPECT_NE(refusal("scene.floor_height=0.0").find("accepted"), std::string::npos);  // no floor, no check
  EXPECT_NE(refusal("scene.floor=true").find("accepted"), std::string::npos);
  Config c;
  c.scene.floor = true;
  c.scene.floor_height = -0.0002;
  EXPECT_THROW(validate(c), ConfigError);
  EXPECT_NE(refusal("scene.contact_distance=1e-3").find("scene.contact_distance"), std::string::npos);
}

TEST(Contact, Box2DBroadPhaseFindsEveryObstacleNearASegment) {
  Config c;
  c.scene.pins = {0.02, 0.01, 0.002, 0.1, 0.05, -0.02, 0.005, 0.1, 0.08, 0.004, 0.001, 0.1};
  c.scene.boxes = {0.04, 0.03, 0.01, 0.004, 0.5, 0.2};
  c.scene.floor = true;
  const std::vector<Obstacle> obs = scene_obstacles(c);
  ContactWorld world(obs);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.04, 0.12);
  int found = 0;
  for (int trial = 0; trial < 8000; ++trial) {
    const Eigen::Vector2d a(u(rng), u(rng) * 0.5), b = a + Eigen::Vector2d(0.004 * (u(rng) - 0.04), 0.004 * u(rng));
    std::vector<int> hits;
    world.query(a.cwiseMin(b) - Eigen::Vector2d::Constant(1e-3), a.cwiseMax(b) + Eigen::Vector2d::Constant(1e-3), hits);
    Eigen::VectorXd x(4);
    x << a, b;
    for (size_t k = 0; k < obs.size(); ++k) {
      const double gap = wire_gap(obs[k], Eigen::Vector2d::Zero(), x, 0.0);
      const bool hit = std::find(hits.begin(), hits.end(), static_cast<int>(k)) != hits.end();
      if (gap < 1e-3) {
        EXPECT_TRUE(hit) << "trial " << trial << ": obstacle " << k << " at " << gap << " m was not reported";
        ++found;
      }
      // Box2D's narrow phase agrees with the double-precision gap (single precision, cm units)
      if (hit && gap > 0) { EXPECT_NEAR(world.box2d_gap(a, b, 0.0, static_cast<int>(k)), gap, 2e-6) << trial; }
    }
  }
  EXPECT_GT(found, 100);
}

TEST(Contact, RandomActionsWithPinsNeitherBlowUpNorPenetrate) {
  // CI runs 2,000 control steps; DUCTILE_CONTACT_STEPS=100000 is the long run of docs/physics.md
  const char* env_steps = std::getenv("DUCTILE_CONTACT_STEPS");
  const int steps = env_steps ? std::atoi(env_steps) : 2000;
  Config c;
  c.scene.pins = {0.03, -0.007, 0.0015, 0.3, 0.05, 0.006, 0.0015, 0.3, 0.07, -0.007, 0.0015, 0.3};
  c.task.episode_steps = 250;
  WireEnv env(c, {});
  ContactWorld b2(env.model().obstacles);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  double min_gap = 1e300, min_box2d = 1e300;
  int touching_steps = 0, episodes = 0;
  for (int k = 0; k < steps; ++k) {
    Eigen::VectorXd a(1);
    a[0] = u(rng);
    const StepResult r = env.step(a);
    ASSERT_FALSE(r.info.blowup) << "step " << k << ": " << blowup_name(r.info.blowup_kind);
    bool touching = false;
    for (size_t o = 0; o < r.info.contacts.size(); ++o) {
      min_gap = std::min(min_gap, r.info.contacts[o].gap);
      touching = touching || r.info.contacts[o].pairs > 0;
      if (k % 10 == 0)
        min_box2d = std::min(min_box2d, b2.box2d_wire_gap(env.state().x, c.wire.radius, static_cast<int>(o)));
    }
    touching_steps += touching;
    if (r.truncated) {
      env.reset(0);
      ++episodes;
    }
  }
  EXPECT_GT(min_gap, 0.0);
  EXPECT_GT(min_box2d, -0.01 * c.wire.radius);  // Box2D's own measure: no penetration beyond 1 % of r
  EXPECT_GT(touching_steps, steps / 10) << "the pins must be in play";
  RecordProperty("min_gap", std::to_string(min_gap));
  RecordProperty("touching_steps", touching_steps);
  std::printf("%d steps, %d episodes: %d steps touching, smallest gap %.3g m (Box2D %.3g m)\n", steps, episodes,
              touching_steps, min_gap, min_box2d);
}

TEST(Contact, AnObstacleMovedAcrossTheWireNeverPassesThroughIt) {
  // a pin 2 mm below the middle of the wire moved 5 mm up: at once, the move is refused (the
  // substep splits it down to 1/256 and the wire, 7 um away, cannot give way in time); 0.1 mm a
  // step, it pushes the wire up
  Config c;
  c.sim.gravity = 0;
  c.scene.pins = {0.05, -0.002, 0.001, 0.0};
  WireSolver solver(WireModel::build(c));
  const int mid = solver.model().n / 2;
  WireState s = solver.initial_state();
  solver.set_obstacle_offset(0, {0.0, 0.005});
  solver.step(s, 0.0);
  EXPECT_TRUE(s.blown_up);
  EXPECT_EQ(s.blowup, BlowUp::NotConverged);
  EXPECT_LT(std::abs(s.x[2 * mid + 1]), 1e-9) << "the refused move left the wire where it was";
  WireSolver slow(WireModel::build(c));
  s = slow.initial_state();
  for (int k = 1; k <= 50; ++k) {
    slow.set_obstacle_offset(0, {0.0, 1e-4 * k});
    slow.step(s, 0.0);
  }
  ASSERT_FALSE(s.blown_up) << blowup_name(s.blowup);
  EXPECT_GT(s.x[2 * mid + 1], 0.003 + 0.001 - 1e-4) << "the wire rides on the pin's top";
  ASSERT_EQ(s.contacts.size(), 1u);
  EXPECT_GT(s.contacts[0].gap, 0.0);
  EXPECT_GT(s.contacts[0].pairs, 0);
  // a wire crossing a box between its nodes is a penetration, not a positive gap
  Obstacle box = scene_obstacles([] {
    Config b;
    b.scene.boxes = {0.5, 0.5, 1e-4, 5e-3, 0.0, 0.3};
    return b;
  }())[0];
  Eigen::VectorXd x(4);
  x << 0.4995, 0.5, 0.5005, 0.5;  // one segment straight through, its nodes 0.4 mm outside
  EXPECT_LT(wire_gap(box, Eigen::Vector2d::Zero(), x, 1e-5), 0.0);
  ContactWorld w({box});
  EXPECT_LT(w.box2d_wire_gap(x, 1e-5, 0), 0.0);
}
