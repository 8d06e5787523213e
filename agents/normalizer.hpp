// ductile — observation normalisation: running mean and variance of the observations a run
// collects (Welford's update, float32 state), applied to every observation an agent sees, in
// acting and in learning (y = clip((x - mean) / sqrt(var + 1e-8), -10, 10)), and frozen outside
// training. It wraps any algorithm (NormalizedAgent), so that the algorithms stay as they are, and
// its state is three tensors of the checkpoint (obs_norm.count, obs_norm.mean, obs_norm.m2).
#pragma once

#include <Eigen/Core>
#include <memory>

#include "agents/agent.hpp"

namespace ductile {

class ObsNormalizer {
public:
  explicit ObsNormalizer(int dim);
  /// Adds one observation to the statistics.
  void observe(const Eigen::Ref<const Eigen::VectorXf>& x);
  /// The normalised observation(s): a vector, or a matrix of one observation per column.
  void apply(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf& out) const;
  float count() const { return count_(0); }
  const Eigen::VectorXf& mean() const { return mean_; }
  /// The variance (m2 / count; 1 before two observations).
  Eigen::VectorXf variance() const;
  /// count (1), mean (dim), m2 (dim): the checkpoint's tensors
  void append_tensors(std::vector<nn::ParamRef>& t);

  static constexpr float kClip = 10.0f;
  static constexpr float kEps = 1e-8f;
  /// The float32 state counts exactly and adds each observation's share to m2 accurately up to
  /// here; a run that would observe more is refused (train.normalize_obs with train.steps above it).
  static constexpr int kMaxCount = 1 << 22;

private:
  Eigen::VectorXf count_, mean_, m2_;
  Eigen::VectorXf grad_count_, grad_mean_, grad_m2_;  // unused: checkpoints read ParamRef's grad
};

/// Any agent with its observations normalised (train.normalize_obs).
class NormalizedAgent final : public Agent {
public:
  explicit NormalizedAgent(std::unique_ptr<Agent> inner);
  std::string algo() const override { return inner_->algo(); }
  Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) override;
  Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) override;
  UpdateStats update(const Batch& batch, Rng& rng) override;
  std::vector<nn::ParamRef> tensors() override;
  std::vector<nn::ParamRef> policy_tensors() override;
  void observe(const Eigen::Ref<const Eigen::VectorXf>& obs) override { norm_.observe(obs); }
  const ObsNormalizer& normalizer() const { return norm_; }

private:
  std::unique_ptr<Agent> inner_;
  ObsNormalizer norm_;
  Batch scaled_;  ///< the minibatch normalised, kept from one update to the next
  Eigen::MatrixXf one_;
};

}  // namespace ductile
