// ductile — Gymnasium's Pendulum-v1 in C++, a sanity environment for the agents.
//
// theta'' = 3 g / (2 l) sin(theta) + 3 / (m l^2) u, semi-implicit Euler with dt = 0.05, speed
// clipped to 8, torque u = 2 a for a in [-1, 1]; reward -(theta^2 + 0.1 theta'^2 + 0.001 u^2) with
// theta normalised to [-pi, pi); random start theta in [-pi, pi], theta' in [-1, 1]; 200 steps.
#pragma once

#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/task/env.hpp"

namespace ductile {

class PendulumEnv final : public Env {
public:
  static constexpr double max_speed = 8, max_torque = 2, dt = 0.05, g = 10, m = 1, l = 1;
  static constexpr int episode_steps = 200;

  int observation_size() const override { return 3; }
  int action_size() const override { return 1; }
  Eigen::VectorXd reset(uint64_t seed) override;
  StepResult step(const Eigen::Ref<const Eigen::VectorXd>& action) override;
  bool deterministic() const override { return false; }
  std::string name() const override { return "pendulum"; }
  std::vector<double> save_state() const override { return {th_, thdot_, static_cast<double>(steps_)}; }
  void load_state(const std::vector<double>& s) override {
    if (s.size() != 3) throw std::invalid_argument("pendulum state has 3 values");
    th_ = s[0];
    thdot_ = s[1];
    steps_ = static_cast<int>(s[2]);
  }
  double theta() const { return th_; }
  double theta_dot() const { return thdot_; }

private:
  Eigen::VectorXd observe() const;
  double th_ = 0, thdot_ = 0;
  int steps_ = 0;
};

}  // namespace ductile
