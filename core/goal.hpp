// ductile — goal shapes: drive the grip along a sinusoid so that the wire yields, keep the shape.
//
// The grip's target position is x(t) = L - A sin(2 pi t / P) for 0 <= t <= D (inwards first);
// each control step commands the speed that reaches the next target, clipped to [-1, 1]. The goal
// is the curvature of the wire after the last step. Goal files are JSON (docs/formats.md).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/config.hpp"

namespace ductile {

/// Parameters of the sinusoidal grip trajectory.
/// The default goal's trajectory as text (the task's goal when none is given).
inline constexpr const char* kDefaultSine = "0.03,8,3.5";

struct WireState;

/// Bounds on the work of one goal: the sine's duration and its control steps (about 6 s here).
inline constexpr double kMaxSineDuration = 1000.0;  ///< s
inline constexpr int kMaxSineSteps = 25'000;

/// Parameters of the sinusoidal grip trajectory (the defaults are the default goal's).
struct SineSpec {
  double amplitude = 0.03;  ///< m, A
  double period = 8.0;      ///< s, P
  double duration = 3.5;    ///< s, D (rounded to whole control steps)
};

/// A goal shape and how it was made.
struct Goal {
  std::vector<double> curvature;  ///< observed curvature of the tracked points (task units)
  Eigen::MatrixXd points;         ///< m, tracked points of the goal shape (tracked_points x 2)
  Eigen::MatrixXd wire;           ///< m, all nodes of the goal shape ((n + 1) x 2)
  SineSpec sine;
  std::vector<double> actions;  ///< the control actions that produced it
  Config config;                ///< the configuration it was made with
};

/// Parses "A,P,D". Throws InputError.
SineSpec parse_sine(const std::string& text);
/// Control steps of a sine trajectory.
int sine_steps(const Config& cfg, const SineSpec& s);
/// Action at control step `k` given the grip's current position (m); 0 after the duration.
double sine_action(const Config& cfg, const SineSpec& s, int k, double gripper_position);
/// Simulates the trajectory from the straight wire and returns the resulting goal; `final_state`,
/// if given, receives the wire's state at the end. Throws std::runtime_error if the simulation
/// blows up.
Goal make_sine_goal(const Config& cfg, const SineSpec& s, WireState* final_state = nullptr);

/// Writes a goal file atomically.
void save_goal(const Goal& g, const std::string& path);
/// Reads a goal file; refuses (InputError) a malformed file or one made with a configuration that
/// differs from `current` in anything that changes the shape, naming the differing keys.
/// Every field is checked against docs/formats.md: types, the full configuration, lengths that
/// agree with it (curvature, tracked_points, wire, actions), values in range.
Goal load_goal(const std::string& path, const Config& current, bool adopt_scene = false);
/// The same on a file's text; `name` is used in the messages.
/// With `adopt_scene`, the goal's scene (scene.*) may differ from current's: the caller takes it.
Goal parse_goal(const std::string& text, const std::string& name, const Config& current, bool adopt_scene = false);

}  // namespace ductile
