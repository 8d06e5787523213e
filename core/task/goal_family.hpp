// ductile — the goal-conditioned task's distribution of episodes: a goal from a family (sines with
// parameters in ranges, or a folder of goal files), optionally a start bent by a random push, and
// optionally material and grip values scaled within ranges (domain randomisation).
//
// Everything an episode draws comes from one seed: the same seed gives the same episode, bit for
// bit, and the goal a seed draws does not depend on the start or randomisation options.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/util/config.hpp"
#include "core/task/goal.hpp"

namespace ductile {

/// What one episode of the goal-conditioned task is made of: its instance (model factors, start,
/// noise) and its goal.
struct EpisodeDraw : Instance {
  /// the goal: made with the family's unscaled configuration from the straight wire, or with
  /// goals.on_instance on this instance (then goal.on_instance and goal.instance say so)
  Goal goal;
  int goal_file = -1;  ///< index into GoalFamily::files() (folder families), else -1
  int redraws = 0;     ///< sine goals drawn again for being too near the straight wire or blowing up
};

class GoalFamily {
public:
  /// `cfg` is the task's configuration; its [goals] and [domain] tables define the family.
  /// Throws InputError for a folder without goal files or with a goal that does not fit `cfg`.
  explicit GoalFamily(const Config& cfg);
  /// The episode of `seed` (without its goal if `with_goal` is false: the goal and the rest are
  /// drawn from separate streams). Throws std::runtime_error if 100 draws in a row are refused.
  EpisodeDraw draw(uint64_t seed, bool with_goal = true) const;
  /// The goal files of a folder family, sorted by name (empty for the sine family).
  const std::vector<std::string>& files() const { return files_; }
  /// The observed curvature of the straight wire at rest (what min_distance is measured from).
  const std::vector<double>& straight() const { return straight_; }

private:
  Config cfg_, goal_cfg_;  ///< the task's, and the one goals are made with
  std::vector<std::string> files_;
  std::vector<Goal> folder_goals_;
  std::vector<double> straight_;
};

/// Goal files of a folder (every *.json except index.json), sorted by name. Throws InputError.
std::vector<std::string> goal_files_in(const std::string& folder);

/// The seed of the i-th goal of a goal set made with `--seed set_seed`: at least 2^40, so that no
/// training or validation episode (seeds below 2^40) draws the same goal.
uint64_t goal_set_seed(uint64_t set_seed, uint64_t i);

}  // namespace ductile
