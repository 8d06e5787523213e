#include "core/task/env.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "core/task/curvature.hpp"
#include "core/util/rng.hpp"

namespace ductile {

namespace {
constexpr size_t kInstanceTail = 5;  // actuator gain, two noise stds, the noise seed in two halves
}

Config scripted_task(Config c) {
  c.task.mode = "paper";
  c.task.action = "linear";
  c.domain.randomize = false;
  c.task.action_noise = c.task.tracker_noise = 0;  // an instance brings its own
  return c;
}

double shape_reward(double distance, double action, const TaskDef& task) {
  // eq. (5) of the seed paper (with the precision term inside the threshold, 0 by default), then
  // the clip of section III-C
  const double r = distance >= task.threshold
                       ? -distance
                       : task.reward_max - std::abs(action) - task.precision * distance / task.threshold;
  return std::clamp(r, -task.reward_clip, task.reward_clip);
}

double task_reward(const std::vector<double>& achieved, const std::vector<double>& goal, double motion, bool blowup,
                   const TaskDef& task) {
  if (blowup) return -task.blowup_penalty;
  return shape_reward(curvature_distance(achieved, goal), motion, task);
}

double curvature_distance(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("curvature vectors differ in length");
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

Eigen::MatrixXd tracked_points(const WireModel& m, const WireState& s, int count) {
  Eigen::MatrixXd p(count, 2);
  for (int k = 0; k < count; ++k) {
    // arc-length position in segments, interpolated inside the segment
    const double u = static_cast<double>(k) * m.n / (count - 1);
    const int i = std::min(static_cast<int>(std::floor(u)), m.n - 1);
    const double f = u - i;
    p(k, 0) = (1 - f) * s.x[2 * i] + f * s.x[2 * i + 2];
    p(k, 1) = (1 - f) * s.x[2 * i + 1] + f * s.x[2 * i + 3];
  }
  return p;
}

namespace {

// the observed curvature (scaled, signed or not) of tracked points
std::vector<double> curvature_of(const Eigen::MatrixXd& points, const Config& c) {
  CurvatureOptions opt;
  opt.is_signed = c.task.signed_curvature;
  opt.l = c.wire.length / (c.task.tracked_points - 1);  // l of eq. (1): the tracker's spacing
  std::vector<double> k = discrete_curvature(points, opt);
  for (double& v : k) v *= c.task.curvature_scale;
  return k;
}

}  // namespace

std::vector<double> observed_curvature(const WireModel& m, const WireState& s) {
  return curvature_of(tracked_points(m, s, m.cfg.task.tracked_points), m.cfg);
}

WireEnv::WireEnv(const Config& cfg, std::vector<double> goal)
    : base_(cfg),
      goal_conditioned_(cfg.task.mode == "goal_conditioned"),
      planar_(cfg.task.observation == "planar"),
      action_dims_(cfg.task.action == "linear"           ? 1
                   : cfg.task.action == "linear_angular" ? 2
                                                         : 3),
      history_(cfg.task.history),
      solver_(WireModel::build(cfg)),
      n_kappa_(cfg.task.tracked_points - 2) {
  if (cfg.task.tracked_points > solver_.model().n + 1)
    throw ConfigError("task.tracked_points: " + std::to_string(cfg.task.tracked_points) + " exceeds the wire's " +
                      std::to_string(solver_.model().n + 1) + " nodes");
  set_goal(std::move(goal));
  initial_ = solver_.initial_state();
  chain_ = std::make_unique<Box2DChain>(solver_.model());
  if (goal_conditioned_) {
    family_ = std::make_unique<GoalFamily>(cfg);
    const std::vector<double> first = goal_;
    reset(0, first);  // a valid state until the first real reset; no goal is made
  } else {
    reset(0);
  }
}

void WireEnv::apply_scales(double yield, double modulus, double grip) {
  const Config& now = config();
  Config c = base_;
  c.material.yield_stress *= yield;
  c.material.youngs_modulus *= modulus;
  c.grip.stiffness *= grip;
  if (c.material.yield_stress == now.material.yield_stress &&
      c.material.youngs_modulus == now.material.youngs_modulus && c.grip.stiffness == now.grip.stiffness)
    return;
  solver_ = WireSolver(WireModel::build(c));
  solver_.set_profiling(profiling_);
  initial_ = solver_.initial_state();
}

void WireEnv::set_goal(std::vector<double> goal) {
  if (goal.empty()) goal.assign(n_kappa_, 0.0);
  if (static_cast<int>(goal.size()) != n_kappa_)
    throw std::invalid_argument("goal has " + std::to_string(goal.size()) + " curvature values, the task observes " +
                                std::to_string(n_kappa_));
  goal_ = std::move(goal);
}

Eigen::VectorXd WireEnv::observe(std::vector<double>* kappa_out, GripLoad* load_out) const {
  const auto kappa = observed_curvature(model(), state_);
  std::vector<double> seen;
  if (instance_.tracker_noise > 0) {
    // the tracker's view: every coordinate of the tracked points off by its own noise
    Eigen::MatrixXd p = tracked_points(model(), state_, config().task.tracked_points);
    for (Eigen::Index i = 0; i < p.size(); ++i)
      p.data()[i] +=
          instance_.tracker_noise *
          counter_normal(instance_.noise_seed, 2 * static_cast<uint64_t>(steps_) + 1, static_cast<uint64_t>(i));
    seen = curvature_of(p, config());
  }
  const std::vector<double>& shown = seen.empty() ? kappa : seen;
  const GripLoad load = solver_.grip_load(state_);
  Eigen::VectorXd o(observation_size());
  for (int i = 0; i < n_kappa_; ++i) o[i] = shown[i];
  const double tau = load.torque / config().task.torque_scale;
  if (planar_)
    o.segment<4>(n_kappa_) << load.force.x(), load.force.y(), tau,
        (config().wire.length - state_.x[2 * model().n]) / config().wire.length;
  else
    o.segment<6>(n_kappa_) << load.force.x(), load.force.y(), 0.0, 0.0, 0.0, tau;
  int k = n_kappa_ + loads_size();
  if (action_dims_ >= 2) o[k++] = state_.grip_angle;
  if (action_dims_ >= 3)
    o[k++] = stiffness_action(std::isfinite(state_.grip_stiffness) ? state_.grip_stiffness : config().grip.stiffness);
  if (goal_conditioned_) o.tail(n_kappa_) = Eigen::Map<const Eigen::VectorXd>(goal_.data(), n_kappa_);
  if (kappa_out) *kappa_out = kappa;
  if (load_out) *load_out = load;
  return o;
}

void WireEnv::fill_history(Eigen::VectorXd& o, const Eigen::VectorXd* previous,
                           const Eigen::Ref<const Eigen::VectorXd>& action) const {
  if (history_ == 0) return;
  const int p = present_size(), b = history_block();
  if (!previous) {  // the episode's start: every slot holds the present, and no action
    for (int j = 0; j < history_; ++j) {
      o.segment(p + j * b, p) = o.head(p);
      o.segment(p + j * b + p, action_dims_).setZero();
    }
    return;
  }
  // newest first: the older slots move one along, the last observation and its action come first
  if (history_ > 1) o.segment(p + b, (history_ - 1) * b) = previous->segment(p, (history_ - 1) * b);
  o.segment(p, p) = previous->head(p);
  o.segment(2 * p, action_dims_) = action.cwiseMax(-1.0).cwiseMin(1.0);
}

double WireEnv::commanded_stiffness(double a2) const {
  const auto& r = config().gripper.stiffness_range;
  return r[0] * std::pow(r[1] / r[0], 0.5 * (std::clamp(a2, -1.0, 1.0) + 1.0));
}

double WireEnv::stiffness_action(double k) const {
  const auto& r = config().gripper.stiffness_range;
  return r[1] > r[0] ? 2.0 * std::log(k / r[0]) / std::log(r[1] / r[0]) - 1.0 : 0.0;
}

Eigen::VectorXd WireEnv::start_episode() {
  solver_.reset_obstacles();  // moved obstacles (move_obstacle) go back where the scene puts them
  state_ = initial_;
  solver_.set_angular_speed(0.0);
  steps_ = 0;
  return_ = 0;
  if (instance_.bent_depth > 0) {
    // the start bent by a push at full speed to the drawn depth, then three steps at rest
    const Config& c = config();
    const double tc = c.sim.dt * c.sim.action_repeat;
    const int push =
        std::max(1, static_cast<int>(std::lround(instance_.bent_depth * c.wire.length / (c.gripper.max_speed * tc))));
    for (int k = 0; k < (push + 3) * c.sim.action_repeat && !state_.blown_up; ++k)
      solver_.step(state_, k < push * c.sim.action_repeat ? -c.gripper.max_speed : 0.0);
    if (state_.blown_up) state_ = initial_;  // the straight start instead
    state_.time = 0;
  }
  chain_->sync(state_, 0.0);
  std::vector<double> kappa;
  obs_ = observe(&kappa);
  fill_history(obs_, nullptr, Eigen::VectorXd());
  distance_ = curvature_distance(kappa, goal_);
  return obs_;
}

void WireEnv::apply_instance(const Instance& in, bool noise) {
  apply_scales(in.yield_scale, in.modulus_scale, in.grip_scale);
  instance_ = in;
  if (!noise) instance_.action_noise = instance_.tracker_noise = 0;
}

// the paper's mode: the straight start on the configured model; its noise (if any) from the seed
static Instance paper_instance(const Config& c, uint64_t seed) {
  Instance in;
  in.action_noise = c.task.action_noise;
  in.tracker_noise = c.task.tracker_noise;
  in.noise_seed = seed % kMaxNoiseSeed;
  return in;
}

Eigen::VectorXd WireEnv::reset(uint64_t seed) {
  if (!goal_conditioned_) {
    apply_instance(paper_instance(base_, seed), true);
    return start_episode();
  }
  episode_ = family_->draw(seed);
  apply_instance(episode_, true);
  set_goal(episode_.goal.curvature);
  return start_episode();
}

Eigen::VectorXd WireEnv::reset(uint64_t seed, const std::vector<double>& goal) {
  if (goal_conditioned_) {
    episode_ = family_->draw(seed, false);
    apply_instance(episode_, true);
  } else {
    apply_instance(paper_instance(base_, seed), true);
  }
  set_goal(goal);
  return start_episode();
}

Eigen::VectorXd WireEnv::reset_instance(const Instance& instance, const std::vector<double>& goal, bool noise) {
  episode_ = EpisodeDraw();
  static_cast<Instance&>(episode_) = instance;
  apply_instance(instance, noise);
  set_goal(goal);
  return start_episode();
}

void WireEnv::restore(const Snapshot& s) {
  state_ = s.wire;
  goal_ = s.goal;
  steps_ = s.steps;
  return_ = s.episode_return;
  obs_ = s.observation;
  distance_ = s.distance;
  chain_->sync(state_, 0.0);
}

void WireEnv::adopt(const Snapshot& s) {
  restore(s);
  solver_.refresh_caches(state_);
}

std::vector<double> WireEnv::save_state() const {
  std::vector<double> v(state_.x.data(), state_.x.data() + state_.x.size());
  v.insert(v.end(), state_.v.data(), state_.v.data() + state_.v.size());
  v.insert(v.end(), state_.eps_p.begin(), state_.eps_p.end());
  for (const auto& p : state_.plastic) v.insert(v.end(), {p.peak_strain, p.peak_moment});
  v.insert(v.end(), {state_.time, static_cast<double>(state_.substeps), static_cast<double>(state_.at_limit),
                     state_.motor_force, state_.blown_up ? 1.0 : 0.0, static_cast<double>(state_.blowup),
                     static_cast<double>(steps_), return_, distance_});
  v.insert(v.end(), obs_.data(), obs_.data() + obs_.size());
  // the episode's goal and randomisation factors (goal-conditioned mode)
  v.insert(v.end(), goal_.begin(), goal_.end());
  v.insert(v.end(), {state_.grip_angle, std::isfinite(state_.grip_stiffness) ? state_.grip_stiffness : -1.0});
  v.insert(v.end(), {instance_.yield_scale, instance_.modulus_scale, instance_.grip_scale});
  // the rest of the instance (after the scales, so that states saved before it still load)
  v.insert(v.end(), {instance_.actuator_gain, instance_.action_noise, instance_.tracker_noise,
                     static_cast<double>(instance_.noise_seed >> 32),
                     static_cast<double>(instance_.noise_seed & 0xffffffffULL)});
  return v;
}

void WireEnv::load_state(const std::vector<double>& saved) {
  const size_t N = state_.x.size(), J = state_.plastic.size(), P = state_.eps_p.size();
  const size_t G = goal_.size();
  const size_t expected = 2 * N + P + 2 * J + 9 + static_cast<size_t>(obs_.size()) + G + 5 + kInstanceTail;
  // a state saved before the instance's tail: its defaults (no gain, no noise)
  if (saved.size() != expected && saved.size() != expected - kInstanceTail)
    throw std::invalid_argument("wire state has " + std::to_string(saved.size()) + " values, expected " +
                                std::to_string(expected));
  for (double x : saved)
    if (!std::isfinite(x)) throw std::invalid_argument("wire state holds a non-finite value");
  std::vector<double> v(saved.begin(), saved.begin() + static_cast<std::ptrdiff_t>(expected - kInstanceTail));
  Instance in;
  if (saved.size() == expected) {
    const double* e = saved.data() + expected - kInstanceTail;
    if (!(e[0] >= 0.1 && e[0] <= 10)) throw std::invalid_argument("wire state: bad actuator gain");
    if (!(e[1] >= 0 && e[1] <= 10) || !(e[2] >= 0 && e[2] <= 0.01))
      throw std::invalid_argument("wire state: bad noise level");
    // the seed's halves: below 2^21 and 2^32, so the seed is below kMaxNoiseSeed = 2^53
    if (!(e[3] >= 0 && e[3] < 2097152.0 && e[3] == std::floor(e[3])) ||
        !(e[4] >= 0 && e[4] < 4294967296.0 && e[4] == std::floor(e[4])))
      throw std::invalid_argument("wire state: bad noise seed");
    in.actuator_gain = e[0];
    in.action_noise = e[1];
    in.tracker_noise = e[2];
    in.noise_seed = (static_cast<uint64_t>(e[3]) << 32) | static_cast<uint64_t>(e[4]);
  }
  const double* tail = v.data() + v.size() - 3;
  // (the grip's factor may be 0, as domain.grip_stiffness_scale allows: a free hinge)
  for (int i = 0; i < 3; ++i)
    if (!(tail[i] >= (i == 2 ? 0.0 : 0.1) && tail[i] <= 100))
      throw std::invalid_argument("wire state: bad randomisation factor");
  if (!goal_conditioned_ && (tail[0] != 1 || tail[1] != 1 || tail[2] != 1))
    throw std::invalid_argument("wire state: randomisation factors in the paper's mode");
  if (!(tail[-1] == -1.0 || tail[-1] > 0)) throw std::invalid_argument("wire state: bad grip stiffness");
  if (v[2 * N + P + 2 * J + 5] < 0 || v[2 * N + P + 2 * J + 5] > static_cast<double>(BlowUp::Crossing))
    throw std::invalid_argument("wire state: bad blow-up code");
  // everything checked: now change the environment
  in.yield_scale = episode_.yield_scale = tail[0];
  in.modulus_scale = episode_.modulus_scale = tail[1];
  in.grip_scale = episode_.grip_scale = tail[2];
  in.bent_depth = instance_.bent_depth;  // the start has been played; recorded only
  apply_instance(in, true);
  static_cast<Instance&>(episode_) = in;
  goal_.assign(tail - 2 - G, tail - 2);
  state_.grip_angle = tail[-2];
  state_.grip_stiffness = tail[-1] > 0 ? tail[-1] : std::nan("");
  size_t k = 0;
  for (size_t i = 0; i < N; ++i) state_.x[i] = v[k++];
  for (size_t i = 0; i < N; ++i) state_.v[i] = v[k++];
  for (size_t i = 0; i < P; ++i) state_.eps_p[i] = v[k++];
  for (auto& p : state_.plastic) {
    p.peak_strain = v[k++];
    p.peak_moment = v[k++];
  }
  solver_.refresh_caches(state_);
  state_.time = v[k++];
  state_.substeps = static_cast<int64_t>(v[k++]);
  state_.at_limit = static_cast<int>(v[k++]);
  state_.motor_force = v[k++];
  state_.blown_up = v[k++] != 0;
  const double why = v[k++];
  state_.blowup = static_cast<BlowUp>(static_cast<int>(why));
  steps_ = static_cast<int>(v[k++]);
  return_ = v[k++];
  distance_ = v[k++];
  for (Eigen::Index i = 0; i < obs_.size(); ++i) obs_[i] = v[k++];
  state_.contacts.clear();  // diagnostics of a substep the flattened state does not hold
  state_.self_contact = SelfContact{};
  state_.grip_viscous[0] = state_.grip_viscous[1] = 0.0;
  chain_->sync(state_, 0.0);
}

StepResult WireEnv::step(const Eigen::Ref<const Eigen::VectorXd>& action) {
  if (action.size() != action_dims_)
    throw std::invalid_argument("the wire takes " + std::to_string(action_dims_) + " action value(s) (task.action = " +
                                config().task.action + "), got " + std::to_string(action.size()));
  if (!action.allFinite()) throw std::invalid_argument("action is not finite");
  // the command, then what the grip receives: plus the actuator's noise, clipped, times its gain
  const auto received = [&](int i) {
    const double cmd = std::clamp(action[i], -1.0, 1.0);
    const double noise =
        instance_.action_noise > 0
            ? instance_.action_noise * counter_normal(instance_.noise_seed, 2 * static_cast<uint64_t>(steps_), i)
            : 0.0;
    return instance_.actuator_gain * std::clamp(cmd + noise, -1.0, 1.0);
  };
  const double a = received(0);
  const Config& c = config();
  double motion = std::abs(std::clamp(action[0], -1.0, 1.0));
  StepResult r;
  r.info.applied_action = action;
  r.info.applied_action[0] = a;
  if (action_dims_ >= 2) {
    const double w = received(1);
    r.info.applied_action[1] = w;
    solver_.set_angular_speed(w * c.gripper.max_angular_speed);
    motion = std::max(motion, std::abs(std::clamp(action[1], -1.0, 1.0)));
  }
  if (action_dims_ >= 3) state_.grip_stiffness = commanded_stiffness(action[2]);
  r.info.motion = motion;
  using clock = std::chrono::steady_clock;
  const auto t0 = clock::now();
  const double queried = solver_.box2d_query_seconds();
  for (int k = 0; k < c.sim.action_repeat && !state_.blown_up; ++k) {
    const SolveStats st = solver_.step(state_, a * c.gripper.max_speed);
    r.info.solver_iterations = st.iterations;
  }
  const auto t1 = clock::now();
  timing_.solver_s += std::chrono::duration<double>(t1 - t0).count();
  timing_.contact_query_s += solver_.box2d_query_seconds() - queried;
  ++steps_;
  if (state_.blown_up) {
    // the state is the last valid substep's; the episode terminates (nothing to bootstrap from)
    r.info.blowup = true;
    r.info.blowup_kind = state_.blowup;
    r.terminated = true;
    r.reward = task_reward({}, goal_, motion, true, c.task);
  } else {
    GripLoad load;
    Eigen::VectorXd o = observe(&r.info.achieved, &load);
    fill_history(o, &obs_, action);
    obs_ = std::move(o);
    r.info.grip_force = load.force;
    r.info.grip_torque = load.torque;
    distance_ = curvature_distance(r.info.achieved, goal_);
    r.reward = task_reward(r.info.achieved, goal_, motion, false, c.task);
    r.truncated = steps_ >= c.task.episode_steps;
    const auto t2 = clock::now();
    chain_->sync(state_, a * c.gripper.max_speed);
    timing_.box2d_s += std::chrono::duration<double>(clock::now() - t2).count();
  }
  return_ += r.reward;
  r.observation = obs_;
  r.info.distance = distance_;
  r.info.gripper_position = state_.x[2 * model().n];
  r.info.max_plastic_rotation = WireSolver::max_plastic_rotation(state_);
  r.info.motor_force = state_.motor_force;
  r.info.contacts = state_.contacts;
  if (model().self_contact) state_.self_contact.gap = solver_.self_gap(state_.x);  // once a control step
  r.info.self_contact = state_.self_contact;
  for (const JointPlastic& p : state_.plastic) r.info.peak_strain = std::max(r.info.peak_strain, p.peak_strain);
  r.info.strain_limit = r.info.peak_strain > c.material.strain_limit;
  if (r.info.blowup) {  // the last valid state's load, as the observation kept
    const GripLoad load = solver_.grip_load(state_);
    r.info.grip_force = load.force;
    r.info.grip_torque = load.torque;
  }
  return r;
}

}  // namespace ductile
