// ductile — DDPG (Lillicrap et al. 2016); defaults: rlpyt's MuJoCo example configuration (agents/presets/).
#pragma once

#include "agents/agent.hpp"

namespace ductile {

struct DdpgConfig {
  double discount = 0.99;            ///< gamma
  int batch_size = 100;              ///< transitions per update
  int min_steps_learn = 10000;       ///< environment steps before the first update
  int updates_per_step = 1;          ///< gradient updates per environment step
  double tau = 0.01;                 ///< target averaging: target <- tau online + (1 - tau) target
  int policy_delay = 1;              ///< actor and target update interval, in updates
  double actor_lr = 1e-3;            ///< Adam learning rate of the actor
  double critic_lr = 1e-3;           ///< Adam learning rate of the critic
  int hidden1 = 400, hidden2 = 300;  ///< hidden layer sizes of actor and critic
  bool critic_layer_norm = false;    ///< LayerNorm after each hidden layer of the critics (RLPD)
  double action_std = 0.1;           ///< std of the Gaussian exploration noise N(0, sigma)
};

class Ddpg : public Agent {
public:
  Ddpg(const DdpgConfig& c, int obs_dim, int act_dim, uint64_t seed);
  std::string algo() const override { return "ddpg"; }
  Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) override;
  Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) override;
  UpdateStats update(const Batch& b, Rng& rng) override;
  std::vector<nn::ParamRef> tensors() override;
  std::vector<nn::ParamRef> policy_tensors() override { return actor_.params("actor"); }

  // exposed for tests
  nn::MLP& actor() { return actor_; }
  nn::MLP& critic() { return critic_; }
  nn::MLP& critic_target() { return critic_t_; }
  nn::MLP& actor_target() { return actor_t_; }

private:
  DdpgConfig c_;
  Rng init_rng_;
  nn::MLP actor_, actor_t_, critic_, critic_t_;
  nn::Adam actor_opt_, critic_opt_;
  Counter updates_;
  struct Scratch {
    nn::Mat x, x2, xa, dq;
    Eigen::RowVectorXf y;
    CriticScratch critic;
  } s_;
};

}  // namespace ductile
