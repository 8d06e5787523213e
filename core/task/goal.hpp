// ductile — goal shapes: drive the grip along a sinusoid so that the wire yields, keep the shape.
//
// The grip's target position is x(t) = L - A sin(2 pi t / P) for 0 <= t <= D (inwards first);
// each control step commands the speed that reaches the next target, clipped to [-1, 1]. The goal
// is the curvature of the wire after the last step. Goal files are JSON (docs/formats.md).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/config.hpp"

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

/// The model and start of one episode beyond the configuration: what an episode instance of the
/// goal-conditioned task is made of besides its goal (docs/formats.md, goal files version 3).
struct Instance {
  double bent_depth = 0;  ///< L, depth of the push the episode starts from (0: the straight wire)
  double yield_scale = 1, modulus_scale = 1, grip_scale = 1;  ///< domain randomisation factors
  double actuator_gain = 1;    ///< -, multiplies every commanded speed
  double action_noise = 0;     ///< -, std of the noise added to the commanded actions
  double tracker_noise = 0;    ///< m, std of the noise on the tracked points' coordinates
  uint64_t noise_seed = 0;     ///< the noise's stream (below 2^53, so that JSON holds it exactly)
};

/// A goal shape and how it was made.
struct Goal {
  std::vector<double> curvature;  ///< observed curvature of the tracked points (task units)
  Eigen::MatrixXd points;         ///< m, tracked points of the goal shape (tracked_points x 2)
  Eigen::MatrixXd wire;           ///< m, all nodes of the goal shape ((n + 1) x 2)
  SineSpec sine;
  std::vector<double> actions;  ///< the control actions that produced it
  Config config;                ///< the configuration it was made with
  /// an episode instance (version 3): the goal was made on `instance` from its start, and replaying
  /// the file replays that episode (model factors, start, noise); false: made on the unscaled
  /// model from the straight wire
  bool on_instance = false;
  Instance instance;
};

/// Parses "A,P,D". Throws InputError.
SineSpec parse_sine(const std::string& text);
/// Control steps of a sine trajectory.
int sine_steps(const Config& cfg, const SineSpec& s);
/// Action at control step `k` given the grip's current position (m); 0 after the duration. The
/// sine is relative to `start`, the grip's position at step 0 (negative: wire.length, the straight wire).
double sine_action(const Config& cfg, const SineSpec& s, int k, double gripper_position, double start = -1);
/// Simulates the trajectory from the straight wire and returns the resulting goal; `final_state`,
/// if given, receives the wire's state at the end. Throws std::runtime_error if the simulation
/// blows up.
Goal make_sine_goal(const Config& cfg, const SineSpec& s, WireState* final_state = nullptr);
/// The same on an episode instance: its model and start, the sine relative to the grip's start, no
/// noise. The result records the instance (on_instance); its actions replayed on the instance
/// without noise give the goal again, bit for bit.
/// `start_curvature`, if given, receives the observed curvature of the instance's start.
Goal make_instance_goal(const Config& cfg, const SineSpec& s, const Instance& instance,
                        std::vector<double>* start_curvature = nullptr);
/// Largest noise seed a goal file holds (2^53: JSON numbers are exact below it).
inline constexpr uint64_t kMaxNoiseSeed = 1ULL << 53;

/// Writes a goal file atomically.
void save_goal(const Goal& g, const std::string& path);
/// Reads a goal file; refuses (InputError) a malformed file or one made with a configuration that
/// differs from `current` in anything that changes the shape, naming the differing keys.
/// Every field is checked against docs/formats.md: types, the full configuration, lengths that
/// agree with it (curvature, tracked_points, wire, actions), values in range.
Goal load_goal(const std::string& path, const Config& current, bool adopt_scene = false);
/// A goal file with every check but the comparison: the goal and the configuration it records.
Goal load_goal_as_made(const std::string& path);
/// The same on a file's text; `name` is used in the messages.
/// With `adopt_scene`, the goal's scene (scene.*) may differ from current's: the caller takes it.
Goal parse_goal(const std::string& text, const std::string& name, const Config& current, bool adopt_scene = false);

}  // namespace ductile
