// ductile — the shape-control task (section III-C of the seed paper) in the usual RL shape.
//
//   observation  s = [kappa * curvature_scale, F (N), tau / torque_scale]   (n_kappa + 3 + 3)
//                with task.observation = planar: [kappa * curvature_scale, F_x, F_y (N),
//                tau_z / torque_scale, grip depth (L)]   (n_kappa + 4); kappa from the tracked
//                points plus task.tracker_noise; the angular action modes append the grip's angle (rad), the compliance mode then
//                its stiffness as the action that commands it; task.mode = goal_conditioned then
//                appends the goal [kappa_goal * curvature_scale] (offset goal_offset()); with
//                task.history = k, k blocks [observation without the goal, action commanded] of
//                the last k control steps, newest first, come before the goal
//   action       a in [-1, 1]^d: the grip's target speed a0 * gripper.max_speed (the command plus
//                N(0, task.action_noise), clipped, times the instance's actuator gain); with
//                task.action = linear_angular also its angular speed a1 * max_angular_speed;
//                with linear_angular_compliance also its stiffness, log-uniform in stiffness_range
//   reward       eq. (5): -L if L >= threshold, else r_max - |a|, clipped to +/- reward_clip,
//                |a| the largest speed command (|a0|, |a1|)
//   L            || kappa - kappa_goal ||, in the observed (scaled) units
//   episode      task.episode_steps control steps (a truncation); a blow-up terminates it with
//                reward -task.blowup_penalty
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/model/box2d_chain.hpp"
#include "core/util/config.hpp"
#include "core/task/goal_family.hpp"
#include "core/model/wire.hpp"

namespace ductile {

/// Per-step diagnostics.
struct StepInfo {
  double distance = 0;                ///< L, distance to the goal curvature
  double gripper_position = 0;        ///< m, distance between the grips along the axis
  double max_plastic_rotation = 0;    ///< rad, largest |rest angle|
  double motor_force = 0;             ///< N, force of the motor on the grip
  bool blowup = false;                ///< the simulation failed for good (the episode terminates)
  BlowUp blowup_kind = BlowUp::None;  ///< why
  int solver_iterations = 0;          ///< Newton iterations of the last substep
  Eigen::Vector2d grip_force = Eigen::Vector2d::Zero();  ///< N, the wire's load on the moving grip
  double grip_torque = 0;                                ///< N m, its moment about the grip's hinge
  std::vector<double> achieved;  ///< the true observed curvature (no tracker noise): what L is measured on
  Eigen::VectorXd applied_action;  ///< the action the grip received (noise, clip and gain applied)
  double motion = 0;  ///< |a| of the reward: the largest speed command, |a0| (and |a1|), clipped to 1
  /// per obstacle of scene.*: the force of the wire on it and the smallest gap, last substep
  std::vector<ContactForce> contacts;
  /// the wire on itself in the last substep: smallest gap (+inf with scene.self_contact off),
  /// normal force of its pairs
  SelfContact self_contact;
  double peak_strain = 0;     ///< -, the largest outer-fibre strain any joint has reached
  bool strain_limit = false;  ///< peak_strain is past material.strain_limit (beyond the tensile curve)
};

/// Result of one control step.
struct StepResult {
  Eigen::VectorXd observation;
  double reward = 0;
  bool terminated = false;  ///< the MDP ended: for the wire only a blow-up (no bootstrapping from it)
  bool truncated = false;   ///< the time limit was reached
  StepInfo info;
};

/// Common interface of every environment (the wire, pendulum, test tasks).
class Env {
public:
  virtual ~Env() = default;
  virtual int observation_size() const = 0;
  virtual int action_size() const = 0;
  virtual Eigen::VectorXd reset(uint64_t seed) = 0;
  virtual StepResult step(const Eigen::Ref<const Eigen::VectorXd>& action) = 0;
  /// True if reset() ignores the seed and step() is deterministic.
  virtual bool deterministic() const = 0;
  virtual std::string name() const = 0;
  /// Everything that changes during an episode, flattened (for resumable checkpoints).
  virtual std::vector<double> save_state() const = 0;
  /// Restores save_state()'s output. Throws std::invalid_argument for a wrong length.
  virtual void load_state(const std::vector<double>& state) = 0;
};

/// The task scripts, sines and baselines drive: `c` in the paper's mode with the linear grip and
/// no randomisation (every episode from the straight wire, unscaled).
Config scripted_task(Config c);

/// Reward of eq. (5) of the seed paper.
double shape_reward(double distance, double action, const TaskDef& task);

/// The task's reward as a pure function of what a step achieved: -task.blowup_penalty after a
/// blow-up, else shape_reward(|| achieved - goal ||, motion) (`motion`: StepInfo::motion). What
/// WireEnv::step returns, so that a transition relabelled with another goal of the family gets the
/// reward the environment would have given for it (hindsight relabelling).
double task_reward(const std::vector<double>& achieved, const std::vector<double>& goal, double motion, bool blowup,
                   const TaskDef& task);

/// L2 distance between two curvature vectors of the same length.
double curvature_distance(const std::vector<double>& a, const std::vector<double>& b);

/// Positions of the tracked points: `count` points equally spaced in arc length (count x 2).
Eigen::MatrixXd tracked_points(const WireModel& m, const WireState& s, int count);
/// Observed curvature (scaled, signed or not) of the tracked points.
std::vector<double> observed_curvature(const WireModel& m, const WireState& s);

/// The elastoplastic wire shape-control environment.
class WireEnv final : public Env {
public:
  /// Throws ConfigError for a bad configuration or std::invalid_argument for a goal whose size
  /// does not match task.tracked_points. In the goal-conditioned mode `goal_curvature` is only
  /// the goal until the first reset.
  WireEnv(const Config& cfg, std::vector<double> goal_curvature);

  int observation_size() const override {
    return present_size() + history_ * history_block() + (goal_conditioned_ ? n_kappa_ : 0);
  }
  /// Entries after the curvature before the action-mode extras: 6 (paper) or 4 (planar).
  int loads_size() const { return planar_ ? 4 : 6; }
  /// Entries of the present step: curvature, loads, the action-mode extras (the observation's start).
  int present_size() const { return n_kappa_ + loads_size() + action_dims_ - 1; }
  /// Entries of one step of history (task.history): a present_size() block and its action.
  int history_block() const { return present_size() + action_dims_; }
  int action_size() const override { return action_dims_; }
  /// The paper's mode: the one start and goal (the seed is not used). Goal-conditioned: the
  /// episode GoalFamily::draw(seed) gives.
  Eigen::VectorXd reset(uint64_t seed) override;
  /// The same, with `goal` in place of the drawn goal (start and randomisation still drawn).
  Eigen::VectorXd reset(uint64_t seed, const std::vector<double>& goal);
  /// An episode instance exactly (a goal file of version 3, or a draw): its model factors, start
  /// and noise, with `goal` (empty: the instance's own goal if it is an EpisodeDraw, else straight).
  /// `noise` false plays it without action and tracker noise (the oracle's and the goal maker's view).
  Eigen::VectorXd reset_instance(const Instance& instance, const std::vector<double>& goal, bool noise = true);
  StepResult step(const Eigen::Ref<const Eigen::VectorXd>& action) override;
  bool deterministic() const override {
    return !goal_conditioned_ && base_.task.action_noise == 0 && base_.task.tracker_noise == 0;
  }
  bool goal_conditioned() const { return goal_conditioned_; }
  /// What the last reset drew (goal-conditioned mode; default values otherwise).
  const EpisodeDraw& episode() const { return episode_; }
  /// Offset of the goal in the observation (-1 in the paper's mode).
  int goal_offset() const { return goal_conditioned_ ? present_size() + history_ * history_block() : -1; }
  /// The instance the episode runs on (model factors, start, noise) since the last reset.
  const Instance& instance() const { return instance_; }
  /// The grip stiffness action a2 commands (N m/rad), and back.
  double commanded_stiffness(double a2) const;
  double stiffness_action(double k) const;
  std::string name() const override { return "wire"; }

  /// Exact copy of everything that changes during an episode.
  struct Snapshot {
    WireState wire;
    int steps = 0;
    double episode_return = 0;
    Eigen::VectorXd observation;
    double distance = 0;
    std::vector<double> goal;
  };
  /// Within one episode (the randomisation factors and the noise are not part of it).
  Snapshot snapshot() const { return {state_, steps_, return_, obs_, distance_, goal_}; }
  void restore(const Snapshot& s);
  /// The same for a snapshot of another model of the same wire (another instance's factors): the
  /// plastic state is kept, what this model derives from it is computed again (model-predictive
  /// control plans on the nominal model from the true state).
  void adopt(const Snapshot& s);
  std::vector<double> save_state() const override;
  void load_state(const std::vector<double>& state) override;

  const WireModel& model() const { return solver_.model(); }
  const WireState& state() const { return state_; }
  const WireSolver& solver() const { return solver_; }
  /// The configuration the episode runs on (domain randomisation's factors applied).
  const Config& config() const { return solver_.model().cfg; }
  /// The configuration as given (without the episode's factors).
  const Config& base_config() const { return base_; }
  const std::vector<double>& goal() const { return goal_; }
  /// The true observed curvature of the current state (no tracker noise): what the distance to the
  /// goal is measured on (after a blow-up: the last valid state's).
  std::vector<double> achieved() const { return observed_curvature(model(), state_); }
  void set_goal(std::vector<double> goal);
  const Eigen::VectorXd& observation() const { return obs_; }
  int steps() const { return steps_; }
  double episode_return() const { return return_; }
  double distance() const { return distance_; }
  /// Moves obstacle k (scene.*) by `offset` (m) from where the configuration puts it, from the next
  /// control step on: the wire is pushed by it (interactive use: a pin dragged in the GUI). The
  /// offset lasts until the next reset; it is not part of snapshots or saved states.
  void move_obstacle(int k, const Eigen::Vector2d& offset) { solver_.set_obstacle_offset(k, offset); }
  /// The Box2D revolute-joint chain, synchronised after every control step.
  Box2DChain& chain() { return *chain_; }

  /// Wall time spent in the wire solver and in Box2D since construction (for benchmarks).
  struct Timing {
    double solver_s = 0, box2d_s = 0;
    double contact_query_s = 0;  ///< of solver_s: Box2D's broad phase for contact (with profiling on)
  };
  /// Times Box2D's contact queries inside the solver (for benchmarks; off by default).
  void set_profiling(bool on) {
    profiling_ = on;
    solver_.set_profiling(on);
  }
  const Timing& timing() const { return timing_; }

private:
  /// The observation; `kappa_out` and `load_out`, if given, receive the true curvature and the grip load.
  Eigen::VectorXd observe(std::vector<double>* kappa_out, GripLoad* load_out = nullptr) const;
  /// Fills the history blocks of `o` (task.history): from `previous` (the last observation) and the
  /// action commanded after it, or at an episode's start (`previous` null) with `o`'s own present.
  void fill_history(Eigen::VectorXd& o, const Eigen::VectorXd* previous,
                    const Eigen::Ref<const Eigen::VectorXd>& action) const;
  Eigen::VectorXd start_episode();
  void apply_scales(double yield, double modulus, double grip);
  void apply_instance(const Instance& in, bool noise);

  Config base_;  ///< the configuration as given (domain randomisation scales a copy)
  bool goal_conditioned_ = false;
  bool planar_ = false;
  int action_dims_ = 1;
  int history_ = 0;  ///< task.history
  Instance instance_;  ///< noise stds as they act (0 when played without noise)
  std::unique_ptr<GoalFamily> family_;
  EpisodeDraw episode_;
  WireSolver solver_;
  WireState initial_, state_;
  std::vector<double> goal_;
  int n_kappa_ = 0;
  int steps_ = 0;
  double return_ = 0;
  double distance_ = 0;
  Eigen::VectorXd obs_;
  std::unique_ptr<Box2DChain> chain_;
  Timing timing_;
  bool profiling_ = false;
};

}  // namespace ductile
