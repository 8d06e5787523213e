// ductile — hindsight experience replay (see her.hpp).
#include "agents/her.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/task/env.hpp"

namespace ductile {

std::vector<HerTransition> HerEpisode::relabel(int k, int goal_offset, const TaskDef& task, Rng& rng) const {
  std::vector<HerTransition> out;
  if (k <= 0 || steps_.empty()) return out;
  out.reserve(steps_.size() * static_cast<size_t>(k));
  const size_t T = steps_.size();
  for (size_t t = 0; t < T; ++t) {
    const HerStep& s = steps_[t];
    for (int j = 0; j < k; ++j) {
      const size_t f = t + static_cast<size_t>(rng.below(T - t));  // a future step, t itself included
      const std::vector<double>& goal = steps_[f].achieved;
      HerTransition h;
      h.obs = s.obs;
      h.next_obs = s.next_obs;
      for (size_t i = 0; i < goal.size(); ++i) {
        h.obs[goal_offset + static_cast<Eigen::Index>(i)] = static_cast<float>(goal[i]);
        h.next_obs[goal_offset + static_cast<Eigen::Index>(i)] = static_cast<float>(goal[i]);
      }
      h.act = s.act;
      h.reward = static_cast<float>(task_reward(s.achieved, goal, s.motion, s.blowup, task));
      h.terminated = s.terminated;
      h.truncated = s.truncated;
      out.push_back(std::move(h));
    }
  }
  return out;
}

std::vector<double> HerEpisode::flatten() const {
  std::vector<double> v;
  for (const HerStep& s : steps_) {
    for (Eigen::Index i = 0; i < s.obs.size(); ++i) v.push_back(s.obs[i]);
    for (Eigen::Index i = 0; i < s.act.size(); ++i) v.push_back(s.act[i]);
    for (Eigen::Index i = 0; i < s.next_obs.size(); ++i) v.push_back(s.next_obs[i]);
    v.insert(v.end(), s.achieved.begin(), s.achieved.end());
    v.insert(v.end(), {s.motion, s.blowup ? 1.0 : 0.0, s.terminated ? 1.0 : 0.0, s.truncated ? 1.0 : 0.0});
  }
  return v;
}

void HerEpisode::restore(const std::vector<double>& rows, int od, int ad, int ng) {
  const size_t w = static_cast<size_t>(width(od, ad, ng));
  if (rows.size() % w != 0) throw std::invalid_argument("HER episode: " + std::to_string(rows.size()) +
                                                       " values are not rows of " + std::to_string(w));
  std::vector<HerStep> steps;
  for (size_t r = 0; r < rows.size() / w; ++r) {
    const double* p = rows.data() + r * w;
    for (size_t i = 0; i < w; ++i)
      if (!std::isfinite(p[i])) throw std::invalid_argument("HER episode: a non-finite value");
    HerStep s;
    s.obs = Eigen::Map<const Eigen::VectorXd>(p, od).cast<float>();
    s.act = Eigen::Map<const Eigen::VectorXd>(p + od, ad).cast<float>();
    s.next_obs = Eigen::Map<const Eigen::VectorXd>(p + od + ad, od).cast<float>();
    s.achieved.assign(p + 2 * od + ad, p + 2 * od + ad + ng);
    const double* tail = p + 2 * od + ad + ng;
    if (!(tail[0] >= 0 && tail[0] <= 1)) throw std::invalid_argument("HER episode: a motion outside [0, 1]");
    for (int i = 1; i < 4; ++i)
      if (tail[i] != 0 && tail[i] != 1) throw std::invalid_argument("HER episode: a flag that is not 0 or 1");
    s.motion = tail[0];
    s.blowup = tail[1] != 0;
    s.terminated = tail[2] != 0;
    s.truncated = tail[3] != 0;
    steps.push_back(std::move(s));
  }
  steps_ = std::move(steps);
}

}  // namespace ductile
