#include "agents/trainer.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "agents/checkpoint.hpp"
#include "core/util/io.hpp"
#include "tests/agents/seal.hpp"
#include "core/task/pendulum.hpp"
#include <sstream>

using namespace ductile;
namespace fs = std::filesystem;

namespace {

RunSpec small_pendulum_run(const std::string& algo, int steps) {
  RunSpec r;
  r.algo = algo;
  r.env = "pendulum";
  r.seed = 4;
  r.train.steps = steps;
  r.train.eval_interval = 400;
  r.train.checkpoint_interval = 400;
  r.train.eval_episodes = 2;
  r.agents.td3.hidden1 = r.agents.td3.hidden2 = 16;
  r.agents.td3.min_steps_learn = 300;
  r.agents.sac.hidden1 = r.agents.sac.hidden2 = 16;
  r.agents.sac.min_steps_learn = 300;
  r.agents.ddpg.hidden1 = r.agents.ddpg.hidden2 = 16;
  r.agents.ddpg.min_steps_learn = 300;
  return r;
}

std::string dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / "ductile_trainer_test" / name;
  fs::remove_all(d);
  return d.string();
}

// progress.csv without the wall-time columns (wall_time_s and updates_per_s)
std::string deterministic_columns(const std::string& path) {
  std::ifstream in(path);
  std::string line, out;
  while (std::getline(in, line)) {
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    for (size_t i = 0; i < c.size(); ++i)
      if (i != 1 && i != c.size() - 1) out += c[i] + ",";
    out += "\n";
  }
  return out;
}

}  // namespace

TEST(Trainer, WritesConfigProgressAndCheckpoints) {
  const std::string d = dir("files");
  TrainOptions opt;
  opt.out_dir = d;
  ASSERT_EQ(train(small_pendulum_run("td3", 800), opt), 0);
  for (const char* f : {"config.toml", "progress.csv", "latest.safetensors", "best.safetensors", "final.safetensors"})
    EXPECT_TRUE(fs::exists(d + "/" + f)) << f;
  const RunSpec back = read_run_toml(d + "/config.toml");
  EXPECT_EQ(back.algo, "td3");
  EXPECT_EQ(back.env, "pendulum");
  EXPECT_EQ(back.seed, 4u);
  EXPECT_EQ(back.agents.td3.hidden1, 16);
  const std::string progress = deterministic_columns(d + "/progress.csv");
  EXPECT_EQ(std::count(progress.begin(), progress.end(), '\n'), 3);  // header + 2 evaluations
  RunSpec spec;
  auto agent = load_policy(d + "/final.safetensors", &spec, 3, 1);
  EXPECT_EQ(agent->algo(), "td3");
  EXPECT_THROW(load_policy(d + "/final.safetensors", nullptr, 15, 1), InputError);
  try {
    load_policy(d + "/final.safetensors", nullptr, 15, 1);
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("15"), std::string::npos);
  }
}

TEST(Trainer, SameSeedSameProgress) {
  TrainOptions a, b;
  a.out_dir = dir("det_a");
  b.out_dir = dir("det_b");
  ASSERT_EQ(train(small_pendulum_run("sac", 800), a), 0);
  ASSERT_EQ(train(small_pendulum_run("sac", 800), b), 0);
  EXPECT_EQ(deterministic_columns(a.out_dir + "/progress.csv"), deterministic_columns(b.out_dir + "/progress.csv"));
}

TEST(Trainer, ResumeGivesTheSameResultAsAnUninterruptedRun) {
  TrainOptions whole, part;
  whole.out_dir = dir("whole");
  part.out_dir = dir("part");
  ASSERT_EQ(train(small_pendulum_run("ddpg", 1200), whole), 0);
  ASSERT_EQ(train(small_pendulum_run("ddpg", 700), part), 0);  // stops mid-episode with a checkpoint
  part.resume = true;
  ASSERT_EQ(train(small_pendulum_run("ddpg", 1200), part), 0);
  EXPECT_EQ(deterministic_columns(whole.out_dir + "/progress.csv"),
            deterministic_columns(part.out_dir + "/progress.csv"));
  auto x = load_policy(whole.out_dir + "/final.safetensors", nullptr),
       y = load_policy(part.out_dir + "/final.safetensors", nullptr);
  const Eigen::VectorXf o = Eigen::VectorXf::Constant(3, 0.2f);
  EXPECT_EQ(x->act_deterministic(o), y->act_deterministic(o));
  // byte for byte, the saved state (its generator without padding bytes) included
  for (const char* f : {"/final.safetensors", "/latest.safetensors"})
    EXPECT_TRUE(read_text_file(whole.out_dir + f, 1ull << 30) == read_text_file(part.out_dir + f, 1ull << 30)) << f;
}

// LayerNorm critics (td3.critic_layer_norm): the run learns otherwise than without, keeps the
// norms' gains and biases (and their Adam moments) in its checkpoints, resumes byte for byte, and
// a resume without the option is refused
TEST(Trainer, LayerNormCriticsResumeByteForByte) {
  auto run = [](int steps) {
    RunSpec r = small_pendulum_run("td3", steps);
    r.agents.td3.critic_layer_norm = true;
    return r;
  };
  TrainOptions whole, part, plain;
  whole.out_dir = dir("ln_whole");
  part.out_dir = dir("ln_part");
  plain.out_dir = dir("ln_plain");
  for (TrainOptions* o : {&whole, &part, &plain}) o->quiet = true;
  ASSERT_EQ(train(run(1200), whole), 0);
  ASSERT_EQ(train(small_pendulum_run("td3", 1200), plain), 0);
  ASSERT_EQ(train(run(700), part), 0);
  part.resume = true;
  ASSERT_EQ(train(run(1200), part), 0);
  for (const char* f : {"/final.safetensors", "/latest.safetensors"})
    EXPECT_TRUE(read_text_file(whole.out_dir + f, 1ull << 30) == read_text_file(part.out_dir + f, 1ull << 30)) << f;
  EXPECT_NE(deterministic_columns(whole.out_dir + "/progress.csv"),
            deterministic_columns(plain.out_dir + "/progress.csv"));
  const CheckpointData ck = load_checkpoint(whole.out_dir + "/latest.safetensors");
  for (const char* t : {"q1.0.norm.weight", "q1.1.norm.bias", "q2_target.0.norm.weight", "adam.q1.m.q1.0.norm.weight"})
    EXPECT_TRUE(ck.tensors.count(t)) << t;
  EXPECT_FALSE(ck.tensors.count("actor.0.norm.weight")) << "the policy network has none";
  // the policy loads and acts as a plain one does
  auto policy = load_policy(whole.out_dir + "/best.safetensors", nullptr);
  EXPECT_TRUE(policy->act_deterministic(Eigen::VectorXf::Constant(3, 0.2f)).allFinite());
  TrainOptions again = part;
  EXPECT_THROW(train(small_pendulum_run("td3", 1600), again), ConfigError);
}

// Rewrites one metadata field of a checkpoint; with `reseal`, the checksum too, computed as
// docs/formats.md says (FNV-1a 64 of the file, its 16 digits read as zeros), so that the edit
// reaches the checks behind the checksum.
void edit_metadata(const std::string& path, const std::string& key, const std::string& value, bool reseal = true) {
  std::string raw = read_text_file(path);
  uint64_t n = 0;
  std::memcpy(&n, raw.data(), 8);
  nlohmann::json header = nlohmann::json::parse(raw.substr(8, n));
  header["__metadata__"][key] = value;
  if (reseal) header["__metadata__"]["checksum"] = "0000000000000000";
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  const uint64_t m = text.size();
  std::string out(reinterpret_cast<const char*>(&m), 8);
  out += text + raw.substr(8 + n);
  std::ofstream(path, std::ios::binary) << (reseal ? ductile_test::sealed(out) : out);
}

TEST(Trainer, EditedResumeCountersAreRefusedNotTrusted) {
  TrainOptions o;
  o.out_dir = dir("edited");
  ASSERT_EQ(train(small_pendulum_run("td3", 400), o), 0);  // replay: 400 of 1,000,000 filled
  const std::string latest = o.out_dir + "/latest.safetensors", saved = read_text_file(latest);
  const std::vector<std::pair<std::string, std::string>> bad = {{"replay_position", "999999999"},
                                                                {"replay_position", "-5"},
                                                                {"replay_position", "-1000"},
                                                                {"replay_position", "1000000"},
                                                                {"replay_position", "1000050"},
                                                                {"replay_position", "5"},
                                                                {"replay_position", "3abc"},
                                                                {"replay_position", ""},
                                                                {"replay_size", "1000001"},
                                                                {"replay_size", "-1"},
                                                                {"step", "99999999999999999999"},
                                                                {"episode", "1.5"},
                                                                {"best", "nan"},
                                                                {"episode_return", "1e400"}};
  for (const auto& [key, value] : bad) {
    edit_metadata(latest, key, value);
    o.resume = true;
    try {
      train(small_pendulum_run("td3", 800), o);
      ADD_FAILURE() << key << " = '" << value << "' was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
    std::ofstream(latest, std::ios::binary) << saved;
  }
  // an edit that does not update the checksum is corruption
  edit_metadata(latest, "step", "300", false);
  o.resume = true;
  try {
    train(small_pendulum_run("td3", 800), o);
    ADD_FAILURE() << "an edit behind the checksum's back was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch"), std::string::npos) << e.what();
  }
  std::ofstream(latest, std::ios::binary) << saved;
  // another algorithm's or environment's name, or a configuration that builds other networks
  for (const auto& [key, value] : std::vector<std::pair<std::string, std::string>>{{"algo", "sac"}, {"env", "wire"}}) {
    edit_metadata(latest, key, value);
    EXPECT_THROW(train(small_pendulum_run("td3", 800), o), InputError) << key;
    std::ofstream(latest, std::ios::binary) << saved;
  }
  // an embedded configuration that eval --policy refuses is refused by --resume too
  for (const std::string value : {"[sac]\ntau = 5\n", "[train\n", "[run]\nseed = \"-1\"\n"}) {
    edit_metadata(latest, "config", value);
    try {
      train(small_pendulum_run("td3", 800), o);
      ADD_FAILURE() << "embedded config '" << value << "' was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("metadata config"), std::string::npos) << e.what();
    }
    std::ofstream(latest, std::ios::binary) << saved;
  }
  // the untouched checkpoint still resumes
  o.resume = true;
  EXPECT_EQ(train(small_pendulum_run("td3", 800), o), 0);
  const std::string final_path = o.out_dir + "/final.safetensors", policy = read_text_file(final_path);
  for (const std::string value : {"-1", "0", "4", "100000000", "99999999999", "3abc"}) {
    edit_metadata(final_path, "obs_dim", value);
    EXPECT_THROW(load_policy(final_path, nullptr), InputError) << value;
    std::ofstream(final_path, std::ios::binary) << policy;
  }
  for (const auto& [key, value] :
       std::vector<std::pair<std::string, std::string>>{{"env", "wire"}, {"algo", "ddpg"}, {"env", ""}}) {
    edit_metadata(final_path, key, value);
    EXPECT_THROW(load_policy(final_path, nullptr), InputError) << key << " = " << value;
    std::ofstream(final_path, std::ios::binary) << policy;
  }
  EXPECT_NO_THROW(load_policy(final_path, nullptr));
}

TEST(Trainer, ResumeRefusesProgressRowsUnderAnotherHeader) {
  // rows written under an extra or reordered column would be copied under the standard header
  // (and the next resume would refuse the file): the resume refuses it at once, the file kept
  for (const char* edit : {"extra", "reordered"}) {
    TrainOptions o;
    o.out_dir = dir(std::string("hdr_") + edit);
    ASSERT_EQ(train(small_pendulum_run("sac", 400), o), 0);
    const std::string path = o.out_dir + "/progress.csv";
    std::string text = read_text_file(path);
    const size_t eol = text.find('\n');
    std::string header = text.substr(0, eol);
    if (std::string(edit) == "extra") {
      header += ",extra";
      std::string rows = text.substr(eol);
      std::string out;
      for (size_t a = 1, b; a < rows.size(); a = b + 1) {  // one more cell per row
        b = rows.find('\n', a);
        out += "\n" + rows.substr(a, b - a) + ",0";
      }
      text = header + out + "\n";
    } else {
      const size_t c1 = header.find(','), c2 = header.find(',', c1 + 1);
      header = header.substr(c1 + 1, c2 - c1 - 1) + "," + header.substr(0, c1) + header.substr(c2);
      text = header + text.substr(eol);
    }
    std::ofstream(path) << text;
    o.resume = true;
    try {
      train(small_pendulum_run("sac", 600), o);
      ADD_FAILURE() << edit << ": accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("header"), std::string::npos) << e.what();
    }
    EXPECT_EQ(read_text_file(path), text) << edit;
  }
}

TEST(Trainer, ResumeWithoutCheckpointIsRefused) {
  TrainOptions o;
  o.out_dir = dir("empty");
  o.resume = true;
  EXPECT_THROW(train(small_pendulum_run("sac", 100), o), InputError);
}

TEST(Trainer, PendulumMatchesGymnasium) {
  // one step from theta = 0 (upright) with full torque: theta' = 3 / (m l^2) u dt = 0.3
  PendulumEnv env;
  env.reset(1);
  Eigen::VectorXd a(1);
  a << 1.0;
  double prev = env.theta(), prev_dot = env.theta_dot();
  const StepResult r = env.step(a);
  const double expected_dot = prev_dot + (3 * 10 / 2.0 * std::sin(prev) + 3.0 * 2.0) * 0.05;
  EXPECT_NEAR(env.theta_dot(), std::clamp(expected_dot, -8.0, 8.0), 1e-12);
  EXPECT_NEAR(env.theta(), prev + env.theta_dot() * 0.05, 1e-12);
  EXPECT_LE(r.reward, 0.0);
  for (int k = 1; k < 200; ++k) {
    const StepResult s = env.step(a);
    EXPECT_EQ(s.truncated, k == 199);
  }
}

namespace {

// holds the grip still: the wire stays straight
struct StillPolicy final : Agent {
  StillPolicy() : Agent(15, 1, DdpgConfig{}) {}
  std::string algo() const override { return "still"; }
  Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>&) override {
    return Eigen::VectorXf::Zero(1);
  }
  Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>&, bool, Rng&) override {
    return Eigen::VectorXf::Zero(1);
  }
  UpdateStats update(const Batch&, Rng&) override { return {}; }
  std::vector<nn::ParamRef> tensors() override { return {}; }
  std::vector<nn::ParamRef> policy_tensors() override { return {}; }
};

}  // namespace

TEST(Trainer, EvaluationOverAGoalSetCountsSuccesses) {
  Config c;
  c.wire.segments_per_metre = 300;
  c.task.episode_steps = 20;
  WireEnv env(c, {});
  const Eigen::VectorXd o = env.reset(0);
  const std::vector<double> straight(o.data(), o.data() + c.task.tracked_points - 2);
  Eigen::VectorXd a(1);
  a << -1.0;
  for (int k = 0; k < 20; ++k) env.step(a);
  const std::vector<double> bent = observed_curvature(env.model(), env.state());
  std::vector<Goal> goals(3);
  goals[0].curvature = straight;
  goals[1].curvature = bent;
  goals[2].curvature = straight;
  StillPolicy still;
  const EvalResult r = evaluate(still, env, 5, kEvalSeedBase, {}, &goals);  // goals 0 1 2 0 1
  ASSERT_EQ(r.success_steps.size(), 5u);
  EXPECT_EQ(r.success_steps, (std::vector<int>{0, -1, 0, 0, -1}));
  EXPECT_DOUBLE_EQ(r.success_rate, 0.6);
  EXPECT_LT(r.final_distances[0], 1e-6);  // the straight wire settles a little under gravity
  EXPECT_GT(r.final_distances[1], 0.1);
  EXPECT_NEAR(r.final_distance_mean, (r.final_distances[0] * 3 + 2 * r.final_distances[1]) / 5, 1e-12);
  EXPECT_EQ(r.returns.size(), 5u);
  EXPECT_DOUBLE_EQ(r.returns[0], 20 * c.task.reward_max);  // r_max - |0| every step
}

TEST(Presets, TheMujocoPresetIsTheBuiltInDefaultsBarSacRewardScale) {
  // what README and the preset files say about the hyper-parameters
  RunSpec builtin, mujoco, classes;
  Settings a, b, c;
  bind(a, builtin);
  bind(b, mujoco);
  bind(c, classes);
  b.load_file(std::string(DUCTILE_SOURCE_DIR) + "/agents/presets/rlpyt_mujoco.toml");
  c.load_file(std::string(DUCTILE_SOURCE_DIR) + "/agents/presets/rlpyt_defaults.toml");
  std::vector<std::string> differ_mujoco, differ_classes;
  for (const auto& f : a.fields()) {
    if (a.text(f.key) != b.text(f.key)) differ_mujoco.push_back(f.key);
    if (a.text(f.key) != c.text(f.key)) differ_classes.push_back(f.key);
  }
  EXPECT_EQ(differ_mujoco, (std::vector<std::string>{"sac.reward_scale"}));
  EXPECT_EQ(differ_classes, (std::vector<std::string>{"ddpg.batch_size", "ddpg.actor_lr", "td3.actor_lr"}));
}

TEST(Trainer, EveryAlgorithmTrainsOnEveryActionMode) {
  for (const char* mode : {"linear_angular", "linear_angular_compliance"})
    for (const std::string algo : {"ddpg", "td3", "sac"}) {
      RunSpec r = small_pendulum_run(algo, 60);
      r.env = "wire";
      r.wire.wire.segments_per_metre = 300;
      r.wire.task.action = mode;
      r.wire.task.mode = "goal_conditioned";
      r.wire.task.episode_steps = 25;
      r.train.eval_interval = 30;
      r.agents.ddpg.min_steps_learn = r.agents.td3.min_steps_learn = r.agents.sac.min_steps_learn = 20;
      TrainOptions o;
      o.out_dir = dir(std::string("modes_") + mode + "_" + algo);
      ASSERT_EQ(train(r, o), 0) << mode << " " << algo;
      RunSpec back;
      auto agent = load_policy(o.out_dir + "/final.safetensors", &back);
      EXPECT_EQ(agent->act_dim(), std::string(mode) == "linear_angular" ? 2 : 3);
      EXPECT_EQ(back.wire.task.action, mode);
    }
}

// a finished run whose steps are not a multiple of the evaluation interval ends with an extra
// evaluation row; resuming it (a requeued task that had already ended) keeps that row, so the
// run still reads as finished
TEST(Trainer, ResumingAFinishedRunKeepsItsLastOffScheduleRow) {
  TrainOptions o;
  o.out_dir = dir("finished_off_schedule");
  ASSERT_EQ(train(small_pendulum_run("td3", 500), o), 0);  // rows at 400 and 500
  const std::string before = read_text_file(o.out_dir + "/progress.csv");
  o.resume = true;
  ASSERT_EQ(train(small_pendulum_run("td3", 500), o), 0);
  const CsvTable t = read_csv_table(o.out_dir + "/progress.csv");
  ASSERT_EQ(t.rows.size(), 2u) << read_text_file(o.out_dir + "/progress.csv");
  EXPECT_EQ(t.rows.back()[t.column("env_steps", "progress.csv")], 500.0);
  EXPECT_EQ(read_text_file(o.out_dir + "/progress.csv"), before);
}
