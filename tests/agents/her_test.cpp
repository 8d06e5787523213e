// Hindsight relabelling: a relabelled transition is the one the environment gives when the
// relabelled goal is the episode's (observations, reward), the episode log round-trips, and a run
// with train.her_k resumes byte for byte.
#include <gtest/gtest.h>

#include <filesystem>
#include <cstring>
#include <fstream>

#include "agents/her.hpp"
#include "agents/checkpoint.hpp"
#include "agents/replay.hpp"
#include "core/task/goal_family.hpp"
#include "agents/trainer.hpp"
#include "core/task/env.hpp"
#include "core/util/io.hpp"

using namespace ductile;
namespace fs = std::filesystem;

namespace {

Config small_goal_task() {
  Config c;
  c.task.mode = "goal_conditioned";
  c.task.episode_steps = 30;
  c.wire.segments_per_metre = 300;
  return c;
}

// an episode of scripted actions (a push, then small moves), logged as the trainer logs it
HerEpisode play(WireEnv& env, uint64_t seed, const std::vector<double>* goal, std::vector<StepResult>* out) {
  HerEpisode ep;
  Eigen::VectorXd obs = goal ? env.reset(seed, *goal) : env.reset(seed);
  Rng noise(7);
  for (int t = 0; t < env.config().task.episode_steps; ++t) {
    Eigen::VectorXd a(1);
    a[0] = t < 12 ? -1.0 : noise.uniform(-0.05, 0.05);
    const StepResult r = env.step(a);
    ep.add({obs.cast<float>(), a.cast<float>(), r.observation.cast<float>(), r.info.achieved, r.info.motion,
            r.info.blowup, r.terminated, r.truncated});
    if (out) out->push_back(r);
    obs = r.observation;
    if (r.terminated || r.truncated) break;
  }
  return ep;
}

}  // namespace

TEST(Her, RelabelledTransitionsAreTheEnvironmentsForThatGoal) {
  WireEnv env(small_goal_task(), {});
  const HerEpisode ep = play(env, 11, nullptr, nullptr);
  ASSERT_EQ(ep.size(), 30u);
  Rng rng(3);
  const int k = 2;
  const std::vector<HerTransition> relabelled = ep.relabel(k, env.goal_offset(), env.config().task, rng);
  ASSERT_EQ(relabelled.size(), ep.size() * k);
  int inside = 0;
  for (size_t t : {0u, 5u, 13u, 20u, 29u}) {
    for (int j = 0; j < k; ++j) {
      const HerTransition& h = relabelled[t * k + j];
      // the goal the transition was given: the achieved curvature of the step whose float copy
      // its observation holds
      std::vector<double> goal;
      for (size_t f = t; f < ep.size() && goal.empty(); ++f) {
        bool same = true;
        for (size_t i = 0; i < env.goal().size(); ++i)
          same = same && h.obs[env.goal_offset() + static_cast<int>(i)] == static_cast<float>(ep.steps()[f].achieved[i]);
        if (same) goal = ep.steps()[f].achieved;
      }
      ASSERT_FALSE(goal.empty());
      // the same episode with that goal from the start: the goal does not move the wire
      WireEnv again(small_goal_task(), {});
      std::vector<StepResult> steps;
      play(again, 11, &goal, &steps);
      ASSERT_GT(steps.size(), t);
      EXPECT_EQ(h.reward, static_cast<float>(steps[t].reward)) << "step " << t;
      EXPECT_EQ(h.next_obs, steps[t].observation.cast<float>()) << "step " << t;
      EXPECT_EQ(h.act, ep.steps()[t].act);
      inside += steps[t].info.distance < env.config().task.threshold;
    }
  }
  // the goals are reached states: some relabelled rewards are inside the threshold (r_max - |a|)
  EXPECT_GT(inside, 0);
}

TEST(Her, GoalsComeFromTheSameOrLaterSteps) {
  WireEnv env(small_goal_task(), {});
  const HerEpisode ep = play(env, 2, nullptr, nullptr);
  Rng rng(5);
  const auto relabelled = ep.relabel(4, env.goal_offset(), env.config().task, rng);
  const int n = static_cast<int>(env.goal().size());
  for (size_t t = 0; t < ep.size(); ++t)
    for (int j = 0; j < 4; ++j) {
      const HerTransition& h = relabelled[t * 4 + j];
      bool found = false;
      for (size_t f = t; f < ep.size() && !found; ++f) {
        bool same = true;
        for (int i = 0; i < n; ++i) same = same && h.obs[env.goal_offset() + i] == static_cast<float>(ep.steps()[f].achieved[i]);
        found = same;
      }
      EXPECT_TRUE(found) << "step " << t << ": a goal not achieved at or after it";
    }
}

TEST(Her, TheEpisodeLogRoundTrips) {
  WireEnv env(small_goal_task(), {});
  const HerEpisode ep = play(env, 4, nullptr, nullptr);
  const int od = env.observation_size(), ad = env.action_size(), ng = static_cast<int>(env.goal().size());
  HerEpisode back;
  back.restore(ep.flatten(), od, ad, ng);
  EXPECT_EQ(back.flatten(), ep.flatten());
  std::vector<double> bad = ep.flatten();
  bad.pop_back();
  EXPECT_THROW(back.restore(bad, od, ad, ng), std::invalid_argument);
  bad = ep.flatten();
  bad[HerEpisode::width(od, ad, ng) - 1] = 0.5;  // a flag
  EXPECT_THROW(back.restore(bad, od, ad, ng), std::invalid_argument);
}

TEST(Her, ARunWithRelabellingResumesByteForByte) {
  RunSpec r;
  r.algo = "td3";
  r.env = "wire";
  r.seed = 3;
  r.wire = small_goal_task();
  r.train.eval_interval = 40;
  r.train.checkpoint_interval = 40;
  r.train.eval_episodes = 1;
  r.train.her_k = 2;
  r.agents.td3.hidden1 = r.agents.td3.hidden2 = 16;
  r.agents.td3.min_steps_learn = 30;
  const auto dir = [](const char* name) {
    const auto d = fs::temp_directory_path() / "ductile_her_test" / name;
    fs::remove_all(d);
    return d.string();
  };
  TrainOptions whole, part;
  whole.out_dir = dir("whole");
  part.out_dir = dir("part");
  whole.quiet = part.quiet = true;
  r.train.steps = 120;
  ASSERT_EQ(train(r, whole), 0);
  r.train.steps = 55;  // mid-episode (30-step episodes): the log of the episode under way is saved
  ASSERT_EQ(train(r, part), 0);
  part.resume = true;
  r.train.steps = 120;
  ASSERT_EQ(train(r, part), 0);
  // (best is not compared: the shortened run's extra evaluation at its last step may set one)
  for (const char* f : {"/final.safetensors", "/latest.safetensors"})
    EXPECT_TRUE(read_text_file(whole.out_dir + f, 1ull << 30) == read_text_file(part.out_dir + f, 1ull << 30)) << f;
  // relabelling stored k more transitions per step: 3 x 120 in the buffer
  const CheckpointData ck = load_checkpoint(whole.out_dir + "/latest.safetensors");
  EXPECT_EQ(ck.metadata.at("replay_size"), "360");
  // the trainer's relabelled rows, read back: each episode's 30 steps, then its 60 relabelled
  // ones; with no tracker noise the observed curvature is the achieved one, so each relabelled
  // reward is eq. (5) of its next observation's curvature against its goal (written out here),
  // and its goal is a curvature the episode reached at that step or later
  const auto& obs_t = ck.tensors.at("replay.next_obs");
  const auto& rew_t = ck.tensors.at("replay.reward");
  const auto& act_t = ck.tensors.at("replay.act");
  WireEnv probe(small_goal_task(), {});
  const int od = probe.observation_size(), off = probe.goal_offset(), ng = static_cast<int>(probe.goal().size());
  auto at = [](const StoredTensor& t, int64_t i) {
    float v;
    std::memcpy(&v, t.bytes.data() + 4 * i, 4);
    return v;
  };
  const TaskDef& task = probe.config().task;
  int inside = 0;
  for (int e = 0; e < 4; ++e) {
    const int64_t real = e * 90, fake = real + 30;
    for (int64_t j = fake; j < fake + 60; ++j) {
      const int64_t t = real + (j - fake) / 2;  // the real step it relabels
      double d2 = 0;
      for (int i = 0; i < ng; ++i) {
        const double diff = static_cast<double>(at(obs_t, j * od + i)) - at(obs_t, j * od + off + i);
        d2 += diff * diff;
      }
      const double motion = std::min(1.0f, std::abs(at(act_t, j)));
      const double want = std::sqrt(d2) >= task.threshold ? -std::sqrt(d2) : task.reward_max - motion;
      EXPECT_NEAR(at(rew_t, j), std::clamp(want, -task.reward_clip, task.reward_clip), 1e-5) << "row " << j;
      inside += std::sqrt(d2) < task.threshold;
      bool later = false;
      for (int64_t f = t; f < real + 30 && !later; ++f) {
        bool same = true;
        for (int i = 0; i < ng; ++i) same = same && at(obs_t, f * od + i) == at(obs_t, j * od + off + i);
        later = same;
      }
      EXPECT_TRUE(later) << "row " << j << ": its goal is no curvature of step " << t << " or later";
    }
  }
  EXPECT_GT(inside, 0);
}

TEST(Her, NeedsTheGoalConditionedWire) {
  RunSpec r;
  r.env = "pendulum";
  r.train.her_k = 2;
  r.train.steps = 10;
  TrainOptions o;
  o.out_dir = (fs::temp_directory_path() / "ductile_her_test" / "pendulum").string();
  fs::remove_all(o.out_dir);
  EXPECT_THROW(train(r, o), ConfigError);
}

TEST(Demonstrations, RecipeEpisodesReachTheirGoalsOnTrainingSeedsOnly) {
  RunSpec r;
  r.env = "wire";
  r.seed = 2;
  r.wire = small_goal_task();
  r.wire.task.episode_steps = 250;  // the family's sines take up to 6 s (150 steps)
  r.train.demo_episodes = 4;
  WireEnv probe(r.wire, {});
  ReplayBuffer demos(probe.observation_size(), 1, 4 * 250);
  make_demonstrations(r, demos);
  ASSERT_EQ(demos.size(), 4 * 250);
  // each recipe ends on its goal (nominal wire from the straight start: the goal's own sine)
  for (int e = 0; e < 4; ++e) {
    EXPECT_TRUE(demos.truncated_at(e * 250 + 249));
    EXPECT_GT(demos.reward_at(e * 250 + 249), 0.0f) << "demo " << e << " ends outside the threshold";
  }
  // never a held-out goal: demo seeds are below 2^40, goal sets' at or above it, and never an
  // evaluation seed of these runs
  // evaluation seed, nor a training episode's of any run whose seed demonstrations accept (the
  // largest such seed and index checked: the range's far end)
  const uint64_t last_seed = kMaxDemoRunSeed - 1;
  EXPECT_LT(demo_seed(last_seed, 99999), 1ULL << 40);
  EXPECT_GE(goal_set_seed(0, 0), 1ULL << 40);
  EXPECT_GT(demo_seed(0, 0), kEvalSeedBase + 1000000);
  EXPECT_LT(last_seed * 1000003ULL + 2000000000ULL, demo_seed(0, 0));  // every training episode's seed
  EXPECT_LT(demo_seed(4, 99999), demo_seed(5, 0));  // the runs' ranges apart
  RunSpec big = r;
  big.seed = kMaxDemoRunSeed;
  EXPECT_THROW(make_demonstrations(big, demos), ConfigError);
}

TEST(Demonstrations, ARunWithDemonstrationsResumesByteForByte) {
  RunSpec r;
  r.algo = "sac";
  r.env = "wire";
  r.seed = 5;
  r.wire = small_goal_task();
  r.wire.task.history = 2;  // with two steps of history in the observation (it is in the saved state)
  r.train.eval_interval = 40;
  r.train.checkpoint_interval = 40;
  r.train.eval_episodes = 1;
  r.train.demo_episodes = 2;
  r.train.her_k = 1;
  r.agents.sac.hidden1 = r.agents.sac.hidden2 = 16;
  r.agents.sac.min_steps_learn = 20;
  r.agents.sac.batch_size = 16;
  const auto dir = [](const char* name) {
    const auto d = fs::temp_directory_path() / "ductile_her_test" / name;
    fs::remove_all(d);
    return d.string();
  };
  TrainOptions whole, part;
  whole.out_dir = dir("demo_whole");
  part.out_dir = dir("demo_part");
  whole.quiet = part.quiet = true;
  r.train.steps = 100;
  ASSERT_EQ(train(r, whole), 0);
  r.train.steps = 47;
  ASSERT_EQ(train(r, part), 0);
  part.resume = true;
  r.train.steps = 100;
  ASSERT_EQ(train(r, part), 0);
  for (const char* f : {"/final.safetensors", "/latest.safetensors"})
    EXPECT_TRUE(read_text_file(whole.out_dir + f, 1ull << 30) == read_text_file(part.out_dir + f, 1ull << 30)) << f;
  // the demonstrations change what is learnt
  RunSpec none = r;
  none.train.demo_episodes = 0;
  TrainOptions o;
  o.out_dir = dir("demo_none");
  o.quiet = true;
  ASSERT_EQ(train(none, o), 0);
  EXPECT_FALSE(read_text_file(o.out_dir + "/final.safetensors", 1ull << 30) ==
               read_text_file(whole.out_dir + "/final.safetensors", 1ull << 30));
}

TEST(Demonstrations, NeedTheLinearGoalConditionedWire) {
  RunSpec r;
  r.env = "wire";
  r.wire = small_goal_task();
  r.wire.task.action = "linear_angular";
  r.train.demo_episodes = 1;
  ReplayBuffer demos(40, 2, 100);
  EXPECT_THROW(make_demonstrations(r, demos), ConfigError);
}
