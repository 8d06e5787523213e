#include "core/baseline.hpp"

#include <limits>
#include <stdexcept>

#include "core/env.hpp"

namespace ductile {

std::vector<double> default_push_speeds() { return {1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1}; }

std::vector<Push> monotone_pushes(const Config& cfg, const std::vector<double>& speeds, int settle_steps) {
  std::vector<Push> out;
  WireEnv env(cfg, {});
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

}  // namespace ductile
