#include "agents/replay.hpp"

#include <stdexcept>

namespace ductile {

ReplayBuffer::ReplayBuffer(int obs_dim, int act_dim, int64_t capacity)
    : capacity_(capacity),
      obs_(obs_dim, capacity),
      act_(act_dim, capacity),
      next_(obs_dim, capacity),
      rew_(capacity),
      term_(capacity),
      trunc_(capacity) {
  if (capacity <= 0) throw std::invalid_argument("replay capacity must be positive");
}

void ReplayBuffer::add(const Eigen::Ref<const Eigen::VectorXf>& o, const Eigen::Ref<const Eigen::VectorXf>& a, float r,
                       const Eigen::Ref<const Eigen::VectorXf>& o2, bool term, bool trunc) {
  obs_.col(pos_) = o;
  act_.col(pos_) = a;
  next_.col(pos_) = o2;
  rew_[pos_] = r;
  term_[pos_] = term;
  trunc_[pos_] = trunc;
  pos_ = (pos_ + 1) % capacity_;
  size_ = std::min(size_ + 1, capacity_);
}

void ReplayBuffer::sample(int n, Rng& rng, Batch& b) const {
  b.obs.resize(obs_.rows(), n);
  b.act.resize(act_.rows(), n);
  b.next_obs.resize(obs_.rows(), n);
  b.reward.resize(n);
  b.terminated.resize(n);
  sample_into(n, 0, rng, b);
}

void ReplayBuffer::sample_into(int n, int first, Rng& rng, Batch& b) const {
  if (size_ == 0) throw std::logic_error("sampling an empty replay buffer");
  for (int i = first; i < first + n; ++i) {
    const int64_t j = static_cast<int64_t>(rng.below(static_cast<uint64_t>(size_)));
    b.obs.col(i) = obs_.col(j);
    b.act.col(i) = act_.col(j);
    b.next_obs.col(i) = next_.col(j);
    b.reward[i] = rew_[j];
    b.terminated[i] = term_[j];
  }
}

void sample_mixed(const ReplayBuffer& online, const ReplayBuffer& demos, int n, Rng& rng, Batch& b) {
  b.obs.resize(online.obs_dim(), n);
  b.act.resize(online.act_dim(), n);
  b.next_obs.resize(online.obs_dim(), n);
  b.reward.resize(n);
  b.terminated.resize(n);
  online.sample_into(n - n / 2, 0, rng, b);
  demos.sample_into(n / 2, n - n / 2, rng, b);
}

}  // namespace ductile
