#include "core/config.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <toml++/toml.h>

namespace ductile {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// the one table of keys: (key, reference, min, max, unit, doc)
template <class C, class F> void for_each_field(C& c, F&& f) {
  f("wire.length", c.wire.length, 1e-3, 10.0, "m", "distance between the grips when straight");
  f("wire.radius", c.wire.radius, 1e-5, 0.05, "m", "radius of the circular cross-section");
  f("wire.segments_per_metre", c.wire.segments_per_metre, 10.0, 1e5, "1/m",
    "rigid segments per metre of wire");
  f("material.youngs_modulus", c.material.youngs_modulus, 1e5, 1e13, "Pa", "Young's modulus E");
  f("material.yield_stress", c.material.yield_stress, 1e3, 1e11, "Pa", "yield stress sigma_y");
  f("material.hardening_modulus", c.material.hardening_modulus, 0.0, 1e13, "Pa",
    "linear plastic hardening modulus H (0: perfect plasticity)");
  f("material.density", c.material.density, 1.0, 1e5, "kg/m^3", "density");
  f("material.damping", c.material.damping, 0.0, 1.0, "s",
    "Kelvin-Voigt retardation time of the bending joints");
  f("grip.stiffness", c.grip.stiffness, 0.0, 1e6, "N m/rad", "rotational stiffness of each grip");
  f("grip.damping", c.grip.damping, 0.0, 1e3, "N m s/rad", "rotational damping of each grip");
  f("gripper.max_force", c.gripper.max_force, 1e-6, 1e4, "N", "motor force limit");
  f("gripper.max_speed", c.gripper.max_speed, 1e-6, 10.0, "m/s", "target speed at |action| = 1");
  f("gripper.mass", c.gripper.mass, 1e-6, 1e3, "kg", "moving mass of the gripper");
  f("gripper.travel_min", c.gripper.travel_min, 0.0, 10.0, "m",
    "nearest allowed distance between the grips");
  f("gripper.travel_max", c.gripper.travel_max, 0.0, 10.0, "m",
    "farthest allowed distance between the grips");
  f("sim.dt", c.sim.dt, 1e-5, 1.0, "s", "simulation step");
  f("sim.substeps", c.sim.substeps, 1, 1000, "-", "implicit solves per simulation step");
  f("sim.action_repeat", c.sim.action_repeat, 1, 1000, "-", "simulation steps per control step");
  f("sim.gravity", c.sim.gravity, 0.0, 1000.0, "m/s^2", "gravity along -y");
  f("sim.inertia_scale", c.sim.inertia_scale, 1e-3, 1e9, "-",
    "multiplies the inertia of the wire, not its weight");
  f("sim.max_iterations", c.sim.max_iterations, 1, 10000, "-", "Newton iterations per substep");
  f("sim.tolerance", c.sim.tolerance, 1e-14, 1.0, "N", "force residual of a converged substep");
  f("task.tracked_points", c.task.tracked_points, 3, 10000, "-", "points tracked along the wire");
  f("task.curvature_scale", c.task.curvature_scale, 1e-9, 1e3, "m",
    "curvature is observed as kappa * curvature_scale");
  f("task.signed_curvature", c.task.signed_curvature, 0, 1, "-",
    "observe the signed planar curvature");
  f("task.threshold", c.task.threshold, 0.0, 1e6, "-", "goal distance threshold of eq. (5)");
  f("task.reward_max", c.task.reward_max, -1e6, 1e6, "-", "r_max of eq. (5)");
  f("task.reward_clip", c.task.reward_clip, 0.0, 1e6, "-", "rewards are clipped to +/- this");
  f("task.episode_steps", c.task.episode_steps, 1, 100000000, "-", "control steps per episode");
  f("task.torque_scale", c.task.torque_scale, 1e-12, 1e6, "N m",
    "gripper torque is observed as tau / torque_scale");
}

const char* type_name(const double&) { return "float"; }
const char* type_name(const int&) { return "integer"; }
const char* type_name(const bool&) { return "boolean"; }

// shortest text that reads back to the same double
std::string fmt(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string range_text(double lo, double hi) { return "[" + fmt(lo) + ", " + fmt(hi) + "]"; }

// assigns a TOML node to a field, checking type and range
void assign(double& ref, const toml::node& n, const std::string& key, double lo, double hi) {
  double v;
  if (auto f = n.as_floating_point())
    v = f->get();
  else if (auto i = n.as_integer())
    v = static_cast<double>(i->get());
  else
    throw ConfigError(key + ": expected a number");
  if (!std::isfinite(v)) throw ConfigError(key + ": value must be finite");
  if (v < lo || v > hi)
    throw ConfigError(key + ": " + fmt(v) + " is out of range " + range_text(lo, hi));
  ref = v;
}
void assign(int& ref, const toml::node& n, const std::string& key, double lo, double hi) {
  auto i = n.as_integer();
  if (!i) throw ConfigError(key + ": expected an integer");
  const auto v = i->get();
  if (v < lo || v > hi)
    throw ConfigError(key + ": " + std::to_string(v) + " is out of range " + range_text(lo, hi));
  ref = static_cast<int>(v);
}
void assign(bool& ref, const toml::node& n, const std::string& key, double, double) {
  auto b = n.as_boolean();
  if (!b) throw ConfigError(key + ": expected true or false");
  ref = b->get();
}

// sets one key from a node; throws for unknown keys
void set_key(Config& cfg, const std::string& key, const toml::node& node) {
  bool found = false;
  for_each_field(cfg, [&](const char* k, auto& ref, double lo, double hi, const char*, const char*) {
    if (key == k) {
      assign(ref, node, key, lo, hi);
      found = true;
    }
  });
  if (!found) throw ConfigError("unknown configuration key '" + key + "'");
}

void apply_table(Config& cfg, const toml::table& root) {
  for (auto&& [section, node] : root) {
    const std::string sec(section.str());
    auto tbl = node.as_table();
    if (!tbl) throw ConfigError("'" + sec + "' must be a [section] table");
    for (auto&& [name, value] : *tbl) set_key(cfg, sec + "." + std::string(name.str()), value);
  }
}

} // namespace

const std::vector<FieldInfo>& config_fields() {
  static const std::vector<FieldInfo> fields = [] {
    std::vector<FieldInfo> out;
    Config c;
    for_each_field(c, [&](const char* k, auto& ref, double lo, double hi, const char* unit,
                          const char* doc) { out.push_back({k, type_name(ref), unit, lo, hi, doc}); });
    return out;
  }();
  return fields;
}

void apply_toml(Config& cfg, const std::string& text, const std::string& source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ":" << e.source().begin.line << ": " << e.description();
    throw ConfigError(s.str());
  }
  apply_table(cfg, root);
}

void load_config_file(Config& cfg, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError("cannot read configuration file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  apply_toml(cfg, ss.str(), path);
}

void apply_override(Config& cfg, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError("--set expects key=value, got '" + assignment + "'");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  toml::table t;
  try {
    t = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    throw ConfigError(key + ": cannot parse value '" + value + "'");
  }
  set_key(cfg, key, *t.get("v"));
}

void validate(const Config& c) {
  // per-key ranges are checked on assignment; re-check here for programmatic configs
  for_each_field(const_cast<Config&>(c),
                 [&](const char* k, auto& ref, double lo, double hi, const char*, const char*) {
                   const double v = static_cast<double>(ref);
                   if (!std::isfinite(v)) throw ConfigError(std::string(k) + ": value must be finite");
                   if (v < lo || v > hi)
                     throw ConfigError(std::string(k) + ": " + fmt(v) + " is out of range " +
                                       range_text(lo, hi));
                 });
  const double n = c.wire.length * c.wire.segments_per_metre;
  if (std::lround(n) < 2 || std::lround(n) > 100000)
    throw ConfigError("wire.segments_per_metre: wire.length * segments_per_metre = " + fmt(n) +
                      " segments, allowed [2, 100000]");
  if (c.wire.radius * 4 > c.wire.length)
    throw ConfigError("wire.radius: " + fmt(c.wire.radius) + " m is too thick for a wire of " +
                      fmt(c.wire.length) + " m (at most length / 4)");
  if (c.gripper.travel_min >= c.gripper.travel_max)
    throw ConfigError("gripper.travel_min: " + fmt(c.gripper.travel_min) +
                      " must be below gripper.travel_max = " + fmt(c.gripper.travel_max));
  if (c.gripper.travel_max < c.wire.length || c.gripper.travel_min > c.wire.length)
    throw ConfigError("gripper.travel_min/travel_max: [" + fmt(c.gripper.travel_min) + ", " +
                      fmt(c.gripper.travel_max) + "] must contain wire.length = " +
                      fmt(c.wire.length));
}

std::string to_toml(const Config& cfg) {
  std::ostringstream out;
  std::string section;
  for_each_field(const_cast<Config&>(cfg), [&](const char* k, auto& ref, double, double,
                                               const char* unit, const char* doc) {
    const std::string key(k);
    const auto dot = key.find('.');
    const std::string sec = key.substr(0, dot);
    if (sec != section) {
      out << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    out << key.substr(dot + 1) << " = ";
    using T = std::decay_t<decltype(ref)>;
    if constexpr (std::is_same_v<T, bool>)
      out << (ref ? "true" : "false");
    else if constexpr (std::is_same_v<T, int>)
      out << ref;
    else {
      std::string s = fmt(ref);
      if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
      out << s;
    }
    out << "  # " << unit << ", " << doc << "\n";
  });
  return out.str();
}

double get_value(const Config& cfg, const std::string& key) {
  double v = 0;
  bool found = false;
  for_each_field(const_cast<Config&>(cfg),
                 [&](const char* k, auto& ref, double, double, const char*, const char*) {
                   if (key == k) {
                     v = static_cast<double>(ref);
                     found = true;
                   }
                 });
  if (!found) throw ConfigError("unknown configuration key '" + key + "'");
  return v;
}

std::vector<std::string> differing_keys(const Config& a, const Config& b,
                                        const std::vector<std::string>& prefixes) {
  std::vector<std::string> out;
  for (const auto& f : config_fields()) {
    bool match = prefixes.empty();
    for (const auto& p : prefixes) match = match || f.key.rfind(p, 0) == 0;
    if (!match) continue;
    const double va = get_value(a, f.key), vb = get_value(b, f.key);
    if (va != vb) out.push_back(f.key + " (" + fmt(va) + " vs " + fmt(vb) + ")");
  }
  return out;
}

Config resolve_config(const std::string& file, const std::vector<std::string>& overrides) {
  Config cfg;
  if (!file.empty()) load_config_file(cfg, file);
  for (const auto& o : overrides) apply_override(cfg, o);
  validate(cfg);
  return cfg;
}

} // namespace ductile
