// ductile — scripted actions for rollouts and renders: a sine trajectory or a CSV of actions.
#pragma once

#include <Eigen/Core>
#include <string>

#include "core/env.hpp"
#include "core/goal.hpp"

namespace ductile {

struct ActionScript {
  bool is_sine = false;
  SineSpec sine;
  Eigen::MatrixXd actions; ///< one column

  /// Exactly one of `sine_text` and `actions_file` must be given. Throws InputError.
  static ActionScript parse(const std::string& sine_text, const std::string& actions_file);
  /// Steps to run when --steps is not given.
  int default_steps(const Config& cfg) const;
  /// Action at control step k for the environment's current state.
  double action(const WireEnv& env, int k) const;
};

} // namespace ductile
