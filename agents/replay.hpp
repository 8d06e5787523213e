// ductile — replay buffer: a ring of transitions, `terminated` and `truncated` stored apart.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "core/util/rng.hpp"

namespace ductile {

/// A sampled minibatch, one column per transition.
struct Batch {
  Eigen::MatrixXf obs, act, next_obs;  ///< (dim x B)
  Eigen::VectorXf reward, terminated;  ///< (B), terminated in {0, 1}
};

class ReplayBuffer {
public:
  ReplayBuffer(int obs_dim, int act_dim, int64_t capacity);
  void add(const Eigen::Ref<const Eigen::VectorXf>& obs, const Eigen::Ref<const Eigen::VectorXf>& act, float reward,
           const Eigen::Ref<const Eigen::VectorXf>& next_obs, bool terminated, bool truncated);
  /// Uniform sample with replacement of `n` stored transitions.
  void sample(int n, Rng& rng, Batch& out) const;
  /// The same into columns first .. first + n - 1 of a batch already sized for them.
  void sample_into(int n, int first, Rng& rng, Batch& out) const;
  int64_t size() const { return size_; }
  int obs_dim() const { return static_cast<int>(obs_.rows()); }
  int act_dim() const { return static_cast<int>(act_.rows()); }
  int64_t capacity() const { return capacity_; }
  int64_t position() const { return pos_; }
  bool truncated_at(int64_t i) const { return trunc_[i] != 0; }
  bool terminated_at(int64_t i) const { return term_[i] != 0; }
  float reward_at(int64_t i) const { return rew_[i]; }

  /// Raw storage, for checkpoints (columns 0 .. size()-1 are valid).
  Eigen::MatrixXf& obs() { return obs_; }
  Eigen::MatrixXf& act() { return act_; }
  Eigen::MatrixXf& next_obs() { return next_; }
  std::vector<float>& rewards() { return rew_; }
  std::vector<uint8_t>& terminated() { return term_; }
  std::vector<uint8_t>& truncated() { return trunc_; }
  void set_counters(int64_t size, int64_t pos) {
    size_ = size;
    pos_ = pos;
  }

private:
  int64_t capacity_, size_ = 0, pos_ = 0;
  Eigen::MatrixXf obs_, act_, next_;
  std::vector<float> rew_;
  std::vector<uint8_t> term_, trunc_;
};

/// RLPD's symmetric sampling (Ball et al. 2023): n - n/2 transitions from `online`, then n/2 from
/// `demos`, in one batch.
void sample_mixed(const ReplayBuffer& online, const ReplayBuffer& demos, int n, Rng& rng, Batch& out);

}  // namespace ductile
