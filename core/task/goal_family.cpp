#include "core/task/goal_family.hpp"

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "core/task/env.hpp"
#include "core/util/io.hpp"
#include "core/util/rng.hpp"

namespace ductile {

namespace fs = std::filesystem;

std::vector<std::string> goal_files_in(const std::string& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError("goals.folder: '" + folder + "' is not a directory");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    const fs::path& p = e.path();
    if (e.is_regular_file() && p.extension() == ".json" && p.filename() != "index.json") out.push_back(p.string());
  }
  if (ec) throw InputError("goals.folder: cannot list '" + folder + "': " + ec.message());
  std::sort(out.begin(), out.end());
  if (out.empty()) throw InputError("goals.folder: '" + folder + "' holds no goal files (*.json)");
  return out;
}

uint64_t goal_set_seed(uint64_t set_seed, uint64_t i) { return (1ULL << 40) + (set_seed << 20) + i; }

GoalFamily::GoalFamily(const Config& cfg) : cfg_(cfg), goal_cfg_(scripted_task(cfg)) {
  // goals are made with the task's unscaled model in the paper's mode (no nested family)
  WireSolver solver(WireModel::build(goal_cfg_));
  straight_ = observed_curvature(solver.model(), solver.initial_state());
  if (!cfg.goals.folder.empty()) {
    files_ = goal_files_in(cfg.goals.folder);
    for (const auto& f : files_) folder_goals_.push_back(load_goal(f, goal_cfg_));
  }
}

EpisodeDraw GoalFamily::draw(uint64_t seed, bool with_goal) const {
  Rng rng(seed ^ 0x9e3779b97f4a7c15ULL);
  EpisodeDraw d;
  const GoalFamilyDef& g = cfg_.goals;
  // the start, the randomisation and the noise: their own stream, so that the goal does not
  // change them (and, made on the unscaled model, is not changed by them)
  {
    Rng r2(seed ^ 0x3c6ef372fe94f82bULL);
    const double u = r2.uniform();
    const double depth = r2.uniform(g.bent_push[0], g.bent_push[1]);
    if (u < g.bent_start) d.bent_depth = depth;
    const DomainDef& r = cfg_.domain;
    const double f[3] = {r2.uniform(r.yield_stress_scale[0], r.yield_stress_scale[1]),
                         r2.uniform(r.youngs_modulus_scale[0], r.youngs_modulus_scale[1]),
                         r2.uniform(r.grip_stiffness_scale[0], r.grip_stiffness_scale[1])};
    if (r.randomize) {
      d.yield_scale = f[0];
      d.modulus_scale = f[1];
      d.grip_scale = f[2];
      // drawn after the three above, so that they stay what version 1 drew
      d.actuator_gain = r2.uniform(r.actuator_gain_scale[0], r.actuator_gain_scale[1]);
    }
    d.action_noise = cfg_.task.action_noise;
    d.tracker_noise = cfg_.task.tracker_noise;
    d.noise_seed = (seed ^ 0x5851f42d4c957f2dULL) % kMaxNoiseSeed;
  }
  if (!with_goal) {
    // no goal
  } else if (!folder_goals_.empty()) {
    d.goal_file = static_cast<int>(rng.below(folder_goals_.size()));
    d.goal = folder_goals_[d.goal_file];
  } else {
    for (;; ++d.redraws) {
      if (d.redraws == 100)
        throw std::runtime_error(
            "goals: 100 sine goals in a row were nearer than goals.min_distance to the "
            "straight wire (or to the episode's start) or blew up; widen goals.amplitude or goals.duration");
      SineSpec s;
      s.amplitude = rng.uniform(g.amplitude[0], g.amplitude[1]);
      s.period = rng.uniform(g.period[0], g.period[1]);
      s.duration = rng.uniform(g.duration[0], g.duration[1]);
      std::vector<double> start;  // the instance's start: a goal must be away from it too
      try {
        d.goal = g.on_instance ? make_instance_goal(goal_cfg_, s, d, &start) : make_sine_goal(goal_cfg_, s);
      } catch (const std::runtime_error&) {
        continue;  // a blow-up: not a goal
      }
      if (curvature_distance(d.goal.curvature, straight_) >= g.min_distance &&
          (start.empty() || curvature_distance(d.goal.curvature, start) >= g.min_distance))
        break;
    }
  }
  return d;
}

}  // namespace ductile
