// ductile — scripted controllers that need no learning, and what they reach.
//
// The monotone push is the simplest open-loop script: drive the grip inward at one constant
// speed for some number of control steps, then stop. If a goal is reachable this way, it does not
// need the paper's manoeuvre (moving away from the goal to reach it). The two-phase script is
// that manoeuvre as an open-loop plan: in at full speed, out at full speed, stop; its two lengths
// are searched per goal on the simulator, which a feedback policy does not have.
#pragma once

#include <vector>

#include "core/util/config.hpp"
#include "core/task/goal.hpp"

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

/// Push in at full speed for `push` control steps, pull out at full speed for `pull` steps, then
/// rest. Lengths are real: a fractional last step runs at that fraction of full speed.
struct TwoPhase {
  double push = 0, pull = 0;
};
/// The script's actions for `steps` control steps (zeros after the two phases).
std::vector<double> two_phase_actions(const TwoPhase& s, int steps);

/// A scripted episode's outcome on the task.
struct ScriptOutcome {
  double distance = 0;        ///< L at the end of the episode (as final_distance)
  double episode_return = 0;  ///< over task.episode_steps
  double final_distance = 0;  ///< L at the end of the episode
  int success_step = -1;      ///< first step of the final stretch below the threshold (-1: none)
};
/// Runs `actions` (then zeros) for a whole episode from the straight wire against `goal`; with an
/// instance, on its model from its start, with its noise if `noise`.
ScriptOutcome run_script(const Config& cfg, const std::vector<double>& goal, const std::vector<double>& actions,
                         const Instance& instance = {}, bool noise = false);

/// The shapes of every two-phase script with whole-step lengths (push 1 .. the travel limit, pull
/// 0 .. until the grips are back at their start), each after `settle_steps` at rest: the
/// goal-independent grid a per-goal search starts from.
struct TwoPhaseShape {
  TwoPhase script;
  std::vector<double> curvature;
};
/// With an instance: on its model from its start, no noise (the oracle's search).
std::vector<TwoPhaseShape> two_phase_grid(const Config& cfg, int settle_steps = 3, const Instance& instance = {});

/// The two-phase script nearest to `goal`: the nearest grid point, refined by a pattern search on
/// the real lengths down to 1/64 of a step. Returns the script and its L after settling.
struct NearestTwoPhase {
  TwoPhase script;
  double distance = 0;
  int evaluations = 0;  ///< simulated scripts beyond the grid
};
NearestTwoPhase nearest_two_phase(const Config& cfg, const std::vector<TwoPhaseShape>& grid,
                                  const std::vector<double>& goal, int settle_steps = 3, const Instance& instance = {});

// --- the baselines of episode instances (benchmark v2, docs/results.md) ---
//
//   open_loop          the two-phase plan searched on the nominal model from the straight wire,
//                      played on the instance (its model, start and noise): what an engineer scripts
//   oracle             the two-phase plan searched on the instance itself and played there without
//                      noise: whether the goal is reachable by the plan at all (a ceiling)
//   nearest_neighbour  the recipe (actions) of the nearest of a library of training-family goals,
//                      replayed on the instance: no search, no feedback
//   mpc                closed loop: every `replan_every` control steps the two-phase plan is
//                      searched again on the nominal model from the instance's current simulator
//                      state (it sees the state, not the tracker), and acted on the instance

/// The training family's goals a nearest-neighbour replay chooses from: the goals the task's family
/// draws for seeds 0 .. count - 1, made on the unscaled model from the straight wire.
std::vector<Goal> training_library(const Config& task, int count);
/// The library goal nearest to `goal` (index).
int nearest_goal(const std::vector<Goal>& library, const std::vector<double>& goal);

struct MpcOptions {
  int replan_every = 5;      ///< control steps between plans
  int settle_steps = 3;      ///< steps at rest a plan is scored after
  int max_evaluations = 40;  ///< simulated plans per re-plan (the first plan searches a grid first)
};
struct MpcOutcome {
  ScriptOutcome outcome;
  int plans = 0;             ///< searches made
  long long simulated = 0;   ///< control steps simulated for planning
  std::vector<double> actions;  ///< the commands it gave, step by step (replayed on the same instance, the same episode)
};
/// Model-predictive control of `goal` on an instance (noise on), planning on `cfg`'s nominal model.
MpcOutcome run_mpc(const Config& cfg, const std::vector<double>& goal, const Instance& instance,
                   const MpcOptions& options = {});

}  // namespace ductile
