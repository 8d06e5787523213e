// Observation normalisation: Welford's statistics against a direct computation, the clip, a run's
// statistics in its checkpoint (counted over the training steps only: frozen at evaluation),
// used by the loaded policy, and a byte-for-byte resume.
#include <gtest/gtest.h>

#include <filesystem>

#include "agents/checkpoint.hpp"
#include "agents/normalizer.hpp"
#include "agents/registry.hpp"
#include "agents/trainer.hpp"
#include "core/util/io.hpp"

using namespace ductile;
namespace fs = std::filesystem;

namespace {

RunSpec small_run(int steps) {
  RunSpec r;
  r.algo = "sac";
  r.env = "pendulum";
  r.seed = 9;
  r.train.steps = steps;
  r.train.eval_interval = 400;
  r.train.checkpoint_interval = 400;
  r.train.eval_episodes = 2;
  r.train.normalize_obs = true;
  r.agents.sac.hidden1 = r.agents.sac.hidden2 = 16;
  r.agents.sac.min_steps_learn = 300;
  return r;
}

std::string run_dir(const std::string& name) {
  const auto d = fs::temp_directory_path() / "ductile_normalizer_test" / name;
  fs::remove_all(d);
  return d.string();
}

}  // namespace

TEST(ObsNormalizer, MeanAndVarianceOfTheObservations) {
  Rng rng(1);
  ObsNormalizer n(3);
  std::vector<Eigen::VectorXf> xs;
  for (int i = 0; i < 500; ++i) {
    Eigen::VectorXf x(3);
    x << static_cast<float>(5 + 2 * rng.normal()), static_cast<float>(-300 + 40 * rng.normal()),
        static_cast<float>(1e-3 * rng.normal());
    xs.push_back(x);
    n.observe(x);
  }
  // the same by the two-pass formula, in double
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(3), var = Eigen::VectorXd::Zero(3);
  for (const auto& x : xs) mean += x.cast<double>();
  mean /= xs.size();
  for (const auto& x : xs) var += (x.cast<double>() - mean).cwiseAbs2();
  var /= xs.size();
  EXPECT_EQ(n.count(), 500.0f);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(n.mean()[i], mean[i], 1e-5 * std::max(1.0, std::abs(mean[i])));
    EXPECT_NEAR(n.variance()[i], var[i], 1e-4 * var[i]);
  }
  Eigen::MatrixXf out;
  n.apply(xs[0], out);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(out(i, 0), (xs[0][i] - mean[i]) / std::sqrt(var[i] + ObsNormalizer::kEps), 1e-3 * std::abs(out(i, 0)));
  Eigen::VectorXf far = xs[0];
  far[1] = 1e6f;
  n.apply(far, out);
  EXPECT_EQ(out(1, 0), ObsNormalizer::kClip);
}

TEST(ObsNormalizer, FewerThanTwoObservationsLeaveTheScale) {
  ObsNormalizer n(2);
  Eigen::VectorXf x(2);
  x << 3, 4;
  n.observe(x);
  Eigen::MatrixXf out;
  n.apply(x, out);
  EXPECT_FLOAT_EQ(out(0, 0), 0.0f);  // centred, unit variance until a second observation
  EXPECT_EQ(n.variance(), Eigen::VectorXf::Ones(2));
}

TEST(ObsNormalizer, ARunsStatisticsAreInItsCheckpointAndThePolicyUsesThem) {
  TrainOptions o;
  o.out_dir = run_dir("run");
  o.quiet = true;
  ASSERT_EQ(train(small_run(800), o), 0);
  const CheckpointData ck = load_checkpoint(o.out_dir + "/final.safetensors");
  ASSERT_TRUE(ck.tensors.count("obs_norm.mean") && ck.tensors.count("obs_norm.m2") && ck.tensors.count("obs_norm.count"));
  float count = 0;
  std::memcpy(&count, ck.tensors.at("obs_norm.count").bytes.data(), 4);
  EXPECT_EQ(count, 800.0f);  // one per training step: evaluation episodes do not count (frozen)
  auto policy = load_policy(o.out_dir + "/final.safetensors", nullptr);
  auto* norm = dynamic_cast<NormalizedAgent*>(policy.get());
  ASSERT_NE(norm, nullptr);
  EXPECT_EQ(norm->normalizer().count(), 800.0f);
  // pendulum's observation [cos, sin, angular velocity]: the velocity's spread is far from 1
  EXPECT_GT(norm->normalizer().variance()[2], 2.0f);
  // the policy acts on the normalised observation: the same network without the statistics acts
  // otherwise
  RunSpec plain = small_run(800);
  plain.train.normalize_obs = false;
  auto bare = make_run_agent(plain, 3, 1, 0);
  std::vector<nn::ParamRef> inner = bare->tensors();
  restore_tensors(ck, inner, "final");  // the same networks, read without obs_norm.*
  const Eigen::Vector3f obs(0.3f, -0.9f, 4.0f);
  Eigen::MatrixXf scaled;
  norm->normalizer().apply(obs, scaled);
  EXPECT_EQ(policy->act_deterministic(obs), bare->act_deterministic(scaled.col(0)));
  EXPECT_NE(policy->act_deterministic(obs), bare->act_deterministic(obs));
}

TEST(ObsNormalizer, ARunWithNormalisationResumesByteForByte) {
  TrainOptions whole, part;
  whole.out_dir = run_dir("whole");
  part.out_dir = run_dir("part");
  whole.quiet = part.quiet = true;
  ASSERT_EQ(train(small_run(1200), whole), 0);
  ASSERT_EQ(train(small_run(700), part), 0);
  part.resume = true;
  ASSERT_EQ(train(small_run(1200), part), 0);
  for (const char* f : {"/final.safetensors", "/latest.safetensors"})
    EXPECT_TRUE(read_text_file(whole.out_dir + f, 1ull << 30) == read_text_file(part.out_dir + f, 1ull << 30)) << f;
}

TEST(ObsNormalizer, LearningSeesTheNormalisedBatch) {
  // the wrapper's update equals the bare algorithm's update on the batch normalised beforehand
  AgentConfigs cfg;
  cfg.td3.hidden1 = cfg.td3.hidden2 = 16;
  NormalizedAgent wrapped(make_agent("td3", cfg, 3, 1, 7));
  auto bare = make_agent("td3", cfg, 3, 1, 7);
  Rng data(2);
  for (int i = 0; i < 50; ++i) {
    Eigen::Vector3f x(static_cast<float>(data.normal()), static_cast<float>(3 + data.normal()),
                      static_cast<float>(20 * data.normal()));
    wrapped.observe(x);
  }
  Batch b;
  b.obs = Eigen::MatrixXf::Random(3, 8) * 10.0f;
  b.next_obs = Eigen::MatrixXf::Random(3, 8) * 10.0f;
  b.act = Eigen::MatrixXf::Random(1, 8).cwiseMax(-1.0f).cwiseMin(1.0f);
  b.reward = Eigen::VectorXf::Random(8);
  b.terminated = Eigen::VectorXf::Zero(8);
  Batch pre = b;
  wrapped.normalizer().apply(b.obs, pre.obs);
  wrapped.normalizer().apply(b.next_obs, pre.next_obs);
  Rng r1(11), r2(11);
  for (int u = 0; u < 3; ++u) {
    wrapped.update(b, r1);
    bare->update(pre, r2);
  }
  const auto a = wrapped.tensors(), c = bare->tensors();
  ASSERT_EQ(a.size(), c.size() + 3);  // and obs_norm.count, .mean, .m2
  for (size_t i = 0; i < c.size(); ++i)
    EXPECT_TRUE(std::equal(a[i].value, a[i].value + a[i].size, c[i].value)) << c[i].name;
  // and on the raw batch the bare algorithm learns otherwise
  auto raw = make_agent("td3", cfg, 3, 1, 7);
  Rng r3(11);
  for (int u = 0; u < 3; ++u) raw->update(b, r3);
  const auto d = raw->tensors();
  bool differs = false;
  for (size_t i = 0; i < c.size(); ++i) differs = differs || !std::equal(d[i].value, d[i].value + d[i].size, c[i].value);
  EXPECT_TRUE(differs);
}

TEST(ObsNormalizer, LongRunsAndChangedOptionsAreRefused) {
  RunSpec r = small_run(ObsNormalizer::kMaxCount + 1);
  TrainOptions o;
  o.out_dir = run_dir("long");
  EXPECT_THROW(train(r, o), ConfigError);
  // a resumed run keeps its learning options
  TrainOptions a;
  a.out_dir = run_dir("options");
  a.quiet = true;
  ASSERT_EQ(train(small_run(400), a), 0);
  a.resume = true;
  RunSpec off = small_run(800);
  off.train.normalize_obs = false;
  EXPECT_THROW(train(off, a), ConfigError);
}
