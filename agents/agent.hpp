// ductile — what every learning algorithm offers the trainer. One file per algorithm
// (ddpg.cpp, td3.cpp, sac.cpp) on the shared network, optimiser and replay core.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <memory>
#include <thread>
#include <string>
#include <vector>

#include "agents/nn.hpp"
#include "agents/pair_runner.hpp"
#include "agents/replay.hpp"
#include "core/util/rng.hpp"
#include "core/util/config.hpp"

namespace ductile {

/// Losses and diagnostics of one gradient update.
/// A value that was not computed in an update is NaN (the trainer averages the computed ones).
struct UpdateStats {
  float critic_loss = NAN;       ///< summed over the critics
  float actor_loss = NAN;        ///< NaN when the actor was not updated this time
  float q_mean = NAN;            ///< mean Q(s, a) of the (first) critic on the minibatch
  float critic_grad_norm = NAN;  ///< L2 norm of the (first) critic's loss gradient
  float actor_grad_norm = NAN;   ///< L2 norm of the actor's loss gradient (NaN when not updated)
  float alpha = NAN;             ///< SAC's temperature
  float entropy = NAN;           ///< SAC: -mean log pi(a | s) of the policy's samples
};

class Agent {
public:
  template <class C>
  Agent(int obs_dim, int act_dim, const C& c)
      : obs_dim_(obs_dim),
        act_dim_(act_dim),
        schedule_{c.discount, c.batch_size, c.min_steps_learn, c.updates_per_step} {}
  virtual ~Agent() = default;
  Agent(const Agent&) = delete;  // optimisers point into the networks
  Agent& operator=(const Agent&) = delete;
  virtual std::string algo() const = 0;
  int obs_dim() const { return obs_dim_; }
  int act_dim() const { return act_dim_; }

  /// The deterministic policy (the mean action), for evaluation. Actions are in [-1, 1].
  virtual Eigen::VectorXf act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) = 0;
  /// The exploration policy; `pretrain` is true before learning starts (min_steps_learn).
  virtual Eigen::VectorXf act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) = 0;
  /// One gradient update on a minibatch.
  virtual UpdateStats update(const Batch& batch, Rng& rng) = 0;
  /// An observation the run collected (observation normalisation's statistics; nothing by default).
  virtual void observe(const Eigen::Ref<const Eigen::VectorXf>& obs) { (void)obs; }
  /// Every tensor that defines the agent's learning state (networks, targets, optimiser moments,
  /// counters), for checkpoints.
  virtual std::vector<nn::ParamRef> tensors() = 0;
  /// The policy network's tensors only (what inference needs).
  virtual std::vector<nn::ParamRef> policy_tensors() = 0;

  /// When and how much the trainer updates the agent.
  struct Schedule {
    double discount = 0.99;       ///< gamma
    int batch_size = 100;         ///< transitions per update
    int min_steps_learn = 10000;  ///< environment steps before the first update
    int updates_per_step = 1;     ///< gradient updates per environment step
  };
  const Schedule& schedule() const { return schedule_; }
  int batch_size() const { return schedule_.batch_size; }
  int min_steps_learn() const { return schedule_.min_steps_learn; }
  int updates_per_step() const { return schedule_.updates_per_step; }
  double discount() const { return schedule_.discount; }

protected:
  Agent(int obs_dim, int act_dim, const Schedule& s) : obs_dim_(obs_dim), act_dim_(act_dim), schedule_(s) {}
  int obs_dim_, act_dim_;
  Schedule schedule_;
};

struct DdpgConfig;
struct Td3Config;
struct SacConfig;
struct AgentConfigs;

/// The algorithms the trainer knows.
const std::vector<std::string>& algorithm_names();
/// Builds an agent (throws ConfigError for an unknown algorithm).
std::unique_ptr<Agent> make_agent(const std::string& algo, const AgentConfigs& cfg, int obs_dim, int act_dim,
                                  uint64_t seed);

// [SECTION] shared helpers of the algorithms

/// Stacks observations over actions: the critic's input ((obs + act) x B).
inline nn::Mat concat_rows(const Eigen::Ref<const nn::Mat>& a, const Eigen::Ref<const nn::Mat>& b) {
  nn::Mat out(a.rows() + b.rows(), a.cols());
  out << a, b;
  return out;
}
/// The same into `out`, which keeps its storage from one batch to the next.
inline void concat_rows_into(nn::Mat& out, const Eigen::Ref<const nn::Mat>& a, const Eigen::Ref<const nn::Mat>& b) {
  out.resize(a.rows() + b.rows(), a.cols());
  out.topRows(a.rows()) = a;
  out.bottomRows(b.rows()) = b;
}

/// Gaussian exploration: adds N(0, std) to each action and clips to [-1, 1].
inline void add_exploration_noise(Eigen::VectorXf& a, double std, Rng& rng) {
  for (Eigen::Index i = 0; i < a.size(); ++i)
    a[i] = std::clamp(a[i] + static_cast<float>(std * rng.normal()), -1.0f, 1.0f);
}

/// Networks large enough (hidden1 x hidden2 x batch) to share their work between two cores.
template <class C>
bool large_networks(const C& c) {
  return static_cast<long long>(c.hidden1) * c.hidden2 * c.batch_size >= kParallelCriticWork;
}

/// Marks networks and their optimisers to share their large products and steps between two cores.
inline void share_two_cores(bool on, std::initializer_list<nn::MLP*> nets, std::initializer_list<nn::Adam*> opts) {
  for (nn::MLP* net : nets) net->set_parallel(on);
  for (nn::Adam* opt : opts) opt->set_parallel(on);
}

/// What one critic step measured.
struct CriticFit {
  float loss = 0, q_mean = 0, grad_norm = 0;
};
/// What fit_critic() computes in, kept from one update to the next (no allocation).
struct CriticScratch {
  Eigen::RowVectorXf qv, err;
  nn::Mat dy;
};
/// One Adam step of a critic on the mean squared TD error to targets y (1 x B).
CriticFit fit_critic(nn::MLP& q, nn::Adam& opt, const nn::Mat& x, const Eigen::RowVectorXf& y, CriticScratch& s);
/// The two parts of fit_critic(): the forward pass at x (which does not need the targets), then
/// the step, on the network's last forward pass.
void critic_forward(nn::MLP& q, const nn::Mat& x, CriticScratch& s);
CriticFit fit_critic(nn::MLP& q, nn::Adam& opt, const Eigen::RowVectorXf& y, CriticScratch& s);
/// L2 norm of the gradients an optimiser is about to apply.
float grad_norm(nn::Adam& opt);

/// Counters stored in checkpoints as one-element tensors.
struct Counter {
  float value = 0, grad = 0;
  nn::ParamRef ref(const std::string& name) { return {name, &value, &grad, 1, {1}}; }
};

/// Adds an optimiser's moments and step count to a tensor list.
void append_adam(std::vector<nn::ParamRef>& out, nn::Adam& opt, const std::string& name);

}  // namespace ductile
