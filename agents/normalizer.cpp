// ductile — observation normalisation (see normalizer.hpp).
#include "agents/normalizer.hpp"

#include <cmath>

namespace ductile {

ObsNormalizer::ObsNormalizer(int dim)
    : count_(Eigen::VectorXf::Zero(1)),
      mean_(Eigen::VectorXf::Zero(dim)),
      m2_(Eigen::VectorXf::Zero(dim)),
      grad_count_(Eigen::VectorXf::Zero(1)),
      grad_mean_(Eigen::VectorXf::Zero(dim)),
      grad_m2_(Eigen::VectorXf::Zero(dim)) {}

void ObsNormalizer::observe(const Eigen::Ref<const Eigen::VectorXf>& x) {
  // Welford: mean += d / n, m2 += d * (x - mean)
  count_(0) += 1.0f;
  const Eigen::VectorXf d = x - mean_;
  mean_ += d / count_(0);
  m2_ += d.cwiseProduct(x - mean_);
}

Eigen::VectorXf ObsNormalizer::variance() const {
  if (count_(0) < 2.0f) return Eigen::VectorXf::Ones(mean_.size());
  return m2_ / count_(0);
}

void ObsNormalizer::apply(const Eigen::Ref<const Eigen::MatrixXf>& x, Eigen::MatrixXf& out) const {
  // 1 / sqrt, exact in IEEE arithmetic (Eigen's rsqrt() may take the CPU's approximation)
  const Eigen::VectorXf inv = (variance().array() + kEps).sqrt().inverse();
  out.resize(x.rows(), x.cols());
  for (Eigen::Index j = 0; j < x.cols(); ++j)
    out.col(j) = ((x.col(j) - mean_).cwiseProduct(inv)).cwiseMax(-kClip).cwiseMin(kClip);
}

void ObsNormalizer::append_tensors(std::vector<nn::ParamRef>& t) {
  t.push_back({"obs_norm.count", count_.data(), grad_count_.data(), 1, {1}});
  t.push_back({"obs_norm.mean", mean_.data(), grad_mean_.data(), mean_.size(), {mean_.size()}});
  t.push_back({"obs_norm.m2", m2_.data(), grad_m2_.data(), m2_.size(), {m2_.size()}});
}

NormalizedAgent::NormalizedAgent(std::unique_ptr<Agent> inner)
    : Agent(inner->obs_dim(), inner->act_dim(), inner->schedule()), inner_(std::move(inner)), norm_(obs_dim_) {}

Eigen::VectorXf NormalizedAgent::act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) {
  norm_.apply(obs, one_);
  return inner_->act_deterministic(one_.col(0));
}

Eigen::VectorXf NormalizedAgent::act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) {
  norm_.apply(obs, one_);
  return inner_->act_explore(one_.col(0), pretrain, rng);
}

UpdateStats NormalizedAgent::update(const Batch& batch, Rng& rng) {
  norm_.apply(batch.obs, scaled_.obs);
  norm_.apply(batch.next_obs, scaled_.next_obs);
  scaled_.act = batch.act;
  scaled_.reward = batch.reward;
  scaled_.terminated = batch.terminated;
  return inner_->update(scaled_, rng);
}

std::vector<nn::ParamRef> NormalizedAgent::tensors() {
  std::vector<nn::ParamRef> t = inner_->tensors();
  norm_.append_tensors(t);
  return t;
}

std::vector<nn::ParamRef> NormalizedAgent::policy_tensors() {
  std::vector<nn::ParamRef> t = inner_->policy_tensors();
  norm_.append_tensors(t);
  return t;
}

}  // namespace ductile
