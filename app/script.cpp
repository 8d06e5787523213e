#include "app/script.hpp"

#include <cmath>

#include "core/io.hpp"

namespace ductile {

ActionScript ActionScript::parse(const std::string& sine_text, const std::string& actions_file) {
  if (sine_text.empty() == actions_file.empty()) throw InputError("give exactly one of --sine or --actions");
  ActionScript s;
  if (!sine_text.empty()) {
    s.is_sine = true;
    s.sine = parse_sine(sine_text);
    return s;
  }
  s.actions = read_numeric_csv(actions_file, 1, 1);
  for (Eigen::Index i = 0; i < s.actions.rows(); ++i)
    if (std::abs(s.actions(i, 0)) > 1.0)
      throw InputError(actions_file + ": action " + num(s.actions(i, 0)) + " in data row " + std::to_string(i + 1) +
                       " is outside [-1, 1]");
  return s;
}

int ActionScript::default_steps(const Config& cfg) const {
  return is_sine ? cfg.task.episode_steps : static_cast<int>(actions.rows());
}

double ActionScript::action(const WireEnv& env, int k) const {
  if (is_sine) return sine_action(env.config(), sine, k, env.state().x[2 * env.model().n]);
  return k < actions.rows() ? actions(k, 0) : 0.0;
}

} // namespace ductile
