#include "core/task/goal_family.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "core/task/env.hpp"
#include "core/util/io.hpp"
#include "tests/bitwise.hpp"

using namespace ductile;
namespace fs = std::filesystem;

namespace {

// a coarse wire keeps the goal simulations short
Config coarse_goal_conditioned() {
  Config c;
  c.wire.segments_per_metre = 300;
  c.task.mode = "goal_conditioned";
  c.task.episode_steps = 50;
  return c;
}

using ductile::test::bitwise_equal;

}  // namespace

TEST(GoalFamily, SameSeedSameGoalAndTheRangesAreCovered) {
  const Config c = coarse_goal_conditioned();
  const GoalFamily f(c);
  const EpisodeDraw a = f.draw(12), b = f.draw(12), d = f.draw(13);
  EXPECT_EQ(a.goal.curvature, b.goal.curvature);
  EXPECT_NE(a.goal.curvature, d.goal.curvature);
  double lo[3] = {1e9, 1e9, 1e9}, hi[3] = {0, 0, 0};
  const std::vector<double>* range[3] = {&c.goals.amplitude, &c.goals.period, &c.goals.duration};
  for (uint64_t s = 0; s < 60; ++s) {
    const EpisodeDraw e = f.draw(s);
    const double v[3] = {e.goal.sine.amplitude, e.goal.sine.period, e.goal.sine.duration};
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(v[i], (*range[i])[0]);
      EXPECT_LE(v[i], (*range[i])[1]);
      lo[i] = std::min(lo[i], v[i]);
      hi[i] = std::max(hi[i], v[i]);
    }
    EXPECT_GE(curvature_distance(e.goal.curvature, f.straight()), c.goals.min_distance);
    EXPECT_EQ(e.bent_depth, 0.0);  // off by default
    EXPECT_EQ(e.yield_scale, 1.0);
  }
  for (int i = 0; i < 3; ++i) {
    const double w = (*range[i])[1] - (*range[i])[0];
    EXPECT_LT(lo[i], (*range[i])[0] + 0.25 * w) << i;  // long sines pull the wire straight: fewer kept
    EXPECT_GT(hi[i], (*range[i])[1] - 0.25 * w) << i;
  }
}

TEST(GoalFamily, TheGoalIsObservedAtTheDocumentedOffsets) {
  const Config c = coarse_goal_conditioned();
  WireEnv env(c, {});
  const int n = c.task.tracked_points - 2;
  ASSERT_EQ(env.observation_size(), 2 * n + 6);
  ASSERT_EQ(env.goal_offset(), n + 6);
  EXPECT_FALSE(env.deterministic());
  const Eigen::VectorXd o = env.reset(5);
  const std::vector<double>& g = env.episode().goal.curvature;
  ASSERT_EQ(static_cast<int>(g.size()), n);
  EXPECT_EQ(env.goal(), g);
  for (int i = 0; i < n; ++i) EXPECT_EQ(o[n + 6 + i], g[i]);
  EXPECT_NEAR(env.distance(), curvature_distance(std::vector<double>(o.data(), o.data() + n), g), 1e-12);
  // the paper's mode observes no goal
  Config p = c;
  p.task.mode = "paper";
  EXPECT_EQ(WireEnv(p, {}).observation_size(), n + 6);
}

TEST(GoalFamily, SameSeedSameEpisodeBitForBit) {
  Config c = coarse_goal_conditioned();
  c.goals.bent_start = 0.5;
  c.domain.randomize = true;
  auto run = [&](uint64_t seed) {
    WireEnv env(c, {});
    Eigen::VectorXd o = env.reset(seed), a(1);
    for (int k = 0; k < 30; ++k) {
      a[0] = std::sin(0.3 * k);
      o = env.step(a).observation;
    }
    return o;
  };
  EXPECT_TRUE(bitwise_equal(run(21), run(21)));
  EXPECT_FALSE(bitwise_equal(run(21), run(22)));
}

TEST(GoalFamily, BentStartsAndRandomisationStayInTheirRanges) {
  Config c = coarse_goal_conditioned();
  c.goals.bent_start = 1.0;
  c.domain.randomize = true;
  WireEnv env(c, {});
  for (uint64_t s = 0; s < 4; ++s) {
    const Eigen::VectorXd o = env.reset(s);
    const EpisodeDraw& e = env.episode();
    EXPECT_GE(e.bent_depth, c.goals.bent_push[0]);
    EXPECT_LE(e.bent_depth, c.goals.bent_push[1]);
    EXPECT_GT(o.head(c.task.tracked_points - 2).norm(), 0.05);   // the start is bent
    EXPECT_LT(env.state().x[2 * env.model().n], c.wire.length);  // the grip starts pushed in
    EXPECT_DOUBLE_EQ(env.config().material.yield_stress, c.material.yield_stress * e.yield_scale);
    EXPECT_DOUBLE_EQ(env.config().grip.stiffness, c.grip.stiffness * e.grip_scale);
    EXPECT_GE(e.yield_scale, c.domain.yield_stress_scale[0]);
    EXPECT_LE(e.yield_scale, c.domain.yield_stress_scale[1]);
    EXPECT_GE(e.grip_scale, c.domain.grip_stiffness_scale[0]);
    EXPECT_LE(e.grip_scale, c.domain.grip_stiffness_scale[1]);
  }
  // the goal a seed draws does not depend on the start and randomisation options
  EXPECT_EQ(GoalFamily(c).draw(3).goal.curvature, GoalFamily(coarse_goal_conditioned()).draw(3).goal.curvature);
}

TEST(GoalFamily, SavedStateRestoresGoalAndRandomisation) {
  Config c = coarse_goal_conditioned();
  c.domain.randomize = true;
  WireEnv a(c, {}), b(c, {});
  a.reset(9);
  Eigen::VectorXd act(1);
  act << -1.0;
  for (int k = 0; k < 10; ++k) a.step(act);
  b.reset(4);  // another episode, another model
  b.load_state(a.save_state());
  EXPECT_EQ(b.goal(), a.goal());
  EXPECT_EQ(b.config().material.yield_stress, a.config().material.yield_stress);
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(bitwise_equal(a.step(act).observation, b.step(act).observation)) << k;
}

TEST(GoalFamily, FolderFamiliesDrawTheirFiles) {
  const Config c = coarse_goal_conditioned();
  const fs::path dir = fs::temp_directory_path() / "ductile_goal_family_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  Config plain = c;
  plain.task.mode = "paper";
  save_goal(make_sine_goal(plain, {0.02, 8, 3}), (dir / "a.json").string());
  save_goal(make_sine_goal(plain, {0.03, 8, 5}), (dir / "b.json").string());
  write_file_atomic((dir / "index.json").string(), "{}");  // not a goal
  Config f = c;
  f.goals.folder = dir.string();
  const GoalFamily fam(f);
  ASSERT_EQ(fam.files().size(), 2u);
  bool seen[2] = {false, false};
  for (uint64_t s = 0; s < 20; ++s) {
    const EpisodeDraw e = fam.draw(s);
    ASSERT_TRUE(e.goal_file == 0 || e.goal_file == 1);
    seen[e.goal_file] = true;
    EXPECT_EQ(e.goal.curvature, load_goal(fam.files()[e.goal_file], plain).curvature);
  }
  EXPECT_TRUE(seen[0] && seen[1]);
  Config empty = c;
  empty.goals.folder = (dir / "nothing").string();
  EXPECT_THROW(GoalFamily{empty}, InputError);
}

TEST(GoalFamily, GoalSetSeedsAreNeverTrainingSeeds) {
  EXPECT_GE(goal_set_seed(0, 0), 1ULL << 40);
  EXPECT_NE(goal_set_seed(1, 0), goal_set_seed(0, 0));
  EXPECT_NE(goal_set_seed(1, 0), goal_set_seed(1, 1));
}
