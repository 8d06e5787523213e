// ductile — SAC (Haarnoja et al. 2018, with the learned temperature of the follow-up paper) with
// rlpyt's class defaults (agents/presets/): tanh-squashed Gaussian policy, twin critics, automatic entropy tuning.
#pragma once

#include "agents/agent.hpp"

namespace ductile {

struct SacConfig {
  double discount = 0.99;            ///< gamma
  int batch_size = 256;              ///< transitions per update
  int min_steps_learn = 10000;       ///< environment steps before the first update
  int updates_per_step = 1;          ///< gradient updates per environment step
  double tau = 0.005;                ///< target averaging of the critics
  double actor_lr = 3e-4;            ///< Adam learning rate of the policy
  double critic_lr = 3e-4;           ///< Adam learning rate of the critics and of log(alpha)
  int hidden1 = 256, hidden2 = 256;  ///< hidden layer sizes
  bool critic_layer_norm = false;    ///< LayerNorm after each hidden layer of the critics (RLPD)
  double initial_alpha = 1.0;        ///< starting temperature
  double reward_scale = 1.0;         ///< rewards are multiplied by this in the critics' targets
  double target_entropy = NAN;       ///< NaN: -dim(A)
  double log_std_min = -20.0;        ///< clamp of the policy's log std
  double log_std_max = 2.0;
  double pretrain_std = 0.75;  ///< std of the exploration before learning starts
};

/// A tanh-squashed Gaussian sample a = tanh(mu + sigma eps) and its log-probability.
struct SquashedSample {
  nn::Mat action;               ///< (act x B)
  Eigen::RowVectorXf log_prob;  ///< (B)
  nn::Mat u, sigma, eps;        ///< pre-squash sample, std, noise
  nn::Mat log_std;              ///< clamped log std
};
/// Samples with given noise; the log-probability includes the tanh correction
/// log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2 u)) (SAC paper, appendix C).
SquashedSample squashed_gaussian(const nn::Mat& mean, const nn::Mat& log_std_raw, const nn::Mat& eps, double lo,
                                 double hi);
/// The same into `s`, which keeps its storage from one batch to the next.
void squashed_gaussian_into(const Eigen::Ref<const nn::Mat>& mean, const Eigen::Ref<const nn::Mat>& log_std_raw,
                            const nn::Mat& eps, double lo, double hi, SquashedSample& s);
/// Gradients of a loss through the sample: given dL/da and dL/dlog_prob, returns dL/dmean and
/// dL/dlog_std_raw (zero where the clamp is active).
void squashed_gaussian_backward(const SquashedSample& s, const Eigen::Ref<const nn::Mat>& log_std_raw,
                                const nn::Mat& dL_da, const Eigen::RowVectorXf& dL_dlogp, double lo, double hi,
                                nn::Mat& dL_dmean, nn::Mat& dL_dlogstd);

class Sac : public Agent {
public:
  Sac(const SacConfig& c, int obs_dim, int act_dim, uint64_t seed);
  std::string algo() const override { return "sac"; }
  Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) override;
  Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) override;
  UpdateStats update(const Batch& b, Rng& rng) override;
  std::vector<nn::ParamRef> tensors() override;
  std::vector<nn::ParamRef> policy_tensors() override { return actor_.params("actor"); }

  float alpha() const { return std::exp(log_alpha_); }
  float target_entropy() const { return target_entropy_; }
  nn::MLP& actor() { return actor_; }

private:
  /// A reparameterised sample into `s` from the actor's output for a batch (and the raw log std
  /// into `raw_out`).
  void sample(const nn::Mat& out, Rng& rng, SquashedSample& s, nn::Mat* raw_out);
  SacConfig c_;
  Rng init_rng_;
  nn::MLP actor_, q1_, q1_t_, q2_, q2_t_;
  nn::Adam actor_opt_, q1_opt_, q2_opt_;
  float log_alpha_ = 0, log_alpha_grad_ = 0;
  nn::Adam alpha_opt_;
  float target_entropy_;
  struct Scratch {  // every intermediate of an update, sized by the first batch
    SquashedSample next, cur;
    nn::Tape next_tape;  ///< the actor's pass at the next observations
    nn::Mat eps, raw, x, x2, xa, ones, dL_da, dmean, dls, dout;
    Eigen::RowVectorXf qt1, qt2, qmin, y, v1, v2, dL_dlogp;
    CriticScratch critic[2];
  } s_;
};

}  // namespace ductile
