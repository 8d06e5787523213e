// ductile — TD3 (Fujimoto et al. 2018); defaults: rlpyt's MuJoCo example configuration (agents/presets/).
#pragma once

#include "agents/agent.hpp"

namespace ductile {

struct Td3Config {
  double discount = 0.99;            ///< gamma
  int batch_size = 100;              ///< transitions per update
  int min_steps_learn = 10000;       ///< environment steps before the first update
  int updates_per_step = 1;          ///< gradient updates per environment step
  double tau = 0.005;                ///< target averaging
  int policy_delay = 2;              ///< actor and target update interval, in critic updates
  double actor_lr = 1e-3;            ///< Adam learning rate of the actor
  double critic_lr = 1e-3;           ///< Adam learning rate of both critics
  int hidden1 = 400, hidden2 = 300;  ///< hidden layer sizes
  bool critic_layer_norm = false;    ///< LayerNorm after each hidden layer of the critics (RLPD)
  double action_std = 0.1;           ///< exploration noise std once learning has started
  double pretrain_std = 0.5;         ///< exploration noise std before learning starts
  double target_noise_std = 0.2;     ///< target policy smoothing noise std
  double target_noise_clip = 0.5;    ///< target policy smoothing noise clip
};

class Td3 : public Agent {
public:
  Td3(const Td3Config& c, int obs_dim, int act_dim, uint64_t seed);
  std::string algo() const override { return "td3"; }
  Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) override;
  Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) override;
  UpdateStats update(const Batch& b, Rng& rng) override;
  std::vector<nn::ParamRef> tensors() override;
  std::vector<nn::ParamRef> policy_tensors() override { return actor_.params("actor"); }

  /// Target action with clipped smoothing noise: clip(mu'(s') + clip(N(0, s), -c, c), -1, 1).
  nn::Mat target_action(const nn::Mat& next_obs, Rng& rng);
  void target_action_into(const nn::Mat& next_obs, Rng& rng, nn::Mat& a);
  nn::MLP& actor() { return actor_; }
  nn::MLP& actor_target() { return actor_t_; }
  int64_t updates() const { return static_cast<int64_t>(updates_.value); }

private:
  Td3Config c_;
  Rng init_rng_;
  nn::MLP actor_, actor_t_, q1_, q1_t_, q2_, q2_t_;
  nn::Adam actor_opt_, q1_opt_, q2_opt_;
  Counter updates_;
  struct Scratch {
    nn::Mat a2, x, x2, xa, dq;
    Eigen::RowVectorXf qt1, qt2, qmin, y;
    CriticScratch critic[2];
  } s_;
};

}  // namespace ductile
