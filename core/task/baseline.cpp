#include "core/task/baseline.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "core/task/env.hpp"
#include "core/task/goal_family.hpp"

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

namespace {

// adds control step k's result to an episode's outcome; true when the episode is over
bool record(ScriptOutcome& out, const StepResult& r, int k, double threshold) {
  out.episode_return += r.reward;
  if (r.info.distance < threshold && !r.info.blowup) {
    if (out.success_step < 0) out.success_step = k;
  } else {
    out.success_step = -1;
  }
  out.final_distance = r.info.distance;
  return r.terminated || r.truncated;
}

}  // namespace

ScriptOutcome run_script(const Config& cfg, const std::vector<double>& goal, const std::vector<double>& actions,
                         const Instance& instance, bool noise) {
  WireEnv env(scripted_task(cfg), goal);
  env.reset_instance(instance, goal, noise);
  ScriptOutcome out;
  Eigen::VectorXd a(1);
  const int n = static_cast<int>(actions.size());
  for (int k = 0; k < cfg.task.episode_steps; ++k) {
    a[0] = k < n ? actions[k] : 0.0;
    if (record(out, env.step(a), k, cfg.task.threshold)) break;
  }
  out.distance = out.final_distance;
  return out;
}

namespace {

// L after the script and `settle` steps at rest from `start` (infinity if the simulation blows up)
double script_distance(WireEnv& env, const WireEnv::Snapshot& start, const TwoPhase& s, int settle) {
  env.restore(start);
  const int steps = static_cast<int>(std::ceil(s.push) + std::ceil(s.pull)) + settle;
  Eigen::VectorXd a(1);
  for (double v : two_phase_actions(s, steps)) {
    a[0] = v;
    if (env.step(a).info.blowup) return std::numeric_limits<double>::infinity();
  }
  return env.distance();
}

}  // namespace

namespace {

// the grid of two_phase_grid() from the environment's current state (`steps`: the episode's length),
// with `rest` also the plan (0, 0)
std::vector<TwoPhaseShape> grid_from(WireEnv& env, const Config& cfg, int settle_steps, int steps, bool rest_too) {
  std::vector<TwoPhaseShape> out;
  const double stop = cfg.gripper.travel_min * cfg.wire.length;
  Eigen::VectorXd in(1), outward(1), rest = Eigen::VectorXd::Zero(1);
  in << -1.0;
  outward << 1.0;
  const WireEnv::Snapshot start = env.snapshot();
  if (rest_too && settle_steps <= steps) {  // the plan (0, 0)
    bool ok = true;
    for (int r = 0; r < settle_steps && ok; ++r) ok = !env.step(rest).info.blowup;
    if (ok) out.push_back({{0.0, 0.0}, observed_curvature(env.model(), env.state())});
    env.restore(start);
  }
  for (int p = 1; p <= steps / 2; ++p) {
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
  env.restore(start);
  return out;
}

// pattern search on the real lengths from `best` down to `finest` (a step halved when no neighbour
// is better), each plan simulated from `start`; at most `budget` simulations (negative: no bound);
// pushes of length 0 only with `zero_push` (a plan that only pulls, or rests)
int pattern_search(WireEnv& env, const WireEnv::Snapshot& start, NearestTwoPhase& best, int settle_steps, int room,
                   double coarsest, double finest, int budget, bool zero_push, long long* simulated = nullptr) {
  int evaluations = 0;
  for (double h = coarsest; h >= finest; h *= 0.5) {
    for (bool improved = true; improved;) {
      improved = false;
      const TwoPhase c = best.script;
      const TwoPhase trials[4] = {
          {c.push + h, c.pull}, {c.push - h, c.pull}, {c.push, c.pull + h}, {c.push, c.pull - h}};
      for (const TwoPhase& t : trials) {
        if (t.push < 0 || (t.push == 0 && !zero_push) || t.pull < 0) continue;
        if (std::ceil(t.push) + std::ceil(t.pull) + settle_steps > room) continue;  // no room
        if (budget >= 0 && evaluations >= budget) return evaluations;
        const double d = script_distance(env, start, t, settle_steps);
        if (simulated) *simulated += static_cast<long long>(std::ceil(t.push) + std::ceil(t.pull)) + settle_steps;
        ++evaluations;
        if (d < best.distance) {
          best.distance = d;
          best.script = t;
          improved = true;
        }
      }
    }
  }
  return evaluations;
}

}  // namespace

std::vector<TwoPhaseShape> two_phase_grid(const Config& cfg, int settle_steps, const Instance& instance) {
  WireEnv env(scripted_task(cfg), {});
  env.reset_instance(instance, std::vector<double>(cfg.task.tracked_points - 2, 0.0), false);
  return grid_from(env, cfg, settle_steps, cfg.task.episode_steps, false);
}

NearestTwoPhase nearest_two_phase(const Config& cfg, const std::vector<TwoPhaseShape>& grid,
                                  const std::vector<double>& goal, int settle_steps, const Instance& instance) {
  NearestTwoPhase best;
  best.distance = std::numeric_limits<double>::infinity();
  for (const TwoPhaseShape& g : grid) {
    const double d = curvature_distance(g.curvature, goal);
    if (d < best.distance) best.script = g.script, best.distance = d;
  }
  if (!std::isfinite(best.distance)) return best;
  WireEnv env(scripted_task(cfg), goal);
  env.reset_instance(instance, goal, false);
  const WireEnv::Snapshot start = env.snapshot();
  best.evaluations = pattern_search(env, start, best, settle_steps, cfg.task.episode_steps, 0.5, 1.0 / 64, -1, false);
  return best;
}

std::vector<Goal> training_library(const Config& task, int count) {
  Config c = task;
  c.goals.on_instance = false;  // the family's goals on the nominal model from the straight wire
  c.goals.bent_start = 0;
  c.domain.randomize = false;
  const GoalFamily family(c);
  std::vector<Goal> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) out.push_back(family.draw(static_cast<uint64_t>(i)).goal);
  return out;
}

int nearest_goal(const std::vector<Goal>& library, const std::vector<double>& goal) {
  int best = -1;
  double bd = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < library.size(); ++i) {
    const double d = curvature_distance(library[i].curvature, goal);
    if (d < bd) bd = d, best = static_cast<int>(i);
  }
  return best;
}

MpcOutcome run_mpc(const Config& cfg, const std::vector<double>& goal, const Instance& instance,
                   const MpcOptions& o) {
  if (o.replan_every < 1) throw std::invalid_argument("mpc: replan_every must be at least 1");
  const Config c = scripted_task(cfg);
  WireEnv world(c, goal), plan_env(c, goal);
  world.reset_instance(instance, goal, true);
  plan_env.reset_instance(Instance{}, goal, false);  // the nominal model
  MpcOutcome res;
  ScriptOutcome& out = res.outcome;
  std::vector<double> plan;  // the actions left of the current plan
  size_t next = 0;
  Eigen::VectorXd a(1);
  const int steps = c.task.episode_steps;
  for (int k = 0; k < steps; ++k) {
    if (k % o.replan_every == 0) {
      // the plan, searched again from the true state on the nominal model
      WireEnv::Snapshot now = world.snapshot();
      now.steps = 0;
      plan_env.adopt(now);
      const WireEnv::Snapshot start = plan_env.snapshot();
      const int room = steps - k;
      NearestTwoPhase best;
      // the rest of the current plan, as lengths (push, pull)
      double push = 0, pull = 0;
      for (size_t i = next; i < plan.size(); ++i) (plan[i] < 0 ? push : pull) += std::abs(plan[i]);
      best.script = {push, pull};
      best.distance = std::ceil(push) + std::ceil(pull) + o.settle_steps <= room
                          ? script_distance(plan_env, start, best.script, o.settle_steps)
                          : std::numeric_limits<double>::infinity();
      if (res.plans == 0) {
        // the first plan: the nearest of the grid from this state
        for (const TwoPhaseShape& g : grid_from(plan_env, c, o.settle_steps, room, true)) {
          res.simulated += static_cast<long long>(g.script.push + g.script.pull) + o.settle_steps;
          const double d = curvature_distance(g.curvature, goal);
          if (d < best.distance) best.script = g.script, best.distance = d;
        }
      }
      pattern_search(plan_env, start, best, o.settle_steps, room, res.plans == 0 ? 0.5 : 2.0, 1.0 / 16,
                     o.max_evaluations, true, &res.simulated);
      plan = two_phase_actions(best.script, static_cast<int>(std::ceil(best.script.push) + std::ceil(best.script.pull)));
      next = 0;
      ++res.plans;
    }
    a[0] = next < plan.size() ? plan[next++] : 0.0;
    res.actions.push_back(a[0]);
    if (record(out, world.step(a), k, c.task.threshold)) break;
  }
  out.distance = out.final_distance;
  return res;
}

}  // namespace ductile
