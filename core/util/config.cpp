#include "core/util/config.hpp"

#include "core/model/contact.hpp"
#include "core/util/io.hpp"
#include "core/model/material.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdio>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <toml++/toml.h>
#include <variant>

namespace ductile {
namespace {

const char* type_name(const double&) { return "float"; }
const char* type_name(const int&) { return "integer"; }
const char* type_name(const bool&) { return "boolean"; }

std::string range_text(double lo, double hi) { return "[" + format_number(lo) + ", " + format_number(hi) + "]"; }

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
  if (v < lo || v > hi) throw ConfigError(key + ": " + format_number(v) + " is out of range " + range_text(lo, hi));
  ref = v;
}
void assign(int& ref, const toml::node& n, const std::string& key, double lo, double hi) {
  auto i = n.as_integer();
  if (!i) throw ConfigError(key + ": expected an integer");
  const auto v = i->get();
  if (v < lo || v > hi) throw ConfigError(key + ": " + std::to_string(v) + " is out of range " + range_text(lo, hi));
  ref = static_cast<int>(v);
}
void assign(std::vector<double>& ref, const toml::node& n, const std::string& key, double lo, double hi, int min_size,
            int max_size) {
  auto arr = n.as_array();
  if (!arr) throw ConfigError(key + ": expected an array of numbers, e.g. [1.0, 2.0]");
  std::vector<double> out;
  for (const auto& el : *arr) {
    double v;
    assign(v, el, key, lo, hi);
    out.push_back(v);
  }
  if (static_cast<int>(out.size()) < min_size || static_cast<int>(out.size()) > max_size)
    throw ConfigError(key + ": " + std::to_string(out.size()) + " values, allowed " + std::to_string(min_size) +
                      " to " + std::to_string(max_size));
  ref = std::move(out);
}
void assign(bool& ref, const toml::node& n, const std::string& key, double, double) {
  auto b = n.as_boolean();
  if (!b) throw ConfigError(key + ": expected true or false");
  ref = b->get();
}

}  // namespace

// [SECTION] Settings

std::string format_number(double v) { return num(v); }

template <class T>
void Settings::add_entry(const char* key, T& ref, double lo, double hi, const char* unit, const char* doc) {
  entries_.push_back({{key, type_name(ref), unit, lo, hi, doc}, &ref});
}
void Settings::add(const char* k, double& r, double lo, double hi, const char* u, const char* d) {
  add_entry(k, r, lo, hi, u, d);
}
void Settings::add(const char* k, int& r, double lo, double hi, const char* u, const char* d) {
  add_entry(k, r, lo, hi, u, d);
}
void Settings::add(const char* k, bool& r, double lo, double hi, const char* u, const char* d) {
  add_entry(k, r, lo, hi, u, d);
}
void Settings::add(const char* k, std::string& r, std::vector<std::string> allowed, const char* d) {
  entries_.push_back({{k, "string", "-", 0, 0, d}, &r, std::move(allowed)});
}
void Settings::add(const char* k, std::vector<double>& r, double lo, double hi, int min_size, int max_size,
                   const char* u, const char* d) {
  entries_.push_back({{k, "array", u, lo, hi, d}, &r, {}, min_size, max_size});
}

const Settings::Entry& Settings::find(const std::string& key) const {
  for (const auto& e : entries_)
    if (e.info.key == key) return e;
  throw ConfigError("unknown configuration key '" + key + "'");
}

void Settings::set(const std::string& key, const void* toml_node) {
  const toml::node& node = *static_cast<const toml::node*>(toml_node);
  const Entry& e = find(key);
  if (auto* str = std::get_if<std::string*>(&e.ref)) {
    auto v = node.as_string();
    if (!v) throw ConfigError(key + ": expected a string");
    const std::string val = v->get();
    if (!e.allowed.empty() && std::find(e.allowed.begin(), e.allowed.end(), val) == e.allowed.end()) {
      std::string list;
      for (const auto& a : e.allowed) list += (list.empty() ? "" : ", ") + a;
      throw ConfigError(key + ": '" + val + "' is not one of " + list);
    }
    **str = val;
    return;
  }
  std::visit(
      [&](auto* ref) {
        using T = std::decay_t<decltype(*ref)>;
        if constexpr (std::is_same_v<T, std::vector<double>>)
          assign(*ref, node, key, e.info.min, e.info.max, e.min_size, e.max_size);
        else if constexpr (!std::is_same_v<T, std::string>)
          assign(*ref, node, key, e.info.min, e.info.max);
      },
      e.ref);
}

// a TOML document, or ConfigError naming the source and line
static toml::table parse_toml(const std::string& text, const std::string& source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << source << ":" << e.source().begin.line << ": " << e.description();
    throw ConfigError(s.str());
  }
}

void Settings::apply_toml(const std::string& text, const std::string& source) {
  const toml::table root = parse_toml(text, source);
  for (auto&& [section, node] : root) {
    const std::string sec(section.str());
    auto tbl = node.as_table();
    if (!tbl) throw ConfigError("'" + sec + "' must be a [section] table");
    for (auto&& [name, value] : *tbl) set(sec + "." + std::string(name.str()), &value);
  }
}

void Settings::load_file(const std::string& path) {
  std::string text;
  try {
    text = read_text_file(path);
  } catch (const InputError& e) {
    throw ConfigError(std::string("configuration file ") + e.what());
  }
  apply_toml(text, printable(path, 200));
}

void Settings::apply_override(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw ConfigError("--set expects key=value, got '" + assignment + "'");
  const std::string key = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  const Entry& e = find(key);  // unknown keys first
  // a string key takes a bare word (task.action=linear_angular) as well as a quoted TOML string
  const bool word = !value.empty() && std::all_of(value.begin(), value.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.';
  });
  if (std::holds_alternative<std::string*>(e.ref) && word) {
    toml::table t;
    t.insert("v", value);
    set(key, t.get("v"));
    return;
  }
  toml::table t;
  try {
    t = toml::parse("v = " + value);
    // exactly one value: trailing text that TOML reads as more keys or tables is refused
    if (t.size() != 1 || !t.contains("v")) throw toml::parse_error("trailing text", toml::source_region{});
  } catch (const toml::parse_error&) {
    throw ConfigError(
        key + ": cannot parse value '" + value + "'" +
        (std::holds_alternative<std::string*>(e.ref) ? " (a string: a word or a quoted TOML string)" : ""));
  }
  set(key, t.get("v"));
}

void Settings::check_ranges() const {
  for (const auto& e : entries_) {
    if (std::holds_alternative<std::string*>(e.ref)) continue;
    if (auto* arr = std::get_if<std::vector<double>*>(&e.ref)) {
      const int n = static_cast<int>((*arr)->size());
      if (n < e.min_size || n > e.max_size)
        throw ConfigError(e.info.key + ": " + std::to_string(n) + " values, allowed " + std::to_string(e.min_size) +
                          " to " + std::to_string(e.max_size));
      for (double v : **arr)
        if (!std::isfinite(v) || v < e.info.min || v > e.info.max)
          throw ConfigError(e.info.key + ": " + format_number(v) + " is out of range " +
                            range_text(e.info.min, e.info.max));
      continue;
    }
    const double v = value(e.info.key);
    if (!std::isfinite(v)) throw ConfigError(e.info.key + ": value must be finite");
    if (v < e.info.min || v > e.info.max)
      throw ConfigError(e.info.key + ": " + format_number(v) + " is out of range " +
                        range_text(e.info.min, e.info.max));
  }
}

double Settings::value(const std::string& key) const {
  return std::visit(
      [&](auto* ref) -> double {
        using T = std::decay_t<decltype(*ref)>;
        if constexpr (std::is_same_v<T, std::string>)
          throw ConfigError(key + " is a string, not a number");
        else if constexpr (std::is_same_v<T, std::vector<double>>)
          throw ConfigError(key + " is an array, not a number");
        else
          return static_cast<double>(*ref);
      },
      find(key).ref);
}

std::vector<FieldInfo> Settings::fields() const {
  std::vector<FieldInfo> out;
  for (const auto& e : entries_) out.push_back(e.info);
  return out;
}

std::string Settings::text(const std::string& key) const {
  std::ostringstream out;
  std::visit(
      [&](auto* ref) {
        using T = std::decay_t<decltype(*ref)>;
        auto number = [](double v) {
          std::string s = format_number(v);
          if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
          return s;
        };
        if constexpr (std::is_same_v<T, std::string>) {
          // a basic string, which reads the same in TOML and JSON
          out << '"';
          for (const unsigned char ch : *ref) {
            if (ch == '"' || ch == '\\')
              out << '\\' << ch;
            else if (ch < 0x20 || ch == 0x7f) {
              char buf[8];
              std::snprintf(buf, sizeof buf, "\\u%04x", ch);
              out << buf;
            } else
              out << ch;
          }
          out << '"';
        } else if constexpr (std::is_same_v<T, bool>)
          out << (*ref ? "true" : "false");
        else if constexpr (std::is_same_v<T, int>)
          out << *ref;
        else if constexpr (std::is_same_v<T, std::vector<double>>) {
          out << "[";
          for (size_t i = 0; i < ref->size(); ++i) out << (i ? ", " : "") << number((*ref)[i]);
          out << "]";
        } else
          out << number(*ref);
      },
      find(key).ref);
  return out.str();
}

std::string Settings::to_toml() const {
  std::ostringstream out;
  std::string section;
  for (const auto& e : entries_) {
    const std::string& key = e.info.key;
    const auto dot = key.find('.');
    const std::string sec = key.substr(0, dot);
    if (sec != section) {
      out << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    out << key.substr(dot + 1) << " = " << text(key) << "  # " << e.info.unit << ", " << e.info.doc << "\n";
  }
  return out.str();
}

// [SECTION] Config

// the one table of keys: (key, reference, min, max, unit, doc)
void bind(Settings& s, Config& c) {
  s.add("wire.length", c.wire.length, 1e-3, 10.0, "m", "distance between the grips when straight");
  s.add("wire.radius", c.wire.radius, 1e-5, 0.05, "m", "radius of the circular cross-section");
  s.add("wire.segments_per_metre", c.wire.segments_per_metre, 10.0, 1e5, "1/m", "rigid segments per metre of wire");
  s.add("wire.coil_radius", c.wire.coil_radius, -100.0, 100.0, "m",
        "radius of the drum the wire was wound on and released from (coil set; > 0 counter-clockwise, 0 none)");
  s.add("wire.rest_curvature", c.wire.rest_curvature, -1e4, 1e4, 0, 1000, "1/m",
        "stress-free rest curvature at evenly spaced points from the fixed grip to the moving one (empty: none)");
  s.add("wire.imperfection", c.wire.imperfection, -1.0, 1.0, "m",
        "stress-free half-sine bow of the wire at the start, its height at mid-span (> 0 up)");
  s.add("material.youngs_modulus", c.material.youngs_modulus, 1e5, 1e13, "Pa", "Young's modulus E");
  s.add("material.yield_stress", c.material.yield_stress, 1e3, 1e11, "Pa",
        "initial yield stress sigma_y, at plastic strain 0 (the 0.2 % proof stress is the curve's value at 0.002: "
        "1.1696 sigma_y by default)");
  s.add("material.hardening", c.material.hardening, {"table", "linear", "perfect"},
        "hardening law: the tensile curve below, linear with hardening_modulus, or perfect plasticity");
  s.add("material.hardening_modulus", c.material.hardening_modulus, 0.0, 1e13, "Pa",
        "H = d sigma / d plastic strain of linear hardening (at most youngs_modulus)");
  s.add("material.curve_plastic_strain", c.material.curve_plastic_strain, 0.0, 10.0, 1, 64, "-",
        "true plastic strain of the tensile curve's points (first 0, increasing)");
  s.add("material.curve_stress_ratio", c.material.curve_stress_ratio, 1.0, 1e3, 1, 64, "-",
        "true stress of the tensile curve's points / yield_stress (first 1, increasing, concave)");
  s.add("material.cyclic_saturation", c.material.cyclic_saturation, 0.0, 10.0, "-",
        "cyclic hardening: relative growth Q of the yield strains at saturation (0: none, Masing's kinematic law)");
  s.add("material.cyclic_rate", c.material.cyclic_rate, 0.0, 1e4, "-",
        "cyclic hardening: rate b per unit of re-traversed plastic strain");
  s.add("material.axial_coupling", c.material.axial_coupling, 0, 1, "-",
        "the fibres strain by the section's axial strain too, in equilibrium with the wire's axial force");
  s.add("material.fibres", c.material.fibres, 4, 400, "-", "strips of fibres across the diameter of the section");
  s.add("material.strain_limit", c.material.strain_limit, 1e-4, 10.0, "-",
        "outer-fibre strain past which a step is flagged (default: the tensile table's last point)");
  s.add("material.density", c.material.density, 1.0, 1e5, "kg/m^3", "density");
  s.add("material.damping", c.material.damping, 0.0, 1.0, "s", "Kelvin-Voigt retardation time of the bending joints");
  s.add("grip.stiffness", c.grip.stiffness, 0.0, 1e6, "N m/rad", "rotational stiffness of each grip");
  s.add("grip.damping", c.grip.damping, 0.0, 1e3, "N m s/rad", "rotational damping of each grip");
  s.add("gripper.max_force", c.gripper.max_force, 1e-6, 1e4, "N", "motor force limit");
  s.add("gripper.max_speed", c.gripper.max_speed, 1e-6, 10.0, "m/s", "target speed at |action| = 1");
  s.add("gripper.mass", c.gripper.mass, 1e-6, 1e3, "kg", "moving mass of the gripper");
  s.add("gripper.travel_min", c.gripper.travel_min, 0.2, 1.0, "L",
        "nearest allowed distance between the grips, in wire lengths");
  s.add("gripper.travel_max", c.gripper.travel_max, 1.0, 2.0, "L",
        "farthest allowed distance between the grips, in wire lengths");
  s.add("gripper.max_angular_speed", c.gripper.max_angular_speed, 1e-6, 100.0, "rad/s",
        "target angular speed of the grip at |action| = 1 (angular action modes)");
  s.add("gripper.max_torque", c.gripper.max_torque, 1e-9, 1e3, "N m", "torque limit of the grip's rotation motor");
  s.add("gripper.stiffness_range", c.gripper.stiffness_range, 1e-6, 1e6, 2, 2, "N m/rad",
        "range [min, max] of the commanded grip stiffness (log-uniform in the action)");
  s.add("sim.dt", c.sim.dt, 1e-5, 1.0, "s", "simulation step");
  s.add("sim.substeps", c.sim.substeps, 1, 1000, "-", "implicit solves per simulation step");
  s.add("sim.action_repeat", c.sim.action_repeat, 1, 1000, "-", "simulation steps per control step");
  s.add("sim.gravity", c.sim.gravity, 0.0, 1000.0, "m/s^2", "gravity along -y");
  s.add("sim.inertia_scale", c.sim.inertia_scale, 1e-3, 1e9, "-", "multiplies the inertia of the wire, not its weight");
  s.add("sim.max_iterations", c.sim.max_iterations, 1, 10000, "-", "Newton iterations per substep");
  s.add("sim.tolerance", c.sim.tolerance, 1e-14, 1.0, "N", "force residual of a converged substep");
  s.add("task.tracked_points", c.task.tracked_points, 3, 10000, "-", "points tracked along the wire");
  s.add("task.curvature_scale", c.task.curvature_scale, 1e-9, 1e3, "m",
        "curvature is observed as kappa * curvature_scale");
  s.add("task.signed_curvature", c.task.signed_curvature, 0, 1, "-", "observe the signed planar curvature");
  s.add("task.threshold", c.task.threshold, 0.0, 1e6, "-", "goal distance threshold of eq. (5)");
  s.add("task.reward_max", c.task.reward_max, -1e6, 1e6, "-", "r_max of eq. (5)");
  s.add("task.reward_clip", c.task.reward_clip, 0.0, 1e6, "-", "rewards are clipped to +/- this");
  s.add("task.precision", c.task.precision, 0.0, 1e6, "-",
        "inside the threshold the reward loses precision * L / threshold (0: eq. (5))");
  s.add("task.episode_steps", c.task.episode_steps, 1, 100000000, "-", "control steps per episode");
  s.add("task.torque_scale", c.task.torque_scale, 1e-12, 1e6, "N m",
        "gripper torque is observed as tau / torque_scale");
  s.add("task.mode", c.task.mode, {"paper", "goal_conditioned"},
        "paper: one goal; goal_conditioned: a goal per episode from [goals], observed");
  s.add("task.action", c.task.action, {"linear", "linear_angular", "linear_angular_compliance"},
        "what the policy commands: the grip's speed, also its angular speed, also its stiffness");
  s.add("task.blowup_penalty", c.task.blowup_penalty, 0.0, 1e9, "-",
        "a blow-up terminates the episode with reward -blowup_penalty");
  s.add("task.observation", c.task.observation, {"paper", "planar"},
        "besides the curvature: paper: F (3) and tau (3); planar: F_x, F_y, tau_z and the grip's depth (L)");
  s.add("task.action_noise", c.task.action_noise, 0.0, 10.0, "-",
        "std of the Gaussian noise added to each commanded action before its clip");
  s.add("task.tracker_noise", c.task.tracker_noise, 0.0, 0.01, "m",
        "std of the Gaussian noise on the tracked points' coordinates (observation only)");
  s.add("task.history", c.task.history, 0, 64, "-",
        "earlier control steps whose observation and commanded action are observed too (0: none)");
  s.add("goals.amplitude", c.goals.amplitude, 0.0, 10.0, 2, 2, "m", "range [min, max] of the goal sine's amplitude");
  s.add("goals.period", c.goals.period, 1e-3, 1e4, 2, 2, "s", "range [min, max] of the goal sine's period");
  s.add("goals.duration", c.goals.duration, 0.0, 1e3, 2, 2, "s", "range [min, max] of the goal sine's duration");
  s.add("goals.min_distance", c.goals.min_distance, 0.0, 1e6, "-",
        "goals nearer than this to the straight wire (L) are drawn again");
  s.add("goals.folder", c.goals.folder, {}, "folder of goal files to draw goals from (empty: the sine family)");
  s.add("goals.bent_start", c.goals.bent_start, 0.0, 1.0, "-",
        "probability that an episode starts from a wire bent by a random push");
  s.add("goals.bent_push", c.goals.bent_push, 0.0, 1.0, 2, 2, "L", "range [min, max] of that push's depth");
  s.add("goals.on_instance", c.goals.on_instance, 0, 1, "-",
        "make each goal on its episode's model from its start (every goal reachable)");
  s.add("domain.randomize", c.domain.randomize, 0, 1, "-", "scale material and grip values every episode");
  s.add("domain.yield_stress_scale", c.domain.yield_stress_scale, 0.1, 10.0, 2, 2, "-",
        "range [min, max] of the factor on material.yield_stress");
  s.add("domain.youngs_modulus_scale", c.domain.youngs_modulus_scale, 0.1, 10.0, 2, 2, "-",
        "range [min, max] of the factor on material.youngs_modulus");
  s.add("domain.grip_stiffness_scale", c.domain.grip_stiffness_scale, 0.0, 100.0, 2, 2, "-",
        "range [min, max] of the factor on grip.stiffness");
  s.add("domain.actuator_gain_scale", c.domain.actuator_gain_scale, 0.1, 10.0, 2, 2, "-",
        "range [min, max] of the factor on every commanded speed");
  s.add("scene.pins", c.scene.pins, -100.0, 100.0, 0, 4 * kMaxObstacles, "m, m, m, -",
        "pins: x, y, radius, friction of each (4 values per pin)");
  s.add("scene.boxes", c.scene.boxes, -100.0, 100.0, 0, 6 * kMaxObstacles, "m, m, m, m, rad, -",
        "blocks: centre x, y, half width, half height, rotation, friction of each (6 values per box)");
  s.add("scene.floor", c.scene.floor, 0, 1, "-", "a table below the wire at y = floor_height");
  s.add("scene.floor_height", c.scene.floor_height, -100.0, 100.0, "m", "height of the table");
  s.add("scene.floor_friction", c.scene.floor_friction, 0.0, 10.0, "-", "Coulomb friction coefficient of the table");
  s.add("scene.contact_distance", c.scene.contact_distance, 1e-9, 1e-2, "m",
        "gap below which the contact barrier acts (d-hat)");
  s.add("scene.contact_stiffness", c.scene.contact_stiffness, 1e-3, 1e12, "N/m", "stiffness of the contact barrier");
  s.add("scene.friction_speed", c.scene.friction_speed, 1e-9, 10.0, "m/s",
        "sliding speed below which friction is smoothed (sticking)");
  s.add("scene.self_contact", c.scene.self_contact, 0, 1, "-",
        "the wire touches itself (barrier and friction) instead of crossing itself");
  s.add("scene.self_friction", c.scene.self_friction, 0.0, 10.0, "-",
        "Coulomb friction coefficient of the wire on itself");
}

const std::vector<FieldInfo>& config_fields() {
  static const std::vector<FieldInfo> fields = [] {
    Config c;
    Settings s;
    bind(s, c);
    return s.fields();
  }();
  return fields;
}

void check_toml_sections(const std::string& text, const std::string& source, const std::vector<std::string>& allowed) {
  const toml::table root = parse_toml(text, source);
  for (auto&& [section, node] : root) {
    const std::string sec(section.str());
    if (std::find(allowed.begin(), allowed.end(), sec) == allowed.end()) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "[" : ", [") + a + "]";
      throw ConfigError(source + ": '" + printable(sec, 60) + "' is not allowed here (only " + list + ")");
    }
  }
}

void apply_toml(Config& cfg, const std::string& text, const std::string& source) {
  Settings s;
  bind(s, cfg);
  s.apply_toml(text, source);
}

void load_config_file(Config& cfg, const std::string& path) {
  Settings s;
  bind(s, cfg);
  s.load_file(path);
}

void apply_override(Config& cfg, const std::string& assignment) {
  Settings s;
  bind(s, cfg);
  s.apply_override(assignment);
}

int segment_count(const Config& cfg) {
  return static_cast<int>(std::lround(cfg.wire.length * cfg.wire.segments_per_metre));
}

void validate(const Config& c) {
  Settings s;
  bind(s, const_cast<Config&>(c));
  s.check_ranges();
  const double n = c.wire.length * c.wire.segments_per_metre;
  if (std::lround(n) < 2 || std::lround(n) > 100000)
    throw ConfigError("wire.segments_per_metre: wire.length * segments_per_metre = " + format_number(n) +
                      " segments, allowed [2, 100000]");
  const std::pair<const char*, const std::vector<double>*> ranges[] = {
      {"goals.amplitude", &c.goals.amplitude},
      {"goals.period", &c.goals.period},
      {"goals.duration", &c.goals.duration},
      {"goals.bent_push", &c.goals.bent_push},
      {"gripper.stiffness_range", &c.gripper.stiffness_range},
      {"domain.yield_stress_scale", &c.domain.yield_stress_scale},
      {"domain.youngs_modulus_scale", &c.domain.youngs_modulus_scale},
      {"domain.grip_stiffness_scale", &c.domain.grip_stiffness_scale},
      {"domain.actuator_gain_scale", &c.domain.actuator_gain_scale}};
  for (const auto& [key, r] : ranges)
    if ((*r)[0] > (*r)[1])
      throw ConfigError(std::string(key) + ": the range [" + format_number((*r)[0]) + ", " + format_number((*r)[1]) +
                        "] has its minimum above its maximum");
  if (c.task.action != "linear" && !(c.grip.stiffness > 0))
    throw ConfigError("grip.stiffness: task.action = " + c.task.action +
                      " turns the grip through its spring, which needs a stiffness above 0");
  if (c.task.action != "linear" && c.domain.randomize && !(c.domain.grip_stiffness_scale[0] > 0))
    throw ConfigError("domain.grip_stiffness_scale: task.action = " + c.task.action + " needs factors above 0");
  if (c.wire.radius * 4 > c.wire.length)
    throw ConfigError("wire.radius: " + format_number(c.wire.radius) + " m is too thick for a wire of " +
                      format_number(c.wire.length) + " m (at most length / 4)");
  if (c.wire.coil_radius != 0 && std::abs(c.wire.coil_radius) < 2 * c.wire.radius)
    throw ConfigError("wire.coil_radius: a drum of " + format_number(c.wire.coil_radius) +
                      " m is smaller than the wire's diameter (0 for no coil set)");
  if (c.wire.rest_curvature.size() == 1)
    throw ConfigError("wire.rest_curvature: one value; give at least two (the fixed grip's and the moving one's)");
  if (std::abs(c.wire.imperfection) > 0.1 * c.wire.length)
    throw ConfigError("wire.imperfection: " + format_number(c.wire.imperfection) +
                      " m is above a tenth of the wire's length (a small imperfection)");
  if (c.material.hardening_modulus > c.material.youngs_modulus)
    throw ConfigError("material.hardening_modulus: " + format_number(c.material.hardening_modulus) +
                      " Pa is above material.youngs_modulus = " + format_number(c.material.youngs_modulus) + " Pa");
  if (c.material.fibres % 2 != 0)
    throw ConfigError("material.fibres: " + std::to_string(c.material.fibres) +
                      " must be even (the strips are symmetric about the neutral axis)");
  FibreLaw::from_material(c.material);  // throws for a curve no fibre law can represent
  validate_scene(c);
}

void validate_scene(const Config& c) {
  const SceneDef& sc = c.scene;
  auto item = [](const char* key, size_t i) { return std::string(key) + "[" + std::to_string(i) + "]"; };
  if (sc.pins.size() % 4 != 0)
    throw ConfigError("scene.pins: " + std::to_string(sc.pins.size()) +
                      " values, expected 4 per pin (x, y, radius, friction)");
  if (sc.boxes.size() % 6 != 0)
    throw ConfigError("scene.boxes: " + std::to_string(sc.boxes.size()) +
                      " values, expected 6 per box (x, y, half width, half height, rotation, friction)");
  for (size_t k = 0; k < sc.pins.size() / 4; ++k) {
    const double* p = &sc.pins[4 * k];
    if (!(p[2] >= 1e-5 && p[2] <= 1.0))
      throw ConfigError(item("scene.pins", 4 * k + 2) + ": pin " + std::to_string(k) + " radius " +
                        format_number(p[2]) + " m is out of range [1e-05, 1]");
    if (!(p[3] >= 0 && p[3] <= 10))
      throw ConfigError(item("scene.pins", 4 * k + 3) + ": pin " + std::to_string(k) + " friction " +
                        format_number(p[3]) + " is out of range [0, 10]");
  }
  for (size_t k = 0; k < sc.boxes.size() / 6; ++k) {
    const double* b = &sc.boxes[6 * k];
    for (int a = 2; a < 4; ++a)
      if (!(b[a] >= 1e-5 && b[a] <= 10.0))
        throw ConfigError(item("scene.boxes", 6 * k + a) + ": box " + std::to_string(k) +
                          (a == 2 ? " half width " : " half height ") + format_number(b[a]) +
                          " m is out of range [1e-05, 10]");
    if (!(std::abs(b[4]) <= 7.0))
      throw ConfigError(item("scene.boxes", 6 * k + 4) + ": box " + std::to_string(k) + " rotation " +
                        format_number(b[4]) + " rad is out of range [-7, 7]");
    if (!(b[5] >= 0 && b[5] <= 10))
      throw ConfigError(item("scene.boxes", 6 * k + 5) + ": box " + std::to_string(k) + " friction " +
                        format_number(b[5]) + " is out of range [0, 10]");
  }
  if (sc.contact_distance > 0.5 * c.wire.radius)
    throw ConfigError("scene.contact_distance: " + format_number(sc.contact_distance) +
                      " m is more than half the wire's radius (" + format_number(c.wire.radius) + " m)");
  // an obstacle may not touch the straight wire
  const int n = segment_count(c);
  Eigen::VectorXd straight = Eigen::VectorXd::Zero(2 * (n + 1));
  for (int i = 0; i <= n; ++i) straight[2 * i] = i * c.wire.length / n;
  for (const Obstacle& o : scene_obstacles(c)) {
    const double gap = wire_gap(o, Eigen::Vector2d::Zero(), straight, c.wire.radius);
    if (!(gap > sc.contact_distance))
      throw ConfigError(o.key + ": " + o.name + " overlaps the straight wire at the start (gap " + format_number(gap) +
                        " m; contact needs more than scene.contact_distance = " + format_number(sc.contact_distance) +
                        " m)");
  }
}

std::string to_toml(const Config& cfg) {
  Settings s;
  bind(s, const_cast<Config&>(cfg));
  return s.to_toml();
}

double get_value(const Config& cfg, const std::string& key) {
  Settings s;
  bind(s, const_cast<Config&>(cfg));
  return s.value(key);
}

std::string get_text(const Config& cfg, const std::string& key) {
  Settings s;
  bind(s, const_cast<Config&>(cfg));
  return s.text(key);
}

std::vector<std::string> differing_keys(const Config& a, const Config& b, const std::vector<std::string>& prefixes) {
  Settings sa, sb;
  bind(sa, const_cast<Config&>(a));
  bind(sb, const_cast<Config&>(b));
  std::vector<std::string> out;
  for (const auto& f : sa.fields()) {
    bool match = prefixes.empty();
    for (const auto& p : prefixes) match = match || f.key.rfind(p, 0) == 0;
    if (!match) continue;
    const std::string va = sa.text(f.key), vb = sb.text(f.key);
    if (va != vb) out.push_back(f.key + " (" + va + " vs " + vb + ")");
  }
  return out;
}

Config resolve_config(const std::string& file, const std::vector<std::string>& overrides) {
  return resolve_config(file.empty() ? std::vector<std::string>{} : std::vector<std::string>{file}, overrides);
}

Config resolve_config(const std::vector<std::string>& files, const std::vector<std::string>& overrides,
                      const std::vector<std::pair<std::string, std::string>>& documents) {
  Config cfg;
  Settings s;
  bind(s, cfg);
  for (const auto& f : files) s.load_file(f);
  for (const auto& [name, text] : documents) s.apply_toml(text, name);
  for (const auto& o : overrides) s.apply_override(o);
  validate(cfg);
  return cfg;
}

}  // namespace ductile
