#include "core/task/baseline.hpp"

#include <gtest/gtest.h>

#include "core/task/env.hpp"
#include "core/task/goal.hpp"
#include "core/model/wire.hpp"

using namespace ductile;

namespace {

// the sine goals of the physics issue's ranges: amplitudes 10-40 mm, periods 4-16 s, durations P/4-P
std::vector<SineSpec> sine_grid() {
  std::vector<SineSpec> out;
  for (double A : {0.01, 0.02, 0.03, 0.04})
    for (double P : {4.0, 8.0, 16.0})
      for (double f : {0.25, 0.375, 0.5, 0.75, 1.0}) out.push_back({A, P, f * P});
  return out;
}

double peak_strain(const WireState& s) {
  double p = 0;
  for (const auto& j : s.plastic) p = std::max(p, j.peak_strain);
  return p;
}

}  // namespace

TEST(Baseline, PushFamilyContainsThePushItself) {
  // a goal made by a monotone push is found again at distance ~0 with the same speed and length
  const Config c;
  const std::vector<Push> family = monotone_pushes(c, {1.0, 0.5});
  ASSERT_GT(family.size(), 50u);
  WireEnv env(c, {});
  Eigen::VectorXd a(1);
  a << -0.5;
  for (int k = 0; k < 30; ++k) env.step(a);
  a << 0.0;
  for (int k = 0; k < 3; ++k) env.step(a);
  const NearestPush n = nearest_push(family, observed_curvature(env.model(), env.state()));
  EXPECT_LT(n.distance, 1e-9);
  EXPECT_EQ(n.push.speed, 0.5);
  EXPECT_EQ(n.push.steps, 30);
}

TEST(Baseline, NoMonotonePushReachesTheDefaultGoal) {
  // the default goal needs the paper's manoeuvre: past the goal and back
  const Config c;
  const Goal g = make_sine_goal(c, parse_sine(kDefaultSine));
  const NearestPush n = nearest_push(monotone_pushes(c, default_push_speeds()), g.curvature);
  EXPECT_GT(n.distance, c.task.threshold) << "speed " << n.push.speed << ", " << n.push.steps << " steps";
}

TEST(Baseline, SineGoalsAreMoreThanOnePushDepth) {
  // at least one sine goal in the ranges is more than 0.1 (in L) from every monotone push, and
  // every goal stays below 15 % outer-fibre strain (annealed aluminium breaks at 35-45 %)
  const Config c;
  const std::vector<Push> family = monotone_pushes(c, default_push_speeds());
  double farthest = 0, worst_strain = 0;
  for (const SineSpec& s : sine_grid()) {
    WireState end;
    const Goal g = make_sine_goal(c, s, &end);
    farthest = std::max(farthest, nearest_push(family, g.curvature).distance);
    worst_strain = std::max(worst_strain, peak_strain(end));
    EXPECT_LT(peak_strain(end), 0.15) << s.amplitude << "," << s.period << "," << s.duration;
  }
  EXPECT_GT(farthest, 0.1);
  EXPECT_GT(worst_strain, 0.01);  // the goals are plastic, not elastic
}

TEST(Baseline, TwoPhaseActionsHaveTheirLengths) {
  const std::vector<double> a = two_phase_actions({2.5, 1.25}, 7);
  const std::vector<double> expect = {-1, -1, -0.5, 1, 0.25, 0, 0};
  EXPECT_EQ(a, expect);
  EXPECT_EQ(two_phase_actions({3, 0}, 2), (std::vector<double>{-1, -1}));
}

TEST(Baseline, TwoPhaseSearchFindsAKnownScript) {
  // goals made by a two-phase script, one on the grid and one between its points, are found again
  Config c;
  c.wire.segments_per_metre = 500;
  c.task.episode_steps = 200;
  const std::vector<TwoPhaseShape> grid = two_phase_grid(c);
  ASSERT_GT(grid.size(), 500u);
  for (const TwoPhase known : {TwoPhase{30, 12}, TwoPhase{41.3, 17.6}}) {
    WireEnv env(c, {});
    Eigen::VectorXd a(1);
    for (double v : two_phase_actions(known, static_cast<int>(std::ceil(known.push) + std::ceil(known.pull)) + 3)) {
      a[0] = v;
      env.step(a);
    }
    const std::vector<double> goal = observed_curvature(env.model(), env.state());
    const NearestTwoPhase n = nearest_two_phase(c, grid, goal);
    EXPECT_LT(n.distance, 0.01) << known.push << "," << known.pull;
    EXPECT_NEAR(n.script.push, known.push, 0.5);
    EXPECT_NEAR(n.script.pull, known.pull, 0.5);
    // and the whole episode with it succeeds and holds
    const ScriptOutcome o = run_script(c, goal, two_phase_actions(n.script, c.task.episode_steps));
    EXPECT_GE(o.success_step, 0);
    EXPECT_LT(o.final_distance, c.task.threshold);
  }
}

TEST(Baseline, TheMonotonePushScriptReachesAPushGoal) {
  const Config c;
  const std::vector<Push> family = monotone_pushes(c, {1.0});
  WireEnv env(c, {});
  Eigen::VectorXd a(1);
  a << -1.0;
  for (int k = 0; k < 25; ++k) env.step(a);
  const std::vector<double> goal = observed_curvature(env.model(), env.state());
  const NearestPush n = nearest_push(family, goal);
  const ScriptOutcome o = run_script(c, goal, std::vector<double>(n.push.steps, -n.push.speed));
  EXPECT_EQ(n.push.steps, 25);
  EXPECT_LT(o.final_distance, 0.01);
  EXPECT_GE(o.success_step, 0);
  EXPECT_LT(o.success_step, 30);
}
