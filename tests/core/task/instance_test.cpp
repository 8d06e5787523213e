// Episode instances of benchmark v2: presets, instance goals, noise, the planar observation, and the
// baselines of instances on known cases.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

#include "core/task/baseline.hpp"
#include "core/util/config.hpp"
#include "core/task/env.hpp"
#include "core/task/goal.hpp"
#include "core/task/goal_family.hpp"
#include "core/util/io.hpp"
#include "tests/bitwise.hpp"

using namespace ductile;

namespace {

std::string preset(const char* name) { return std::string(DUCTILE_SOURCE_DIR) + "/assets/tasks/" + name; }

// a preset on a coarse wire with short episodes (the simulations of a test stay short)
Config coarse(const char* name, int steps = 60) {
  Config c = resolve_config(preset(name), {"wire.segments_per_metre=300"});
  c.task.episode_steps = steps;
  return c;
}

using ductile::test::bitwise_equal;

}  // namespace

// each preset draws exactly its own factors, within its ranges
TEST(Instance, EachPresetDrawsItsFactors) {
  struct Expect {
    const char* file;
    bool bent, model, gain, noise;
  };
  for (const Expect& e : {Expect{"robust.toml", true, true, true, true}, Expect{"bent_start.toml", true, false, false, false},
                          Expect{"noisy.toml", false, false, true, true},
                          Expect{"randomized.toml", false, true, false, false},
                          Expect{"pins.toml", false, false, false, false}}) {
    const Config c = resolve_config(preset(e.file), {});
    EXPECT_EQ(c.task.mode, "goal_conditioned") << e.file;
    EXPECT_TRUE(c.task.signed_curvature) << e.file;
    EXPECT_EQ(c.task.observation, "planar") << e.file;
    EXPECT_TRUE(c.goals.on_instance) << e.file;
    EXPECT_EQ(c.goals.bent_start, e.bent ? 1.0 : 0.0) << e.file;
    EXPECT_EQ(c.task.action_noise > 0, e.noise) << e.file;
    EXPECT_EQ(c.task.tracker_noise > 0, e.noise) << e.file;
    const auto spread = [](const std::vector<double>& r) { return r[1] > r[0]; };
    EXPECT_EQ(c.domain.randomize && spread(c.domain.yield_stress_scale), e.model) << e.file;
    EXPECT_EQ(c.domain.randomize && spread(c.domain.grip_stiffness_scale), e.model) << e.file;
    EXPECT_EQ(c.domain.randomize && spread(c.domain.actuator_gain_scale), e.gain) << e.file;
    EXPECT_EQ(c.scene.pins.size(), std::string(e.file) == "pins.toml" ? 12u : 0u) << e.file;
  }
  const Config r = resolve_config(preset("robust.toml"), {});
  EXPECT_EQ(r.domain.yield_stress_scale, (std::vector<double>{0.7, 1.3}));
  EXPECT_EQ(r.domain.youngs_modulus_scale, (std::vector<double>{0.8, 1.2}));
  EXPECT_EQ(r.domain.grip_stiffness_scale, (std::vector<double>{0.5, 2.0}));
  EXPECT_EQ(r.domain.actuator_gain_scale, (std::vector<double>{0.9, 1.1}));
  EXPECT_EQ(r.task.action_noise, 0.3);
  EXPECT_EQ(r.task.tracker_noise, 2e-4);
  const GoalFamily f(coarse("robust.toml"));
  for (uint64_t s = 0; s < 8; ++s) {
    const EpisodeDraw d = f.draw(s);
    EXPECT_GE(d.bent_depth, r.goals.bent_push[0]);
    EXPECT_LE(d.bent_depth, r.goals.bent_push[1]);
    EXPECT_GE(d.yield_scale, 0.7);
    EXPECT_LE(d.yield_scale, 1.3);
    EXPECT_GE(d.modulus_scale, 0.8);
    EXPECT_LE(d.modulus_scale, 1.2);
    EXPECT_GE(d.grip_scale, 0.5);
    EXPECT_LE(d.grip_scale, 2.0);
    EXPECT_GE(d.actuator_gain, 0.9);
    EXPECT_LE(d.actuator_gain, 1.1);
    EXPECT_EQ(d.action_noise, 0.3);
    EXPECT_EQ(d.tracker_noise, 2e-4);
    EXPECT_LT(d.noise_seed, kMaxNoiseSeed);
    EXPECT_TRUE(d.goal.on_instance);
    EXPECT_EQ(d.goal.instance.yield_scale, d.yield_scale);
    EXPECT_EQ(d.goal.instance.bent_depth, d.bent_depth);
  }
}

// the feasibility test: every instance's recipe replayed on it (no noise) reaches its goal
TEST(Instance, EveryPresetsGoalIsReachedByItsRecipeOnTheInstance) {
  for (const char* name : {"robust.toml", "bent_start.toml", "noisy.toml", "randomized.toml", "pins.toml"}) {
    const Config c = coarse(name, 200);
    const GoalFamily f(c);
    for (uint64_t s = 0; s < 3; ++s) {
      const EpisodeDraw d = f.draw(goal_set_seed(5, s));
      const ScriptOutcome o = run_script(c, d.goal.curvature, d.goal.actions, d.goal.instance, false);
      EXPECT_LT(o.final_distance, 0.01) << name << " seed " << s;
    }
  }
}

// same seed, same instance, bit for bit; an instance replayed from its file gives the same episode
TEST(Instance, SameSeedSameInstanceAndTheFileReplaysIt) {
  const Config c = coarse("robust.toml");
  const GoalFamily f(c);
  const EpisodeDraw a = f.draw(77), b = f.draw(77);
  EXPECT_EQ(a.goal.curvature, b.goal.curvature);
  EXPECT_EQ(a.noise_seed, b.noise_seed);
  EXPECT_EQ(a.yield_scale, b.yield_scale);
  const std::string path = (std::filesystem::temp_directory_path() / "ductile_instance_replay.json").string();
  save_goal(a.goal, path);
  const Goal g = load_goal(path, scripted_task(c));
  WireEnv drawn(c, {}), replayed(c, {});
  Eigen::VectorXd o1 = drawn.reset(77), o2 = replayed.reset_instance(g.instance, g.curvature);
  EXPECT_TRUE(bitwise_equal(o1, o2));
  Eigen::VectorXd act(1);
  for (int k = 0; k < 30; ++k) {
    act[0] = 0.5 * std::sin(0.3 * k);
    const StepResult r1 = drawn.step(act), r2 = replayed.step(act);
    ASSERT_TRUE(bitwise_equal(r1.observation, r2.observation)) << k;
    ASSERT_EQ(r1.reward, r2.reward) << k;
  }
}

// the planar observation: [kappa, F_x, F_y, tau_z / scale, grip depth], no always-zero entries
TEST(Instance, ThePlanarObservationHasTheDocumentedLayout) {
  Config c = coarse("bent_start.toml");
  WireEnv env(c, {});
  const int n = c.task.tracked_points - 2;
  EXPECT_EQ(env.loads_size(), 4);
  EXPECT_EQ(env.observation_size(), 2 * n + 4);
  EXPECT_EQ(env.goal_offset(), n + 4);
  env.reset(3);
  Eigen::VectorXd a(1);
  a << -1;
  StepResult r;
  for (int k = 0; k < 10; ++k) r = env.step(a);
  EXPECT_EQ(r.observation[n], r.info.grip_force.x());
  EXPECT_EQ(r.observation[n + 1], r.info.grip_force.y());
  EXPECT_EQ(r.observation[n + 2], r.info.grip_torque / c.task.torque_scale);
  EXPECT_DOUBLE_EQ(r.observation[n + 3], (c.wire.length - r.info.gripper_position) / c.wire.length);
  EXPECT_GT(r.observation[n + 3], env.instance().bent_depth);  // pushed in beyond the bent start
  for (int i = 0; i < n; ++i) EXPECT_EQ(r.observation[n + 4 + i], env.goal()[i]);
  // signed: the buckled wire bends both ways along its length
  double lo = 0, hi = 0;
  for (int i = 0; i < n; ++i) lo = std::min(lo, r.observation[i]), hi = std::max(hi, r.observation[i]);
  EXPECT_LT(lo, 0);
  EXPECT_GT(hi, 0);
}

// action noise changes what the grip receives, not the command's reward term; tracker noise
// changes the observed curvature, not L; both continue exactly through a saved state
TEST(Instance, NoiseActsWhereDocumentedAndResumesExactly) {
  const Config c = coarse("noisy.toml");
  WireEnv env(c, {}), quiet(c, {});
  env.reset(11);
  Instance in = env.instance();
  ASSERT_EQ(in.action_noise, 0.3);
  quiet.reset_instance(in, env.goal(), false);
  Eigen::VectorXd a(1);
  a << -0.4;
  const StepResult noisy = env.step(a), plain = quiet.step(a);
  EXPECT_NE(noisy.info.applied_action[0], -0.4 * in.actuator_gain);
  EXPECT_EQ(plain.info.applied_action[0], -0.4 * in.actuator_gain);
  EXPECT_EQ(noisy.reward, shape_reward(noisy.info.distance, 0.4, c.task));  // the command's |a|
  // the true curvature is what L is measured on; the observation is off by the tracker's noise
  EXPECT_EQ(noisy.info.distance, curvature_distance(noisy.info.achieved, env.goal()));
  double off = 0;
  for (int i = 0; i < c.task.tracked_points - 2; ++i) off += std::abs(noisy.observation[i] - noisy.info.achieved[i]);
  EXPECT_GT(off, 0);
  // save, continue, load, continue again: the same numbers
  const std::vector<double> saved = env.save_state();
  std::vector<StepResult> first;
  for (int k = 0; k < 5; ++k) first.push_back(env.step(a));
  WireEnv other(c, {});
  other.reset(999);
  other.load_state(saved);
  for (int k = 0; k < 5; ++k) {
    const StepResult r = other.step(a);
    EXPECT_TRUE(bitwise_equal(r.observation, first[k].observation)) << k;
    EXPECT_EQ(r.info.applied_action[0], first[k].info.applied_action[0]) << k;
  }
  // a state saved before the instance's tail still loads (no gain, no noise)
  ASSERT_NE(other.instance().actuator_gain, 1.0);
  std::vector<double> old(saved.begin(), saved.end() - 5);
  EXPECT_NO_THROW(other.load_state(old));
  EXPECT_EQ(other.instance().action_noise, 0.0);
  EXPECT_EQ(other.instance().tracker_noise, 0.0);
  EXPECT_EQ(other.instance().actuator_gain, 1.0);
  // the tracker's noise has the documented size: the turning angle off by about sqrt(6) sigma / l, the
  // curvature by that over l, times curvature_scale (0.05 a value at 0.2 mm)
  const double l = c.wire.length / (c.task.tracked_points - 1);
  const double expected = std::sqrt(6.0) * in.tracker_noise / (l * l) * c.task.curvature_scale;
  double sq = 0;
  int count = 0;
  for (int k = 0; k < 40; ++k) {
    const StepResult r = env.step(Eigen::VectorXd::Zero(1));
    for (int i = 0; i < c.task.tracked_points - 2; ++i, ++count)
      sq += std::pow(r.observation[i] - r.info.achieved[i], 2);
  }
  EXPECT_NEAR(std::sqrt(sq / count), expected, 0.3 * expected);
  // the noise is the seed's: another seed, other noise; the same seed, the same
  Instance other_seed = in, same_seed = in;
  other_seed.noise_seed += 1;
  WireEnv e1(c, {}), e2(c, {}), e3(c, {});
  e1.reset_instance(in, env.goal());
  e2.reset_instance(other_seed, env.goal());
  e3.reset_instance(same_seed, env.goal());
  const StepResult s1 = e1.step(a), s2 = e2.step(a), s3 = e3.step(a);
  EXPECT_NE(s1.info.applied_action[0], s2.info.applied_action[0]);
  EXPECT_EQ(s1.info.applied_action[0], s3.info.applied_action[0]);
  // determinism is declared where it holds: the paper's task without noise, and only there
  Config paper;
  paper.wire.segments_per_metre = 300;
  EXPECT_TRUE(WireEnv(paper, {}).deterministic());
  paper.task.action_noise = 0.1;
  EXPECT_FALSE(WireEnv(paper, {}).deterministic());
}

// the baselines of instances on known cases
TEST(Instance, BaselinesOnKnownCases) {
  Config c;
  c.wire.segments_per_metre = 300;
  c.task.episode_steps = 120;
  const Config task = scripted_task(c);
  // a nominal instance from the straight wire, no noise: open loop, oracle and the plain
  // two-phase search are the same plan, and each reaches a two-phase goal
  const TwoPhase made{20, 6};
  WireEnv env(task, {});
  env.reset(0);
  Eigen::VectorXd a(1);
  for (double v : two_phase_actions(made, 29)) {
    a[0] = v;
    env.step(a);
  }
  const std::vector<double> goal = observed_curvature(env.model(), env.state());
  const std::vector<TwoPhaseShape> grid = two_phase_grid(task);
  const NearestTwoPhase open = nearest_two_phase(task, grid, goal);
  const NearestTwoPhase oracle = nearest_two_phase(task, two_phase_grid(task, 3, Instance{}), goal, 3, Instance{});
  EXPECT_EQ(open.script.push, oracle.script.push);  // the nominal straight wire: the same search
  EXPECT_EQ(open.script.pull, oracle.script.pull);
  EXPECT_LT(open.distance, 1e-9);
  // the same plan on a bent start misses: the start matters to an open-loop plan
  Instance bent;
  bent.bent_depth = 0.15;
  const std::vector<double> plan = two_phase_actions(open.script, c.task.episode_steps);
  EXPECT_LT(run_script(task, goal, plan).final_distance, c.task.threshold);
  EXPECT_GT(run_script(task, goal, plan, bent, false).final_distance, c.task.threshold);
  // nearest neighbour: a library goal is its own nearest, and its recipe reaches it
  const std::vector<Goal> library = training_library(c, 6);
  ASSERT_EQ(library.size(), 6u);
  EXPECT_EQ(nearest_goal(library, library[4].curvature), 4);
  // (the episode rests after the recipe: the shape settles by a little)
  EXPECT_LT(run_script(task, library[4].curvature, library[4].actions).final_distance, 1e-3);
  // model-predictive control reaches the goal from the bent start, with noise on the actuator,
  // where the open-loop plan does not
  Instance noisy = bent;
  noisy.action_noise = 0.3;
  noisy.noise_seed = 5;
  // a goal made on that instance: the two-phase plan from its start, no noise
  WireEnv maker(task, {});
  maker.reset_instance(bent, {}, false);
  for (double v : two_phase_actions({8, 3}, 14)) {
    a[0] = v;
    maker.step(a);
  }
  const std::vector<double> bent_goal = observed_curvature(maker.model(), maker.state());
  const MpcOutcome m = run_mpc(task, bent_goal, noisy);
  EXPECT_GE(m.outcome.success_step, 0) << "final L " << m.outcome.final_distance;
  EXPECT_GT(m.plans, 1);
  const NearestTwoPhase nominal = nearest_two_phase(task, grid, bent_goal);
  EXPECT_GT(
      run_script(task, bent_goal, two_phase_actions(nominal.script, c.task.episode_steps), noisy, true).final_distance,
      c.task.threshold);
  // the oracle searches on the instance: from the bent start it finds the plan that made the goal
  const NearestTwoPhase on_instance =
      nearest_two_phase(task, two_phase_grid(task, 3, bent), bent_goal, 3, bent);
  EXPECT_LT(on_instance.distance, 1e-6);
  EXPECT_LT(
      run_script(task, bent_goal, two_phase_actions(on_instance.script, c.task.episode_steps), bent, false).final_distance,
      c.task.threshold);
  EXPECT_NE(on_instance.script.push, nominal.script.push);
}

// the out-of-distribution family: every goal farther than the threshold from every one of 1,000
// training-family goals (20 in the sanitizer builds, DUCTILE_SANITIZED=1: there the code's
// memory is checked, the figure by the Release build)
static bool sanitized() {
  const char* v = std::getenv("DUCTILE_SANITIZED");
  return v && std::string(v) == "1";
}

TEST(Instance, TheOodFamilyIsOutOfTheTrainingDistribution) {
  const int library_size = sanitized() ? 20 : 1000;
  Config train = resolve_config(std::string(DUCTILE_SOURCE_DIR) + "/assets/tasks/goal_conditioned.toml", {});
  const std::vector<Goal> library = training_library(train, library_size);
  Config ood = train;
  load_config_file(ood, std::string(DUCTILE_SOURCE_DIR) + "/assets/goals/ood_family.toml");
  const GoalFamily f(ood);
  double nearest = 1e9;
  for (uint64_t i = 0; i < 20; ++i) {
    const EpisodeDraw d = f.draw(goal_set_seed(9, i));
    for (const Goal& g : library) nearest = std::min(nearest, curvature_distance(g.curvature, d.goal.curvature));
  }
  EXPECT_GT(nearest, train.task.threshold);
}
