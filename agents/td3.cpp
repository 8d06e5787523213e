// TD3: twin critics with a min target, target policy smoothing, delayed actor and target updates.
#include "agents/td3.hpp"

#include <algorithm>
#include <cmath>

namespace ductile {

using nn::Activation;
using nn::Mat;

Td3::Td3(const Td3Config& c, int obs_dim, int act_dim, uint64_t seed)
    : Agent(obs_dim, act_dim, c),
      c_(c),
      init_rng_(seed),
      actor_(obs_dim, {c.hidden1, c.hidden2}, act_dim, Activation::ReLU, Activation::Tanh, init_rng_),
      actor_t_(actor_),
      q1_(obs_dim + act_dim, {c.hidden1, c.hidden2}, 1, Activation::ReLU, Activation::Identity, init_rng_,
          c.critic_layer_norm),
      q1_t_(q1_),
      q2_(obs_dim + act_dim, {c.hidden1, c.hidden2}, 1, Activation::ReLU, Activation::Identity, init_rng_,
          c.critic_layer_norm),
      q2_t_(q2_),
      actor_opt_(actor_.params("actor"), static_cast<float>(c.actor_lr)),
      q1_opt_(q1_.params("q1"), static_cast<float>(c.critic_lr)),
      q2_opt_(q2_.params("q2"), static_cast<float>(c.critic_lr)) {
  share_two_cores(large_networks(c), {&actor_, &actor_t_, &q1_, &q1_t_, &q2_, &q2_t_},
                  {&actor_opt_, &q1_opt_, &q2_opt_});
}

Eigen::VectorXf Td3::act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) { return actor_.predict(obs); }

Eigen::VectorXf Td3::act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) {
  Eigen::VectorXf a = actor_.predict(obs);
  add_exploration_noise(a, pretrain ? c_.pretrain_std : c_.action_std, rng);
  return a;
}

Mat Td3::target_action(const Mat& next_obs, Rng& rng) {
  Mat a;
  target_action_into(next_obs, rng, a);
  return a;
}

void Td3::target_action_into(const Mat& next_obs, Rng& rng, Mat& a) {
  a = actor_t_.forward(next_obs);
  const float clip = static_cast<float>(c_.target_noise_clip);
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    const float noise = std::clamp(static_cast<float>(c_.target_noise_std * rng.normal()), -clip, clip);
    a.data()[i] = std::clamp(a.data()[i] + noise, -1.0f, 1.0f);
  }
}

UpdateStats Td3::update(const Batch& b, Rng& rng) {
  UpdateStats st;
  const float B = static_cast<float>(b.reward.size());
  // y = r + gamma (1 - terminated) min(Q1', Q2')(s', a~')
  // every intermediate lives in s_, sized by the first batch: an update allocates nothing
  // for large networks, pairs of passes through different networks run on two cores, and the
  // large products of the rest are shared by the cores: each job writes only its own results, so
  // they are those of running the jobs one after the other
  const bool parallel = large_networks(c_);
  updates_.value += 1;
  const bool policy_step = static_cast<int64_t>(updates_.value) % c_.policy_delay == 0;
  // the target policy's action, and the actor's for its update (the fits do not touch the actor)
  run_pair(
      parallel, [&] { target_action_into(b.next_obs, rng, s_.a2); },
      [&] {
        if (policy_step) concat_rows_into(s_.xa, b.obs, actor_.forward(b.obs));
      });
  concat_rows_into(s_.x2, b.next_obs, s_.a2);
  run_pair(
      parallel, [&] { s_.qt1 = q1_t_.forward(s_.x2).row(0); }, [&] { s_.qt2 = q2_t_.forward(s_.x2).row(0); });
  s_.qmin = s_.qt1.cwiseMin(s_.qt2);
  s_.y = b.reward.transpose().array() +
         static_cast<float>(c_.discount) * (1.0f - b.terminated.transpose().array()) * s_.qmin.array();
  concat_rows_into(s_.x, b.obs, b.act);
  CriticFit fit[2];
  run_pair(
      parallel, [&] { fit[0] = fit_critic(q1_, q1_opt_, s_.x, s_.y, s_.critic[0]); },
      [&] { fit[1] = fit_critic(q2_, q2_opt_, s_.x, s_.y, s_.critic[1]); });
  st.critic_loss = fit[0].loss + fit[1].loss;
  st.q_mean = fit[0].q_mean;
  st.critic_grad_norm = fit[0].grad_norm;
  if (policy_step) {
    // actor: maximise Q1(s, mu(s)), Q1 after its fit
    actor_opt_.zero_grad();
    st.actor_loss = -q1_.forward(s_.xa).mean();
    s_.dq.setConstant(1, b.obs.cols(), -1.0f / B);
    const Mat& dx = q1_.backward(s_.dq, false);  // dL/d(s, a) only
    actor_.backward(dx.bottomRows(act_dim_), true, false);
    st.actor_grad_norm = grad_norm(actor_opt_);
    actor_opt_.step();
    const float tau = static_cast<float>(c_.tau);
    run_pair(
        parallel,
        [&] {
          actor_t_.soft_update_from(actor_, tau);
          q1_t_.soft_update_from(q1_, tau);
        },
        [&] { q2_t_.soft_update_from(q2_, tau); });
  }
  return st;
}

std::vector<nn::ParamRef> Td3::tensors() {
  std::vector<nn::ParamRef> t;
  const std::pair<nn::MLP*, const char*> nets[] = {{&actor_, "actor"}, {&actor_t_, "actor_target"},
                                                   {&q1_, "q1"},       {&q1_t_, "q1_target"},
                                                   {&q2_, "q2"},       {&q2_t_, "q2_target"}};
  for (const auto& [net, name] : nets)
    for (auto& p : net->params(name)) t.push_back(p);
  append_adam(t, actor_opt_, "adam.actor");
  append_adam(t, q1_opt_, "adam.q1");
  append_adam(t, q2_opt_, "adam.q2");
  t.push_back(updates_.ref("updates"));
  return t;
}

}  // namespace ductile
