#include "core/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/env.hpp"

namespace ductile {

std::vector<double> default_push_speeds() { return {1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1}; }

std::vector<Push> monotone_pushes(const Config& cfg, const std::vector<double>& speeds, int settle_steps) {
  std::vector<Push> out;
  WireEnv env(scripted_task(cfg), {});
  const double stop = cfg.gripper.travel_min * cfg.wire.length;
  Eigen::VectorXd push(1), rest = Eigen::VectorXd::Zero(1);
  for (double v : speeds) {
    if (!(v > 0 && v <= 1)) throw std::invalid_argument("push speeds must be in (0, 1]");
    env.reset(0);
    push[0] = -v;
    for (int k = 1; k <= cfg.task.episode_steps / 2; ++k) {
      if (env.step(push).info.blowup) break;
      const WireEnv::Snapshot pushed = env.snapshot();
      bool ok = true;
      for (int r = 0; r < settle_steps && ok; ++r) ok = !env.step(rest).info.blowup;
      if (ok) out.push_back({v, k, observed_curvature(env.model(), env.state())});
      env.restore(pushed);
      if (env.state().at_limit < 0 || env.state().x[2 * env.model().n] <= stop) break;
    }
  }
  return out;
}

NearestPush nearest_push(const std::vector<Push>& family, const std::vector<double>& goal) {
  NearestPush best;
  best.distance = std::numeric_limits<double>::infinity();
  for (const Push& p : family) {
    const double d = curvature_distance(p.curvature, goal);
    if (d < best.distance) best = {d, p};
  }
  return best;
}

std::vector<double> two_phase_actions(const TwoPhase& s, int steps) {
  std::vector<double> a(std::max(0, steps), 0.0);
  int k = 0;
  const auto phase = [&](double length, double sign) {
    for (double left = length; left > 0 && k < steps; left -= 1) a[k++] = sign * std::min(1.0, left);
  };
  phase(s.push, -1.0);
  phase(s.pull, 1.0);
  return a;
}

ScriptOutcome run_script(const Config& cfg, const std::vector<double>& goal, const std::vector<double>& actions) {
  WireEnv env(scripted_task(cfg), goal);
  env.reset(0, goal);
  ScriptOutcome out;
  Eigen::VectorXd a(1);
  const int n = static_cast<int>(actions.size());
  for (int k = 0; k < cfg.task.episode_steps; ++k) {
    a[0] = k < n ? actions[k] : 0.0;
    const StepResult r = env.step(a);
    out.episode_return += r.reward;
    if (r.info.distance < cfg.task.threshold && !r.info.blowup) {
      if (out.success_step < 0) out.success_step = k;
    } else {
      out.success_step = -1;
    }
    out.final_distance = r.info.distance;
    if (r.terminated || r.truncated) break;
  }
  out.distance = out.final_distance;
  return out;
}

namespace {

// L after the script and `settle` steps at rest (infinity if the simulation blows up)
double script_distance(WireEnv& env, const TwoPhase& s, const std::vector<double>& goal, int settle) {
  env.reset(0, goal);
  const int steps = static_cast<int>(std::ceil(s.push) + std::ceil(s.pull)) + settle;
  Eigen::VectorXd a(1);
  for (double v : two_phase_actions(s, steps)) {
    a[0] = v;
    if (env.step(a).info.blowup) return std::numeric_limits<double>::infinity();
  }
  return env.distance();
}

}  // namespace

std::vector<TwoPhaseShape> two_phase_grid(const Config& cfg, int settle_steps) {
  std::vector<TwoPhaseShape> out;
  WireEnv env(scripted_task(cfg), {});
  env.reset(0, std::vector<double>(cfg.task.tracked_points - 2, 0.0));
  const double stop = cfg.gripper.travel_min * cfg.wire.length;
  Eigen::VectorXd in(1), outward(1), rest = Eigen::VectorXd::Zero(1);
  in << -1.0;
  outward << 1.0;
  for (int p = 1; p <= cfg.task.episode_steps / 2; ++p) {
    if (env.step(in).info.blowup) break;
    const WireEnv::Snapshot pushed = env.snapshot();
    const double depth = cfg.wire.length - env.state().x[2 * env.model().n];
    for (int q = 0;; ++q) {
      bool ok = true;
      if (q > 0) ok = !env.step(outward).info.blowup;
      if (!ok) break;
      const WireEnv::Snapshot pulled = env.snapshot();
      for (int r = 0; r < settle_steps && ok; ++r) ok = !env.step(rest).info.blowup;
      if (ok)
        out.push_back({{static_cast<double>(p), static_cast<double>(q)}, observed_curvature(env.model(), env.state())});
      env.restore(pulled);
      // pulled back to where the push started, or to the far travel limit
      if (cfg.wire.length - env.state().x[2 * env.model().n] <= -0.001 * cfg.wire.length || env.state().at_limit > 0 ||
          q > p + 2 || depth <= 0)
        break;
    }
    env.restore(pushed);
    if (env.state().at_limit < 0 || env.state().x[2 * env.model().n] <= stop) break;
  }
  return out;
}

NearestTwoPhase nearest_two_phase(const Config& cfg, const std::vector<TwoPhaseShape>& grid,
                                  const std::vector<double>& goal, int settle_steps) {
  NearestTwoPhase best;
  best.distance = std::numeric_limits<double>::infinity();
  for (const TwoPhaseShape& g : grid) {
    const double d = curvature_distance(g.curvature, goal);
    if (d < best.distance) best.script = g.script, best.distance = d;
  }
  if (!std::isfinite(best.distance)) return best;
  // pattern search on the real lengths: halve the step when no neighbour is better
  WireEnv env(scripted_task(cfg), goal);
  for (double h = 0.5; h >= 1.0 / 64; h *= 0.5) {
    for (bool improved = true; improved;) {
      improved = false;
      const TwoPhase c = best.script;
      const TwoPhase trials[4] = {
          {c.push + h, c.pull}, {c.push - h, c.pull}, {c.push, c.pull + h}, {c.push, c.pull - h}};
      for (const TwoPhase& t : trials) {
        if (t.push <= 0 || t.pull < 0) continue;
        if (std::ceil(t.push) + std::ceil(t.pull) + settle_steps > cfg.task.episode_steps) continue;  // no room
        const double d = script_distance(env, t, goal, settle_steps);
        ++best.evaluations;
        if (d < best.distance) {
          best.distance = d;
          best.script = t;
          improved = true;
        }
      }
    }
  }
  return best;
}

}  // namespace ductile
