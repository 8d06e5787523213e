// DDPG: deterministic actor mu(s), critic Q(s, a), both with slowly tracking targets.
#include "agents/ddpg.hpp"

#include <cmath>

namespace ductile {

using nn::Activation;
using nn::Mat;

Ddpg::Ddpg(const DdpgConfig& c, int obs_dim, int act_dim, uint64_t seed)
    : Agent(obs_dim, act_dim, c),
      c_(c),
      init_rng_(seed),
      actor_(obs_dim, {c.hidden1, c.hidden2}, act_dim, Activation::ReLU, Activation::Tanh, init_rng_),
      actor_t_(actor_),
      critic_(obs_dim + act_dim, {c.hidden1, c.hidden2}, 1, Activation::ReLU, Activation::Identity, init_rng_,
              c.critic_layer_norm),
      critic_t_(critic_),
      actor_opt_(actor_.params("actor"), static_cast<float>(c.actor_lr)),
      critic_opt_(critic_.params("critic"), static_cast<float>(c.critic_lr)) {
  share_two_cores(large_networks(c), {&actor_, &actor_t_, &critic_, &critic_t_}, {&actor_opt_, &critic_opt_});
}

Eigen::VectorXf Ddpg::act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) { return actor_.predict(obs); }

Eigen::VectorXf Ddpg::act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool, Rng& rng) {
  Eigen::VectorXf a = actor_.predict(obs);
  add_exploration_noise(a, c_.action_std, rng);
  return a;
}

UpdateStats Ddpg::update(const Batch& b, Rng&) {
  UpdateStats st;
  const float B = static_cast<float>(b.reward.size());
  const float gamma = static_cast<float>(c_.discount);
  // critic: y = r + gamma (1 - terminated) Q'(s', mu'(s')); loss = mean (Q(s, a) - y)^2
  // every intermediate lives in s_, sized by the first batch: an update allocates nothing
  // for large networks, pairs of passes through different networks run on two cores, and the
  // large products of the rest are shared by the cores: each job writes only its own results, so
  // they are those of running the jobs one after the other
  const bool parallel = large_networks(c_);
  updates_.value += 1;
  const bool policy_step = static_cast<int64_t>(updates_.value) % c_.policy_delay == 0;
  // the target policy's action, and the actor's for its update (the critic's fit does not touch
  // the actor)
  run_pair(
      parallel, [&] { concat_rows_into(s_.x2, b.next_obs, actor_t_.forward(b.next_obs)); },
      [&] {
        if (policy_step) concat_rows_into(s_.xa, b.obs, actor_.forward(b.obs));
      });
  // the target critic, and the critic's forward pass for its fit (which needs the targets only
  // after it)
  concat_rows_into(s_.x, b.obs, b.act);
  run_pair(
      parallel,
      [&] {
        const Mat& q2 = critic_t_.forward(s_.x2);
        s_.y = b.reward.transpose().array() + gamma * (1.0f - b.terminated.transpose().array()) * q2.row(0).array();
      },
      [&] { critic_forward(critic_, s_.x, s_.critic); });
  const CriticFit fit = fit_critic(critic_, critic_opt_, s_.y, s_.critic);
  st.critic_loss = fit.loss;
  st.q_mean = fit.q_mean;
  st.critic_grad_norm = fit.grad_norm;
  // actor: loss = -mean Q(s, mu(s)), the deterministic policy gradient, eq. (4) of the seed paper
  if (policy_step) {
    actor_opt_.zero_grad();
    st.actor_loss = -critic_.forward(s_.xa).mean();
    s_.dq.setConstant(1, b.obs.cols(), -1.0f / B);
    const Mat& dx = critic_.backward(s_.dq, false);  // dL/d(s, a) only
    actor_.backward(dx.bottomRows(act_dim_), true, false);
    st.actor_grad_norm = grad_norm(actor_opt_);
    actor_opt_.step();
    // target averaging
    run_pair(
        parallel, [&] { actor_t_.soft_update_from(actor_, static_cast<float>(c_.tau)); },
        [&] { critic_t_.soft_update_from(critic_, static_cast<float>(c_.tau)); });
  }
  return st;
}

std::vector<nn::ParamRef> Ddpg::tensors() {
  std::vector<nn::ParamRef> t = actor_.params("actor");
  for (auto& p : actor_t_.params("actor_target")) t.push_back(p);
  for (auto& p : critic_.params("critic")) t.push_back(p);
  for (auto& p : critic_t_.params("critic_target")) t.push_back(p);
  append_adam(t, actor_opt_, "adam.actor");
  append_adam(t, critic_opt_, "adam.critic");
  t.push_back(updates_.ref("updates"));
  return t;
}

}  // namespace ductile
