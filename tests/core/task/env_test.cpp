#include "core/task/env.hpp"

#include <box2d/box2d.h>
#include <gtest/gtest.h>

#include <cstring>

#include "core/task/goal.hpp"

using namespace ductile;

TEST(Reward, EveryBranchOfEquationFive) {
  TaskDef t;
  EXPECT_DOUBLE_EQ(shape_reward(0.5, 0.3, t), -0.5);           // L >= threshold: -L
  EXPECT_DOUBLE_EQ(shape_reward(0.06, 0.0, t), -0.06);         // the threshold itself counts as not reached
  EXPECT_DOUBLE_EQ(shape_reward(0.059, 0.25, t), 1.5 - 0.25);  // below: r_max - |a|
  EXPECT_DOUBLE_EQ(shape_reward(0.0, -0.75, t), 1.5 - 0.75);
  EXPECT_DOUBLE_EQ(shape_reward(7.0, 0.0, t), -1.5);  // clipped below
  t.reward_max = 3.0;
  EXPECT_DOUBLE_EQ(shape_reward(0.0, 0.0, t), 1.5);  // clipped above
}

TEST(Reward, ThePrecisionTermFallsLinearlyInsideTheThresholdOnly) {
  TaskDef t;
  t.precision = 0.5;
  EXPECT_DOUBLE_EQ(shape_reward(0.0, 0.0, t), 1.5);                  // on the goal: r_max
  EXPECT_DOUBLE_EQ(shape_reward(0.03, 0.0, t), 1.5 - 0.25);          // half the threshold: half the term
  EXPECT_DOUBLE_EQ(shape_reward(0.045, 0.2, t), 1.5 - 0.2 - 0.375);  // beside the action's term
  EXPECT_DOUBLE_EQ(shape_reward(0.06, 0.0, t), -0.06);               // outside: eq. (5) unchanged
  EXPECT_DOUBLE_EQ(shape_reward(0.5, 0.0, t), -0.5);
  // it is the environment's reward, and so what relabelling and compute_reward use
  Config c;
  c.task.precision = 0.5;
  EXPECT_DOUBLE_EQ(task_reward({0.01, 0.0}, {0.0, 0.0}, 0.0, false, c.task), 1.5 - 0.5 * 0.01 / 0.06);
}

TEST(Env, ObservationLayoutAndStraightWire) {
  const Config c;
  WireEnv env(c, {});
  const Eigen::VectorXd o = env.reset(0);
  ASSERT_EQ(env.observation_size(), c.task.tracked_points - 2 + 6);
  ASSERT_EQ(o.size(), env.observation_size());
  for (int i = 0; i < c.task.tracked_points - 2; ++i) EXPECT_LT(std::abs(o[i]), 1e-3);  // sag only
  EXPECT_EQ(o[o.size() - 4], 0.0);                                                      // F_z
  EXPECT_TRUE(o.allFinite());
}

TEST(Env, StepReturnsRewardOfTheDistanceAndTruncatesAtTheTimeLimit) {
  Config c;
  c.task.episode_steps = 30;
  WireEnv env(c, std::vector<double>(c.task.tracked_points - 2, 0.5));
  env.reset(0);
  Eigen::VectorXd a(1);
  a << -1.0;
  StepResult r;
  for (int k = 0; k < 30; ++k) {
    r = env.step(a);
    EXPECT_EQ(r.truncated, k == 29);
    EXPECT_FALSE(r.terminated);
    EXPECT_DOUBLE_EQ(r.reward, shape_reward(r.info.distance, -1.0, c.task));
    EXPECT_DOUBLE_EQ(r.info.distance, curvature_distance(observed_curvature(env.model(), env.state()), env.goal()));
  }
  EXPECT_LT(r.info.gripper_position, c.wire.length - 0.01);
  EXPECT_GT(r.info.max_plastic_rotation, 0.0);
}

TEST(Env, ReachingTheGoalAndHoldingStillEarnsRMax) {
  Config c;
  const Goal g = make_sine_goal(c, {0.02, 8.0, 3.0});
  WireEnv env(c, g.curvature);
  env.reset(0);
  Eigen::VectorXd a(1);
  for (double act : g.actions) {
    a << act;
    env.step(a);
  }
  EXPECT_LT(env.distance(), 1e-12) << "replaying the goal's actions reproduces its curvature";
  a << 0.0;
  const StepResult r = env.step(a);
  EXPECT_DOUBLE_EQ(r.reward, c.task.reward_max);
}

TEST(Env, SnapshotRestoreGivesBitIdenticalTrajectories) {
  const Config c;
  WireEnv env(c, {});
  env.reset(0);
  Eigen::VectorXd a(1);
  for (int k = 0; k < 40; ++k) {
    a << (k < 25 ? -0.8 : 0.3);
    env.step(a);
  }
  const auto snap = env.snapshot();
  std::vector<Eigen::VectorXd> first, second;
  for (int pass = 0; pass < 2; ++pass) {
    env.restore(snap);
    for (int k = 0; k < 60; ++k) {
      a << std::sin(0.1 * k);
      (pass ? second : first).push_back(env.step(a).observation);
    }
  }
  for (size_t i = 0; i < first.size(); ++i)
    ASSERT_EQ(0, std::memcmp(first[i].data(), second[i].data(), sizeof(double) * first[i].size())) << i;
}

TEST(Env, SavedStateRestoresIntoAFreshEnvironment) {
  const Config c;
  WireEnv a(c, {}), b(c, {});
  a.reset(0);
  b.reset(0);
  Eigen::VectorXd act(1);
  act << -0.7;
  for (int k = 0; k < 30; ++k) a.step(act);
  b.load_state(a.save_state());
  for (int k = 0; k < 20; ++k) {
    act << std::cos(0.3 * k);
    const StepResult ra = a.step(act), rb = b.step(act);
    ASSERT_EQ(0, std::memcmp(ra.observation.data(), rb.observation.data(), sizeof(double) * ra.observation.size()));
    ASSERT_EQ(ra.reward, rb.reward);
  }
  EXPECT_THROW(b.load_state({1.0, 2.0}), std::invalid_argument);
}

TEST(Env, BlowUpTerminatesWithThePenaltyAndNoNaN) {
  // a tolerance no Newton iteration can reach with one iteration allowed forces a failure
  Config c;
  c.sim.max_iterations = 1;
  c.sim.tolerance = 1e-14;
  WireEnv env(c, {});
  env.reset(0);
  Eigen::VectorXd a(1);
  a << -1.0;
  StepResult r;
  bool flagged = false;
  for (int k = 0; k < 50 && !flagged; ++k) {
    r = env.step(a);
    ASSERT_TRUE(r.observation.allFinite());
    flagged = r.info.blowup;
  }
  EXPECT_TRUE(flagged);
  EXPECT_TRUE(r.terminated);  // nothing to bootstrap from
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.reward, -c.task.blowup_penalty);
}

TEST(Env, RejectsBadActionsAndGoals) {
  const Config c;
  EXPECT_THROW(WireEnv(c, std::vector<double>(3, 0.0)), std::invalid_argument);
  WireEnv env(c, {});
  Eigen::VectorXd a(1);
  a << NAN;
  EXPECT_THROW(env.step(a), std::invalid_argument);
  EXPECT_THROW(env.step(Eigen::VectorXd::Zero(2)), std::invalid_argument);
}

TEST(Env, Box2DChainMirrorsTheJointAngles) {
  const Config c;
  WireEnv env(c, {});
  env.reset(0);
  Eigen::VectorXd a(1);
  a << -1.0;
  for (int k = 0; k < 30; ++k) env.step(a);
  Box2DChain& chain = env.chain();
  ASSERT_EQ(chain.num_segments(), env.model().n);
  for (int j = 0; j <= env.model().n; ++j)
    EXPECT_NEAR(chain.joint(j)->GetJointAngle(), env.solver().joint_angle(env.state(), j), 2e-5) << j;
  EXPECT_NEAR(chain.axis()->GetJointTranslation() / Box2DScale::length,
              env.state().x[2 * env.model().n] - c.wire.length, 1e-6);
}

TEST(Env, ActionModesSizeTheActionAndTheObservation) {
  Config c;
  c.wire.segments_per_metre = 300;
  const int n = c.task.tracked_points - 2;
  for (const auto& [mode, d] : {std::pair{"linear", 1}, {"linear_angular", 2}, {"linear_angular_compliance", 3}}) {
    c.task.action = mode;
    c.task.mode = "paper";
    WireEnv env(c, {});
    EXPECT_EQ(env.action_size(), d) << mode;
    EXPECT_EQ(env.observation_size(), n + 6 + d - 1) << mode;
    EXPECT_THROW(env.step(Eigen::VectorXd::Zero(d + 1)), std::invalid_argument);
    c.task.mode = "goal_conditioned";
    WireEnv gc(c, {});
    EXPECT_EQ(gc.goal_offset(), n + 6 + d - 1) << mode;
    EXPECT_EQ(gc.observation_size(), 2 * n + 6 + d - 1) << mode;
  }
  // turning the grip: the observed angle follows the command, the reward counts the largest speed
  c.task.mode = "paper";
  c.task.action = "linear_angular_compliance";
  WireEnv env(c, {});
  Eigen::VectorXd a(3);
  a << 0.0, 1.0, 0.0;
  StepResult r;
  for (int k = 0; k < 3; ++k) r = env.step(a);
  EXPECT_NEAR(r.observation[n + 6], 3 * c.gripper.max_angular_speed * c.sim.dt * c.sim.action_repeat, 1e-12);
  EXPECT_NEAR(r.observation[n + 7], 0.0, 1e-12);  // a2 = 0: the range's geometric mean
  EXPECT_NEAR(env.commanded_stiffness(0.0), std::sqrt(0.002 * 0.05), 1e-15);
  EXPECT_NEAR(env.stiffness_action(env.commanded_stiffness(0.37)), 0.37, 1e-12);
  EXPECT_EQ(r.reward, shape_reward(r.info.distance, 1.0, c.task));
  // a saved state restores the grip's angle and commanded stiffness
  a << -0.5, 0.3, 0.8;
  env.step(a);
  WireEnv other(c, {});
  other.load_state(env.save_state());
  EXPECT_EQ(other.state().grip_angle, env.state().grip_angle);
  EXPECT_EQ(other.state().grip_stiffness, env.state().grip_stiffness);
  EXPECT_EQ(other.step(a).observation, env.step(a).observation);
}

// task.history: the observation is the present one of a run without history, then the last k
// steps' present observations and commanded (clipped) actions, newest first (at the start: the
// first observation and zero actions), then the goal; the dynamics, noise and rewards are untouched
// and a saved state carries the history
TEST(Env, HistoryHoldsTheLastStepsObservationsAndActionsNewestFirst) {
  Config c;
  c.wire.segments_per_metre = 300;
  c.task.mode = "goal_conditioned";
  c.task.observation = "planar";
  c.task.episode_steps = 30;
  c.task.action_noise = 0.3;
  c.task.tracker_noise = 2e-4;
  c.domain.randomize = true;
  for (const auto& [mode, d] : {std::pair{"linear", 1}, {"linear_angular_compliance", 3}}) {
    c.task.action = mode;
    c.task.history = 0;
    WireEnv plain(c, {});
    const int k = 3, n = c.task.tracked_points - 2, p = n + 4 + d - 1, b = p + d;
    c.task.history = k;
    WireEnv env(c, {});
    ASSERT_EQ(env.present_size(), p) << mode;
    ASSERT_EQ(env.observation_size(), p + k * b + n) << mode;
    ASSERT_EQ(env.goal_offset(), p + k * b) << mode;
    std::vector<Eigen::VectorXd> seen{plain.reset(11)}, acts;
    Eigen::VectorXd o = env.reset(11);
    const auto expect_layout = [&](const Eigen::VectorXd& obs, int t) {
      ASSERT_EQ(obs.size(), env.observation_size());
      EXPECT_EQ(obs.head(p), seen[t].head(p)) << mode << " step " << t;
      for (int j = 0; j < k; ++j) {
        const int s = std::max(t - 1 - j, 0);
        EXPECT_EQ(obs.segment(p + j * b, p), seen[s].head(p)) << mode << " step " << t << " slot " << j;
        const Eigen::VectorXd a = t - 1 - j >= 0 ? acts[t - 1 - j] : Eigen::VectorXd::Zero(d);
        EXPECT_EQ(obs.segment(p + j * b + p, d), a) << mode << " step " << t << " slot " << j;
      }
      EXPECT_EQ(obs.tail(n), seen[t].tail(n)) << mode << " step " << t;  // the goal
    };
    expect_layout(o, 0);
    std::vector<double> saved;
    for (int t = 1; t <= 8; ++t) {
      Eigen::VectorXd a = Eigen::VectorXd::Constant(d, t < 5 ? -1.7 : 0.4 - 0.1 * t);  // -1.7: clipped
      const StepResult r0 = plain.step(a), r = env.step(a);
      seen.push_back(r0.observation);
      acts.push_back(a.cwiseMax(-1.0).cwiseMin(1.0));
      expect_layout(r.observation, t);
      EXPECT_EQ(r.reward, r0.reward) << mode;
      EXPECT_EQ(r.info.achieved, r0.info.achieved) << mode;
      if (t == 4) saved = env.save_state();
    }
    // a fresh environment loaded with the state at step 4 has its history and goes on as this
    // one went on (the noise is counted by step: the same draws)
    WireEnv again(c, {});
    again.reset(99);
    again.load_state(saved);
    expect_layout(again.observation(), 4);
    for (int t = 5; t <= 8; ++t) {
      const Eigen::VectorXd a = Eigen::VectorXd::Constant(d, 0.4 - 0.1 * t);
      expect_layout(again.step(a).observation, t);
    }
  }
}

TEST(WireEnv, StrainPastTheLimitIsFlaggedFromThatStepOn) {
  // the paper's push reaches a few percent; a limit below that flags the steps after it is passed
  Config c;
  c.material.strain_limit = 0.01;
  WireEnv env(c, {});
  env.reset(0);
  Eigen::VectorXd a(1);
  a[0] = -1.0;
  int first = -1;
  double peak = 0;
  for (int k = 0; k < 150; ++k) {
    const StepResult r = env.step(a);
    EXPECT_GE(r.info.peak_strain, peak);  // a running maximum
    peak = r.info.peak_strain;
    EXPECT_EQ(r.info.strain_limit, peak > 0.01);
    if (r.info.strain_limit && first < 0) first = k;
  }
  EXPECT_GT(first, 0) << "never flagged";
  // at the default limit the same push is not flagged
  WireEnv plain(Config{}, {});
  plain.reset(0);
  for (int k = 0; k < 150; ++k) EXPECT_FALSE(plain.step(a).info.strain_limit);
}

TEST(WireEnv, PushPullCyclesHardenWithCyclicHardening) {
  // 40 cycles of 12 steps in and 12 out at full speed: the peak push force of cycle 40 is at
  // least 2 % above cycle 5's with cyclic hardening, and the same without (Masing)
  auto peaks = [](double Q) {
    Config c;
    c.material.cyclic_saturation = Q;
    c.task.episode_steps = 960;
    WireEnv env(c, {});
    env.reset(0);
    std::vector<double> out;
    Eigen::VectorXd a(1);
    for (int cyc = 0; cyc < 40; ++cyc) {
      double peak = 0;
      for (int k = 0; k < 24; ++k) {
        a[0] = k < 12 ? -1.0 : 1.0;
        const StepResult r = env.step(a);
        if (k < 12) peak = std::max(peak, std::abs(r.info.grip_force.x()));
      }
      out.push_back(peak);
    }
    return out;
  };
  const auto on = peaks(0.3), off = peaks(0.0);
  EXPECT_GT(on[39], 1.02 * on[4]);
  EXPECT_NEAR(off[39], off[4], 1e-3 * off[4]);
}
