// TD3's smoothing and delay, SAC's log-probability and temperature, and a short learning test
// of every algorithm on a one-step task with a known optimum.
#include <gtest/gtest.h>

#include <cmath>

#include "agents/registry.hpp"
#include "core/task/env.hpp"
#include "core/model/material.hpp"

using namespace ductile;
using nn::Mat;

namespace {

// one-step task: observe x in [-1, 1], reward -(a - 0.5 x)^2, then the episode terminates
struct TargetTask {
  Rng rng{11};
  Eigen::VectorXf obs() { return Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1))); }
  static float reward(float x, float a) { return -(a - 0.5f * x) * (a - 0.5f * x); }
};

AgentConfigs small_configs() {
  AgentConfigs c;
  c.ddpg.hidden1 = c.ddpg.hidden2 = 32;
  c.td3.hidden1 = c.td3.hidden2 = 32;
  c.sac.hidden1 = c.sac.hidden2 = 32;
  c.ddpg.min_steps_learn = c.td3.min_steps_learn = c.sac.min_steps_learn = 200;
  c.ddpg.batch_size = c.td3.batch_size = c.sac.batch_size = 64;
  return c;
}

double learn_target_task(const std::string& algo, int steps) {
  auto agent = make_agent(algo, small_configs(), 1, 1, 3);
  ReplayBuffer rb(1, 1, 10000);
  TargetTask task;
  Rng rng(5);
  Batch b;
  for (int s = 0; s < steps; ++s) {
    const Eigen::VectorXf o = task.obs();
    const Eigen::VectorXf a = agent->act_explore(o, s < agent->min_steps_learn(), rng);
    rb.add(o, a, TargetTask::reward(o[0], a[0]), o, true, false);
    if (s >= agent->min_steps_learn()) {
      rb.sample(agent->batch_size(), rng, b);
      agent->update(b, rng);
    }
  }
  double err = 0;
  for (int i = 0; i <= 20; ++i) {
    const float x = -1.0f + 0.1f * i;
    err += std::abs(agent->act_deterministic(Eigen::VectorXf::Constant(1, x))[0] - 0.5f * x);
  }
  return err / 21;
}

}  // namespace

TEST(Learning, DdpgSolvesTheOneStepTask) { EXPECT_LT(learn_target_task("ddpg", 2500), 0.08); }
TEST(Learning, Td3SolvesTheOneStepTask) { EXPECT_LT(learn_target_task("td3", 2500), 0.08); }
TEST(Learning, SacSolvesTheOneStepTask) { EXPECT_LT(learn_target_task("sac", 2500), 0.08); }

TEST(Learning, SameSeedSameParameters) {
  auto run = [] {
    auto agent = make_agent("td3", small_configs(), 1, 1, 9);
    ReplayBuffer rb(1, 1, 1000);
    Rng rng(1);
    Batch b;
    for (int i = 0; i < 300; ++i) {
      Eigen::VectorXf o = Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1)));
      rb.add(o, agent->act_explore(o, true, rng), 0.5f, o, true, false);
    }
    for (int i = 0; i < 50; ++i) {
      rb.sample(64, rng, b);
      agent->update(b, rng);
    }
    return agent->act_deterministic(Eigen::VectorXf::Constant(1, 0.3f))[0];
  };
  EXPECT_EQ(run(), run());
}

TEST(Td3, TargetSmoothingNoiseIsClippedAndActionsBounded) {
  Td3Config c;
  c.hidden1 = c.hidden2 = 16;
  Td3 agent(c, 2, 1, 1);
  Rng rng(2);
  const Mat obs = Mat::Random(2, 4000);
  const Mat mu = agent.actor_target().predict(obs);
  const Mat a = agent.target_action(obs, rng);
  double sum = 0, sq = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    ASSERT_LE(std::abs(a(i)), 1.0f);
    const float noise = a(i) - mu(i);
    if (std::abs(mu(i)) < 0.3f) {  // far from the action bounds: the noise itself
      EXPECT_LE(std::abs(noise), 0.5f + 1e-6f);
      sum += noise;
      sq += noise * noise;
      ++n;
    }
  }
  ASSERT_GT(n, 1000);
  EXPECT_NEAR(sum / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(sq / n), 0.19, 0.02);  // std 0.2 slightly reduced by the clip at 2.5 sigma
}

TEST(Td3, ActorAndTargetsUpdateEverySecondCriticUpdate) {
  Td3Config c;
  c.hidden1 = c.hidden2 = 16;
  Td3 agent(c, 1, 1, 1);
  Batch b;
  b.obs = Mat::Random(1, 8);
  b.act = Mat::Random(1, 8);
  b.next_obs = Mat::Random(1, 8);
  b.reward = Eigen::VectorXf::Random(8);
  b.terminated = Eigen::VectorXf::Zero(8);
  Rng rng(3);
  const Mat w0 = agent.actor().layers()[0].W, t0 = agent.actor_target().layers()[0].W;
  UpdateStats s1 = agent.update(b, rng);
  EXPECT_TRUE(std::isnan(s1.actor_loss));
  EXPECT_EQ(agent.actor().layers()[0].W, w0) << "no actor update on the first critic update";
  EXPECT_EQ(agent.actor_target().layers()[0].W, t0);
  UpdateStats s2 = agent.update(b, rng);
  EXPECT_FALSE(std::isnan(s2.actor_loss));
  EXPECT_NE(agent.actor().layers()[0].W, w0);
  EXPECT_NE(agent.actor_target().layers()[0].W, t0);
}

TEST(Sac, LogProbabilityMatchesTheChangeOfVariables) {
  // log pi(a) = log N(u; mu, sigma) - log(1 - tanh(u)^2), checked against the direct formula
  Mat mean(2, 3), raw(2, 3), eps(2, 3);
  mean << 0.3f, -1.2f, 2.0f, 0.0f, 0.5f, -0.7f;
  raw << -0.5f, 0.2f, 1.0f, -1.5f, 0.0f, 3.0f;  // the last is clamped to 2
  eps << 0.1f, -1.0f, 0.7f, 2.0f, -0.3f, 0.4f;
  const SquashedSample s = squashed_gaussian(mean, raw, eps, -20, 2);
  for (int b = 0; b < 3; ++b) {
    double lp = 0;
    for (int i = 0; i < 2; ++i) {
      const double ls = std::min(2.0, static_cast<double>(raw(i, b))), sd = std::exp(ls);
      const double u = mean(i, b) + sd * eps(i, b);
      lp += -0.5 * std::pow((u - mean(i, b)) / sd, 2) - ls - 0.5 * std::log(2 * kPi) -
            std::log(1 - std::pow(std::tanh(u), 2));
      EXPECT_NEAR(s.action(i, b), std::tanh(u), 1e-6);
    }
    EXPECT_NEAR(s.log_prob[b], lp, 1e-4) << b;
  }
}

TEST(Sac, SampleGradientsMatchFiniteDifferences) {
  Mat mean(2, 2), raw(2, 2), eps(2, 2), wa(2, 2);
  mean << 0.3f, -0.4f, 0.8f, 0.1f;
  raw << -0.5f, 0.2f, 0.6f, -1.0f;
  eps << 0.5f, -1.0f, 0.7f, 0.2f;
  wa << 1.0f, -0.5f, 0.25f, 2.0f;
  const Eigen::RowVectorXf wl = (Eigen::RowVectorXf(2) << 0.3f, -0.7f).finished();
  auto loss = [&](const Mat& m, const Mat& r) {
    const SquashedSample s = squashed_gaussian(m, r, eps, -20, 2);
    return static_cast<double>((s.action.array() * wa.array()).sum() + (s.log_prob.array() * wl.array()).sum());
  };
  const SquashedSample s = squashed_gaussian(mean, raw, eps, -20, 2);
  Mat dm, dl;
  squashed_gaussian_backward(s, raw, wa, wl, -20, 2, dm, dl);
  const float h = 1e-3f;
  for (int i = 0; i < 4; ++i) {
    Mat mp = mean, mm = mean, rp = raw, rm = raw;
    mp(i) += h;
    mm(i) -= h;
    rp(i) += h;
    rm(i) -= h;
    EXPECT_NEAR(dm(i), (loss(mp, raw) - loss(mm, raw)) / (2 * h), 2e-3) << i;
    EXPECT_NEAR(dl(i), (loss(mean, rp) - loss(mean, rm)) / (2 * h), 2e-3) << i;
  }
}

TEST(Sac, TemperatureFallsWhenTheEntropyIsAboveTarget) {
  SacConfig c;
  c.hidden1 = c.hidden2 = 16;
  Sac agent(c, 1, 1, 1);
  EXPECT_FLOAT_EQ(agent.alpha(), 1.0f);
  EXPECT_FLOAT_EQ(agent.target_entropy(), -1.0f);
  Batch b;
  b.obs = Mat::Random(1, 32);
  b.act = Mat::Random(1, 32);
  b.next_obs = Mat::Random(1, 32);
  b.reward = Eigen::VectorXf::Zero(32);
  b.terminated = Eigen::VectorXf::Zero(32);
  Rng rng(4);
  // a fresh policy has std ~ 1: entropy well above -1, so log alpha must decrease by lr per step
  const UpdateStats s = agent.update(b, rng);
  EXPECT_NEAR(s.alpha, std::exp(-3e-4f), 1e-6);
}

namespace {

// every transition goes back to a state like it with reward 1 and terminated = 0, so Q(s, a)
// must approach 1 / (1 - gamma) = 2 at gamma 0.5; with terminated = 1 it must stay at 1
double learned_value(const std::string& algo, bool terminated) {
  AgentConfigs c = small_configs();
  c.ddpg.discount = c.td3.discount = c.sac.discount = 0.5;
  c.sac.initial_alpha = 1e-6;  // the soft value is the plain value
  auto agent = make_agent(algo, c, 1, 1, 3);
  ReplayBuffer rb(1, 1, 4000);
  Rng rng(8);
  for (int i = 0; i < 4000; ++i) {
    const Eigen::VectorXf o = Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1)));
    const Eigen::VectorXf a = Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1)));
    rb.add(o, a, 1.0f, Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1))), terminated, false);
  }
  Batch b;
  double q = 0;
  int n = 0;
  for (int u = 0; u < 3000; ++u) {
    rb.sample(64, rng, b);
    const UpdateStats st = agent->update(b, rng);
    EXPECT_TRUE(std::isfinite(st.critic_loss) && std::isfinite(st.q_mean) && std::isfinite(st.critic_grad_norm));
    if (!std::isnan(st.actor_loss)) {
      EXPECT_TRUE(std::isfinite(st.actor_grad_norm));
    }
    if (u >= 2900) q += st.q_mean, ++n;
  }
  return q / n;
}

}  // namespace

TEST(Learning, NonTerminalTransitionsBootstrapInEveryAlgorithm) {
  for (const std::string algo : {"ddpg", "td3", "sac"}) {
    EXPECT_NEAR(learned_value(algo, false), 2.0, 0.2) << algo;
    EXPECT_NEAR(learned_value(algo, true), 1.0, 0.1) << algo;
  }
}

TEST(Learning, StatisticsAreComputedWhereTheyApply) {
  auto agent = make_agent("sac", small_configs(), 1, 1, 3);
  ReplayBuffer rb(1, 1, 500);
  Rng rng(2);
  for (int i = 0; i < 500; ++i) {
    const Eigen::VectorXf o = Eigen::VectorXf::Constant(1, static_cast<float>(rng.uniform(-1, 1)));
    rb.add(o, agent->act_explore(o, true, rng), 0.1f, o, false, false);
  }
  Batch b;
  rb.sample(64, rng, b);
  const UpdateStats s = agent->update(b, rng);
  for (float v : {s.critic_loss, s.actor_loss, s.q_mean, s.critic_grad_norm, s.actor_grad_norm, s.alpha, s.entropy})
    EXPECT_TRUE(std::isfinite(v));
  auto td3 = make_agent("td3", small_configs(), 1, 1, 3);
  const UpdateStats t = td3->update(b, rng);  // the first update is critic-only (policy delay 2)
  EXPECT_TRUE(std::isnan(t.actor_loss) && std::isnan(t.actor_grad_norm) && std::isnan(t.entropy));
  EXPECT_TRUE(std::isfinite(t.critic_loss) && std::isfinite(t.q_mean));
}
