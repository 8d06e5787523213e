#include "core/goal.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/env.hpp"
#include "core/io.hpp"
#include "core/material.hpp"

namespace ductile {

using nlohmann::json;

SineSpec parse_sine(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    char* end = nullptr;
    const double d = std::strtod(cell.c_str(), &end);
    if (cell.empty() || end != cell.c_str() + cell.size() || !std::isfinite(d))
      throw InputError("--sine: '" + cell + "' is not a finite number (expected A,P,D)");
    v.push_back(d);
  }
  if (v.size() != 3) throw InputError("--sine expects AMPLITUDE,PERIOD,DURATION, got '" + text + "'");
  SineSpec s{v[0], v[1], v[2]};
  if (s.amplitude < 0 || s.amplitude > 1)
    throw InputError("--sine: amplitude " + num(s.amplitude) + " m is out of range [0, 1]");
  if (s.period <= 0 || s.period > 1e4)
    throw InputError("--sine: period " + num(s.period) + " s is out of range (0, 10000]");
  if (s.duration <= 0 || s.duration > 1e5)
    throw InputError("--sine: duration " + num(s.duration) + " s is out of range (0, 100000]");
  return s;
}

int sine_steps(const Config& cfg, const SineSpec& s) {
  const double tc = cfg.sim.dt * cfg.sim.action_repeat;
  return std::max(1, static_cast<int>(std::lround(s.duration / tc)));
}

double sine_action(const Config& cfg, const SineSpec& s, int k, double x) {
  if (k >= sine_steps(cfg, s)) return 0.0;
  const double tc = cfg.sim.dt * cfg.sim.action_repeat;
  const double t1 = (k + 1) * tc;
  const double target = cfg.wire.length - s.amplitude * std::sin(2.0 * kPi * t1 / s.period);
  return std::clamp((target - x) / (cfg.gripper.max_speed * tc), -1.0, 1.0);
}

Goal make_sine_goal(const Config& cfg, const SineSpec& s, WireState* final_state) {
  const Config plain = scripted_task(cfg);  // from the straight wire, whatever the task's mode
  WireEnv env(plain, {});
  Goal g;
  g.sine = s;
  g.config = cfg;
  Eigen::VectorXd a(1);
  const int n = env.model().n;
  for (int k = 0; k < sine_steps(cfg, s); ++k) {
    a[0] = sine_action(cfg, s, k, env.state().x[2 * n]);
    g.actions.push_back(a[0]);
    const StepResult r = env.step(a);
    if (r.info.blowup)
      throw std::runtime_error(std::string("the simulation blew up while making the goal: ") +
                               blowup_name(env.state().blowup));
  }
  if (final_state) *final_state = env.state();
  g.curvature = observed_curvature(env.model(), env.state());
  g.points = tracked_points(env.model(), env.state(), cfg.task.tracked_points);
  g.wire = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(env.state().x.data(), n + 1, 2);
  return g;
}

namespace {

json points_json(const Eigen::MatrixXd& p) {
  json a = json::array();
  for (Eigen::Index i = 0; i < p.rows(); ++i) a.push_back({p(i, 0), p(i, 1)});
  return a;
}

Eigen::MatrixXd points_from(const json& a, const std::string& what) {
  if (!a.is_array()) throw InputError(what + " must be an array of [x, y]");
  Eigen::MatrixXd p(a.size(), 2);
  for (size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_array() || a[i].size() != 2 || !a[i][0].is_number() || !a[i][1].is_number())
      throw InputError(what + "[" + std::to_string(i) + "] must be [x, y]");
    p(i, 0) = a[i][0].get<double>();
    p(i, 1) = a[i][1].get<double>();
  }
  return p;
}

// keys that change the shape a trajectory produces or how it is observed
const std::vector<std::string> kShapeKeys = {"wire.",
                                             "material.",
                                             "grip.",
                                             "gripper.",
                                             "sim.dt",
                                             "sim.substeps",
                                             "sim.action_repeat",
                                             "sim.gravity",
                                             "sim.inertia_scale",
                                             "task.tracked_points",
                                             "task.curvature_scale",
                                             "task.signed_curvature"};

}  // namespace

void save_goal(const Goal& g, const std::string& path) {
  json j;
  j["format"] = "ductile-goal";
  j["version"] = 1;
  j["curvature"] = g.curvature;
  j["tracked_points"] = points_json(g.points);
  j["wire"] = points_json(g.wire);
  j["sine"] = {{"amplitude", g.sine.amplitude}, {"period", g.sine.period}, {"duration", g.sine.duration}};
  j["actions"] = g.actions;
  json cfg = json::object();
  for (const auto& f : config_fields())
    cfg[f.key] = (f.type == "string" || f.type == "array") ? json::parse(get_text(g.config, f.key))
                                                           : json(get_value(g.config, f.key));
  j["config"] = cfg;
  write_file_atomic(path, j.dump(1) + "\n");
}

Goal load_goal(const std::string& path, const Config& current) {
  const std::string text = read_text_file(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  try {
    if (!j.is_object() || j.value("format", "") != "ductile-goal")
      throw InputError(path + ": not a ductile goal file (missing \"format\": \"ductile-goal\")");
    if (j.value("version", 0) != 1)
      throw InputError(path + ": unsupported goal file version " + j.value("version", json(0)).dump());
    Goal g;
    if (!j.contains("curvature") || !j["curvature"].is_array())
      throw InputError(path + ": \"curvature\" must be an array of numbers");
    for (const auto& v : j["curvature"]) {
      if (!v.is_number()) throw InputError(path + ": \"curvature\" holds a non-number");
      g.curvature.push_back(v.get<double>());
      if (!std::isfinite(g.curvature.back())) throw InputError(path + ": non-finite curvature");
    }
    if (j.contains("tracked_points")) g.points = points_from(j["tracked_points"], path + ": tracked_points");
    if (j.contains("wire")) g.wire = points_from(j["wire"], path + ": wire");
    if (j.contains("sine")) {
      const auto& s = j["sine"];
      g.sine = {s.value("amplitude", 0.0), s.value("period", 1.0), s.value("duration", 0.0)};
    }
    if (j.contains("actions"))
      for (const auto& v : j["actions"]) g.actions.push_back(v.get<double>());
    if (!j.contains("config") || !j["config"].is_object())
      throw InputError(path + ": missing \"config\" (the configuration the goal was made with)");
    Config made;
    for (const auto& [key, value] : j["config"].items()) {
      std::ostringstream os;
      os.precision(17);
      const auto& fields = config_fields();
      const auto it = std::find_if(fields.begin(), fields.end(), [&](const FieldInfo& f) { return f.key == key; });
      if (it == fields.end()) throw InputError(path + ": unknown configuration key '" + key + "'");
      const bool ok = it->type == "string"  ? value.is_string()
                      : it->type == "array" ? value.is_array()
                                            : (value.is_number() || value.is_boolean());
      if (!ok)
        throw InputError(path + ": config." + key + " is not " +
                         (it->type == "array"    ? "an array"
                          : it->type == "string" ? "a string"
                                                 : "a number"));
      if (it->type == "string" || it->type == "array")
        os << value.dump();  // a JSON string or array of numbers is also a TOML value
      else if (it->type == "boolean")
        os << (value.get<double>() != 0 ? "true" : "false");
      else if (it->type == "integer")
        os << static_cast<long long>(value.get<double>());
      else
        os << std::scientific << value.get<double>();
      apply_override(made, key + "=" + os.str());
    }
    g.config = made;
    const auto diff = differing_keys(made, current, kShapeKeys);
    if (!diff.empty()) {
      std::string msg = path + ": goal was made with a different configuration: ";
      for (size_t i = 0; i < diff.size(); ++i) msg += (i ? ", " : "") + diff[i];
      msg += " (goal vs current)";
      throw InputError(msg);
    }
    if (static_cast<int>(g.curvature.size()) != current.task.tracked_points - 2)
      throw InputError(path + ": goal has " + std::to_string(g.curvature.size()) +
                       " curvature values, task.tracked_points = " + std::to_string(current.task.tracked_points) +
                       " needs " + std::to_string(current.task.tracked_points - 2));
    return g;
  } catch (const json::exception& e) {
    throw InputError(path + ": malformed goal file (" + std::string(e.what()) + ")");
  } catch (const ConfigError& e) {
    throw InputError(path + ": " + e.what());
  }
}

}  // namespace ductile
