// ductile — hindsight experience replay (Andrychowicz et al. 2017, "future" strategy) for the
// goal-conditioned wire: every transition of an episode is stored again with k goals that the wire
// reached later in that episode, its reward recomputed by the task's own reward function
// (task_reward), so a relabelled transition is one the environment could have given.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "core/util/config.hpp"
#include "core/util/rng.hpp"

namespace ductile {

/// One step of an episode as HER needs it.
struct HerStep {
  Eigen::VectorXf obs, act, next_obs;  ///< as stored in the replay buffer (the goal at goal_offset)
  std::vector<double> achieved;        ///< the true curvature after the step (task units)
  double motion = 0;                   ///< the reward's |a| (StepInfo::motion)
  bool blowup = false, terminated = false, truncated = false;
};

/// A relabelled transition.
struct HerTransition {
  Eigen::VectorXf obs, act, next_obs;
  float reward = 0;
  bool terminated = false, truncated = false;
};

/// The steps of the episode under way (kept in latest.safetensors, so that a resumed run relabels
/// the same episode).
class HerEpisode {
public:
  void add(HerStep s) { steps_.push_back(std::move(s)); }
  void clear() { steps_.clear(); }
  size_t size() const { return steps_.size(); }
  const std::vector<HerStep>& steps() const { return steps_; }

  /// For every step t, `k` goals drawn uniformly (with replacement) from the curvatures achieved
  /// at steps t .. T-1 (the step's own next state included), each in place of the goal in obs and
  /// next_obs (`goal_offset`, the goal's length), the reward task_reward(achieved_t, goal,
  /// motion_t, blowup_t); terminated and truncated as the step's. Draws from `rng` in a fixed
  /// order (t, then the k draws).
  std::vector<HerTransition> relabel(int k, int goal_offset, const TaskDef& task, Rng& rng) const;

  /// Flattened for a checkpoint: one row per step of `width(od, ad, ng)` doubles.
  static int width(int od, int ad, int ng) { return 2 * od + ad + ng + 4; }
  std::vector<double> flatten() const;
  /// Restores flatten()'s output; throws std::invalid_argument for a wrong size or a bad value.
  void restore(const std::vector<double>& rows, int od, int ad, int ng);

private:
  std::vector<HerStep> steps_;
};

}  // namespace ductile
