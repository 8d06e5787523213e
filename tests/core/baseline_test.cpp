#include "core/baseline.hpp"

#include <gtest/gtest.h>

#include "core/env.hpp"
#include "core/goal.hpp"
#include "core/wire.hpp"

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
