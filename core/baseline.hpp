// ductile — scripted controllers that need no learning, and what they reach.
//
// The monotone push is the simplest open-loop script: drive the grip inward at one constant
// speed for some number of control steps, then stop. If a goal is reachable this way, it does not
// need the paper's manoeuvre (moving away from the goal to reach it).
#pragma once

#include <vector>

#include "core/config.hpp"

namespace ductile {

/// One monotone push and the shape it leaves.
struct Push {
  double speed = 0;               ///< the push's action magnitude in (0, 1] (inward)
  int steps = 0;                  ///< control steps of pushing
  std::vector<double> curvature;  ///< observed curvature after the push and the rest steps
};

/// Every monotone push at the constant inward actions `speeds` (each in (0, 1]), for every
/// duration from 1 control step until the grip reaches its travel limit or half an episode has
/// passed; each is followed by `settle_steps` control steps at rest before the shape is taken.
std::vector<Push> monotone_pushes(const Config& cfg, const std::vector<double>& speeds, int settle_steps = 3);

/// The push whose shape is nearest to `goal` (L), with that distance.
struct NearestPush {
  double distance = 0;
  Push push;
};
NearestPush nearest_push(const std::vector<Push>& family, const std::vector<double>& goal);

/// The speeds scanned by default: 1, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1.
std::vector<double> default_push_speeds();

}  // namespace ductile
