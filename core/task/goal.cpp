#include "core/task/goal.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/task/env.hpp"
#include "core/util/io.hpp"
#include "core/util/json_brief.hpp"
#include "core/model/material.hpp"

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
  if (s.duration <= 0 || s.duration > kMaxSineDuration)
    throw InputError("--sine: duration " + num(s.duration) + " s is out of range (0, " + num(kMaxSineDuration) + "]");
  return s;
}

int sine_steps(const Config& cfg, const SineSpec& s) {
  const double tc = cfg.sim.dt * cfg.sim.action_repeat;
  return static_cast<int>(std::clamp(std::round(s.duration / tc), 1.0, 1e9));
}

double sine_action(const Config& cfg, const SineSpec& s, int k, double x, double start) {
  if (k >= sine_steps(cfg, s)) return 0.0;
  const double tc = cfg.sim.dt * cfg.sim.action_repeat;
  const double t1 = (k + 1) * tc;
  const double target = (start < 0 ? cfg.wire.length : start) - s.amplitude * std::sin(2.0 * kPi * t1 / s.period);
  return std::clamp((target - x) / (cfg.gripper.max_speed * tc), -1.0, 1.0);
}

Goal make_sine_goal(const Config& cfg, const SineSpec& s, WireState* final_state) {
  if (sine_steps(cfg, s) > kMaxSineSteps)
    throw InputError("--sine: duration " + num(s.duration) + " s is " + std::to_string(sine_steps(cfg, s)) +
                     " control steps of sim.dt * sim.action_repeat, at most " + std::to_string(kMaxSineSteps));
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

Goal make_instance_goal(const Config& cfg, const SineSpec& s, const Instance& instance,
                        std::vector<double>* start_curvature) {
  if (sine_steps(cfg, s) > kMaxSineSteps)
    throw InputError("--sine: duration " + num(s.duration) + " s is " + std::to_string(sine_steps(cfg, s)) +
                     " control steps, at most " + std::to_string(kMaxSineSteps));
  WireEnv env(scripted_task(cfg), {});
  env.reset_instance(instance, {}, false);
  if (start_curvature) *start_curvature = observed_curvature(env.model(), env.state());
  Goal g;
  g.sine = s;
  g.config = cfg;
  g.on_instance = true;
  g.instance = instance;
  Eigen::VectorXd a(1);
  const int n = env.model().n;
  const double start = env.state().x[2 * n];
  for (int k = 0; k < sine_steps(cfg, s); ++k) {
    a[0] = sine_action(cfg, s, k, env.state().x[2 * n], start);
    g.actions.push_back(a[0]);
    if (env.step(a).info.blowup)
      throw std::runtime_error(std::string("the simulation blew up while making the goal: ") +
                               blowup_name(env.state().blowup));
  }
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
    if (!a[i].is_array() || a[i].size() != 2 || !a[i][0].is_number() || !a[i][1].is_number() ||
        !std::isfinite(a[i][0].get<double>()) || !std::isfinite(a[i][1].get<double>()))
      throw InputError(what + "[" + std::to_string(i) + "] must be [x, y] of finite numbers");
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
                                             "task.signed_curvature",
                                             "scene."};

}  // namespace

void save_goal(const Goal& g, const std::string& path) {
  json j;
  j["format"] = "ductile-goal";
  j["version"] = g.on_instance ? 3 : 2;
  if (g.on_instance) {
    const Instance& i = g.instance;
    j["instance"] = {{"bent_depth", i.bent_depth},       {"yield_scale", i.yield_scale},
                     {"modulus_scale", i.modulus_scale}, {"grip_scale", i.grip_scale},
                     {"actuator_gain", i.actuator_gain}, {"action_noise", i.action_noise},
                     {"tracker_noise", i.tracker_noise}, {"noise_seed", i.noise_seed}};
  }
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

Goal load_goal(const std::string& path, const Config& current, bool adopt_scene) {
  return parse_goal(read_text_file(path), printable(path, 200), current, adopt_scene);
}

namespace {

// a goal file's value as a finite number, else InputError naming the field
double finite_number(const json& v, const std::string& name, const std::string& field) {
  if (!v.is_number() || !std::isfinite(v.get<double>()))
    throw InputError(name + ": \"" + field + "\" is " + json_brief(v) + ", expected a finite number");
  return v.get<double>();
}

const json& member(const json& j, const std::string& name, const char* field, bool (json::*is)() const noexcept,
                   const char* expected) {
  const auto it = j.find(field);
  if (it == j.end()) throw InputError(name + ": no \"" + field + "\" (" + expected + ")");
  if (!((*it).*is)()) throw InputError(name + ": \"" + field + "\" is not " + expected);
  return *it;
}

// keys that goal files of versions 1 and 2 may lack (they keep their defaults)
const std::vector<std::string> kKeysSinceVersion3 = {"task.observation", "task.action_noise", "task.tracker_noise",
                                                     "goals.on_instance", "domain.actuator_gain_scale"};

// keys that goal files of any version may lack, with the value that replays such a file as it
// was made. Self-contact: before it existed, a wire that touched itself ended as a blow-up, so no
// recorded goal touched itself, and the term is zero along all of them
const std::vector<std::pair<std::string, std::string>> kLaterKeys = {
    {"scene.self_contact", "true"},
    {"scene.self_friction", "0.3"},
    {"wire.coil_radius", "0"},  // the wire's history before the grips: none before these keys
    {"wire.rest_curvature", "[]"},
    {"wire.imperfection", "0"},
    {"material.strain_limit", "0.3"},  // a flag only
    {"material.cyclic_saturation", "0"},  // Masing's law before cyclic hardening
    {"material.cyclic_rate", "5"},
    {"material.axial_coupling", "false"},  // bending alone before axial coupling
    {"task.precision", "0"},  // eq. (5) before the precision term (a reward term: no goal depends on it)
    {"task.history", "0"},    // the present observation only (what the policy sees: no goal depends on it)
};

// the configuration a goal records, every key of `ductile config`, each of its type and range;
// version 1 files predate the scene's keys, which then keep their defaults (no obstacles)
Config goal_config(const json& j, const std::string& name, int version) {
  Config made;
  std::vector<std::string> missing;
  for (const FieldInfo& f : config_fields()) {
    const auto it = j.find(f.key);
    if (it == j.end()) {
      // a key added after goal files of every version existed
      const auto later = std::find_if(kLaterKeys.begin(), kLaterKeys.end(),
                                      [&](const auto& k) { return k.first == f.key; });
      if (later != kLaterKeys.end()) {
        apply_override(made, f.key + "=" + later->second);
        continue;
      }
      if (version == 1 && f.key.rfind("scene.", 0) == 0) continue;
      if (version < 3 && std::find(kKeysSinceVersion3.begin(), kKeysSinceVersion3.end(), f.key) !=
                             kKeysSinceVersion3.end())
        continue;
      missing.push_back(f.key);
      continue;
    }
    const json& value = *it;
    const std::string where = name + ": config." + f.key;
    std::ostringstream os;
    os.precision(17);
    if (f.type == "string" || f.type == "array") {
      if (f.type == "string" ? !value.is_string() : !value.is_array())
        throw InputError(where + " is not " + (f.type == "string" ? "a string" : "an array"));
      if (value.is_array())
        for (const json& x : value)
          if (!x.is_number()) throw InputError(where + " holds " + json_brief(x) + ", expected numbers");
      os << value.dump();  // a JSON string or array of numbers is also a TOML value
    } else if (f.type == "boolean") {
      if (!value.is_boolean() && !(value.is_number() && (value.get<double>() == 0 || value.get<double>() == 1)))
        throw InputError(where + " is " + json_brief(value) + ", expected true, false, 0 or 1");
      os << (value.get<double>() != 0 ? "true" : "false");
    } else {
      const double v = finite_number(value, name, "config." + f.key);
      if (f.type == "integer") {
        if (v != std::floor(v) || std::abs(v) > 9007199254740992.0)
          throw InputError(where + " is " + num(v) + ", expected an integer");
        os << static_cast<long long>(v);
      } else {
        os << std::scientific << v;
      }
    }
    apply_override(made, f.key + "=" + os.str());
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 5; ++i) list += (i ? ", " : "") + missing[i];
    throw InputError(name + ": \"config\" lacks " + std::to_string(missing.size()) + " of the " +
                     std::to_string(config_fields().size()) + " configuration keys (" + list +
                     (missing.size() > 5 ? ", ..." : "") + ")");
  }
  for (const auto& item : j.items()) {
    const std::string& key = item.key();
    const auto& fields = config_fields();
    if (std::none_of(fields.begin(), fields.end(), [&](const FieldInfo& f) { return f.key == key; }))
      throw InputError(name + ": unknown configuration key '" + printable(key, 60) + "'");
  }
  validate(made);
  return made;
}

const std::string kGoalFields[] = {"format", "version", "curvature", "tracked_points", "wire",
                                   "sine",   "actions", "config",    "instance"};

// the "instance" object of a version 3 file, every field checked
Instance instance_from(const json& o, const std::string& name) {
  if (!o.is_object()) throw InputError(name + ": \"instance\" is not an object");
  struct Field {
    const char* key;
    double Instance::*ref;
    double lo, hi;
  };
  const Field fields[] = {{"bent_depth", &Instance::bent_depth, 0.0, 1.0},
                          {"yield_scale", &Instance::yield_scale, 0.1, 10.0},
                          {"modulus_scale", &Instance::modulus_scale, 0.1, 10.0},
                          {"grip_scale", &Instance::grip_scale, 0.0, 100.0},
                          {"actuator_gain", &Instance::actuator_gain, 0.1, 10.0},
                          {"action_noise", &Instance::action_noise, 0.0, 10.0},
                          {"tracker_noise", &Instance::tracker_noise, 0.0, 0.01}};
  Instance in;
  for (const auto& item : o.items()) {
    const bool known = item.key() == "noise_seed" || std::any_of(std::begin(fields), std::end(fields), [&](const Field& f) {
                         return item.key() == f.key;
                       });
    if (!known) throw InputError(name + ": unknown field \"instance." + printable(item.key(), 60) + "\"");
  }
  for (const Field& f : fields) {
    if (!o.contains(f.key)) throw InputError(name + ": \"instance\" lacks \"" + f.key + "\"");
    const double v = finite_number(o[f.key], name, std::string("instance.") + f.key);
    if (v < f.lo || v > f.hi)
      throw InputError(name + ": instance." + f.key + " = " + num(v) + " is out of range [" + num(f.lo) + ", " +
                       num(f.hi) + "]");
    in.*f.ref = v;
  }
  if (!o.contains("noise_seed")) throw InputError(name + ": \"instance\" lacks \"noise_seed\"");
  const json& seed = o["noise_seed"];
  if (!seed.is_number_unsigned() || seed.get<uint64_t>() >= kMaxNoiseSeed)
    throw InputError(name + ": instance.noise_seed is " + json_brief(seed) + ", expected an integer in [0, 2^53)");
  in.noise_seed = seed.get<uint64_t>();
  return in;
}

std::string count_text(size_t n, const char* what) { return std::to_string(n) + " " + what; }

}  // namespace

namespace {
Goal parse_goal_impl(const std::string& text, const std::string& name, const Config* current, bool adopt_scene);
}

Goal parse_goal(const std::string& text, const std::string& name, const Config& current, bool adopt_scene) {
  return parse_goal_impl(text, name, &current, adopt_scene);
}

Goal load_goal_as_made(const std::string& path) {
  return parse_goal_impl(read_text_file(path), printable(path, 200), nullptr, false);
}

namespace {
Goal parse_goal_impl(const std::string& text, const std::string& name, const Config* current, bool adopt_scene) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw InputError(name + ": not valid JSON (" + printable(e.what(), 120) + ")");
  }
  try {
    if (!j.is_object() || !j.contains("format") || j["format"] != "ductile-goal")
      throw InputError(name + ": not a ductile goal file (missing \"format\": \"ductile-goal\")");
    for (const auto& item : j.items())
      if (std::find(std::begin(kGoalFields), std::end(kGoalFields), item.key()) == std::end(kGoalFields))
        throw InputError(name + ": unknown field \"" + printable(item.key(), 60) + "\"");
    const json& version = member(j, name, "version", &json::is_number_integer, "the integer 1, 2 or 3");
    if (version.get<int64_t>() < 1 || version.get<int64_t>() > 3)
      throw InputError(name + ": unsupported goal file version " + json_brief(version) +
                       " (this ductile reads 1, 2 and 3)");
    Goal g;
    if (version.get<int64_t>() == 3) {
      g.instance = instance_from(member(j, name, "instance", &json::is_object, "the episode instance"), name);
      g.on_instance = true;
    } else if (j.contains("instance")) {
      throw InputError(name + ": \"instance\" needs version 3");
    }
    g.config = goal_config(member(j, name, "config", &json::is_object, "the configuration it was made with"), name,
                           static_cast<int>(version.get<int64_t>()));
    const Config& made = g.config;
    const int m = made.task.tracked_points;
    for (const json& v : member(j, name, "curvature", &json::is_array, "an array of numbers"))
      g.curvature.push_back(finite_number(v, name, "curvature"));
    if (static_cast<int>(g.curvature.size()) != m - 2)
      throw InputError(name + ": \"curvature\" holds " + count_text(g.curvature.size(), "values") +
                       ", its task.tracked_points = " + std::to_string(m) + " needs " + std::to_string(m - 2));
    g.points = points_from(member(j, name, "tracked_points", &json::is_array, "an array of [x, y]"),
                           name + ": tracked_points");
    if (g.points.rows() != m)
      throw InputError(name + ": \"tracked_points\" holds " + count_text(g.points.rows(), "points") +
                       ", its task.tracked_points = " + std::to_string(m));
    g.wire = points_from(member(j, name, "wire", &json::is_array, "an array of [x, y]"), name + ": wire");
    if (g.wire.rows() != segment_count(made) + 1)
      throw InputError(name + ": \"wire\" holds " + count_text(g.wire.rows(), "nodes") + ", its wire has " +
                       std::to_string(segment_count(made) + 1));
    const json& s = member(j, name, "sine", &json::is_object, "{amplitude, period, duration}");
    for (const char* k : {"amplitude", "period", "duration"})
      if (!s.contains(k)) throw InputError(name + ": \"sine\" lacks \"" + k + "\"");
    if (s.size() != 3) throw InputError(name + ": \"sine\" holds fields other than amplitude, period, duration");
    try {
      g.sine = parse_sine(num(finite_number(s["amplitude"], name, "sine.amplitude")) + "," +
                          num(finite_number(s["period"], name, "sine.period")) + "," +
                          num(finite_number(s["duration"], name, "sine.duration")));
    } catch (const InputError& e) {
      throw InputError(name + ": \"sine\": " + std::string(e.what()).substr(std::string("--sine: ").size()));
    }
    for (const json& v : member(j, name, "actions", &json::is_array, "an array of numbers")) {
      g.actions.push_back(finite_number(v, name, "actions"));
      if (std::abs(g.actions.back()) > 1)
        throw InputError(name + ": action " + num(g.actions.back()) + " is outside [-1, 1]");
    }
    if (static_cast<int>(g.actions.size()) != sine_steps(made, g.sine))
      throw InputError(name + ": \"actions\" holds " + count_text(g.actions.size(), "actions") + ", its sine runs " +
                       std::to_string(sine_steps(made, g.sine)) + " control steps");
    if (!current) return g;
    Config compare = *current;
    if (adopt_scene) compare.scene = made.scene;
    const auto diff = differing_keys(made, compare, kShapeKeys);
    if (!diff.empty()) {
      std::string msg = name + ": goal was made with a different configuration: ";
      for (size_t i = 0; i < diff.size(); ++i) msg += (i ? ", " : "") + diff[i];
      msg += " (goal vs current)";
      throw InputError(msg);
    }
    return g;
  } catch (const json::exception& e) {
    throw InputError(name + ": malformed goal file (" + printable(e.what(), 120) + ")");
  } catch (const ConfigError& e) {
    throw InputError(name + ": " + e.what());
  }
}

}  // namespace

}  // namespace ductile
