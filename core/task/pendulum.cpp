#include "core/task/pendulum.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/model/material.hpp"

namespace ductile {

namespace {
double angle_normalize(double x) { return std::fmod(std::fmod(x + kPi, 2 * kPi) + 2 * kPi, 2 * kPi) - kPi; }
}  // namespace

Eigen::VectorXd PendulumEnv::observe() const {
  Eigen::VectorXd o(3);
  o << std::cos(th_), std::sin(th_), thdot_;
  return o;
}

Eigen::VectorXd PendulumEnv::reset(uint64_t seed) {
  std::mt19937_64 rng(seed);
  // uniform doubles from the raw engine output, identical on every standard library
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * ((rng() >> 11) * 0x1.0p-53); };
  th_ = uniform(-kPi, kPi);
  thdot_ = uniform(-1, 1);
  steps_ = 0;
  return observe();
}

StepResult PendulumEnv::step(const Eigen::Ref<const Eigen::VectorXd>& action) {
  if (action.size() != 1 || !std::isfinite(action[0])) throw std::invalid_argument("pendulum takes one finite action");
  const double u = std::clamp(action[0], -1.0, 1.0) * max_torque;
  StepResult r;
  const double th = angle_normalize(th_);
  r.reward = -(th * th + 0.1 * thdot_ * thdot_ + 0.001 * u * u);
  double newthdot = thdot_ + (3 * g / (2 * l) * std::sin(th_) + 3.0 / (m * l * l) * u) * dt;
  newthdot = std::clamp(newthdot, -max_speed, max_speed);
  th_ += newthdot * dt;
  thdot_ = newthdot;
  ++steps_;
  r.observation = observe();
  r.truncated = steps_ >= episode_steps;
  return r;
}

}  // namespace ductile
