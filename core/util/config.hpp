// ductile — configuration: one definition struct per part, defaults in the declaration, SI units.
//
// Every field is also listed once in for_each_field() (config.cpp) with its key, range and unit;
// that table drives TOML loading, `--set key=value`, printing and goal compatibility checks.
#pragma once

#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace ductile {

/// Geometry of the wire. See docs/physics.md for why the radius is 0.35 mm and not the paper's 1 mm.
struct WireDef {
  double length = 0.10;                ///< m, distance between the grips when straight
  double radius = 0.35e-3;             ///< m, radius of the circular cross-section (a 0.7 mm wire)
  double segments_per_metre = 1000.0;  ///< 1/m, rigid segments per metre (paper: 1000)
  // The wire's history before the grips (docs/physics.md, "Coil set"); the defaults are a straight,
  // stress-free wire.
  /// m, radius of the drum the wire was wound on (coil set): each section was bent to
  /// 1 / (|coil_radius| + radius) and released before the grips straightened it; > 0 bends it
  /// counter-clockwise (towards +y from the fixed grip), < 0 clockwise, 0 none
  double coil_radius = 0.0;
  /// 1/m, a stress-free rest curvature along the wire (formed and annealed), values at evenly
  /// spaced points from the fixed grip (0) to the moving one (L), linear between; empty: none
  std::vector<double> rest_curvature;
  /// m, a stress-free bow of the wire at the start, a half sine of this height at mid-span (> 0: up)
  double imperfection = 0.0;
};

/// Elastoplastic material of the wire (annealed aluminium by default).
/// The hardening law is a tensile curve by default (see docs/physics.md for its calibration).
struct MaterialDef {
  double youngs_modulus = 69e9;     ///< Pa
  /// Pa, initial yield stress sigma_y: where the tensile curve leaves the elastic line (plastic
  /// strain 0). It is not the 0.2 % proof stress: the default curve reaches 1.1696 sigma_y, 40.9 MPa,
  /// at 0.2 % plastic strain, where handbooks give 1100-O about 35 MPa (docs/physics.md)
  double yield_stress = 35e6;
  std::string hardening = "table";  ///< "table" (curve below), "linear" (hardening_modulus) or "perfect"
  double hardening_modulus = 0.0;   ///< Pa, H = d sigma / d plastic strain of "linear" hardening
  /// -, true plastic strain of the tensile curve's points (first 0, increasing)
  std::vector<double> curve_plastic_strain = {0.0, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3};
  /// -, true stress of those points as a multiple of yield_stress (first 1, increasing, concave);
  /// sigma = 160 MPa (0.00229 + eps_p)^0.25, a Swift curve through 35 MPa with a tensile strength of 88 MPa
  std::vector<double> curve_stress_ratio = {1.0, 1.1696, 1.3367, 1.5226, 1.7651, 2.1855, 2.5864, 3.0657, 3.3888};
  /// -, cyclic hardening (Voce): every yield strain of a fibre grows by the factor
  /// 1 + Q (1 - exp(-b q)), q its re-traversed plastic strain (material.hpp). Off (Q = 0,
  /// Masing's kinematic law) by default: no published cyclic test of 1xxx-O aluminium gave the
  /// constants (docs/physics.md); 0.3 and 5 are an example
  double cyclic_saturation = 0.0;
  double cyclic_rate = 5.0;  ///< -, b of that law
  /// the fibres strain by the section's axial strain too, in equilibrium with the axial force
  /// (material.hpp): tension yields the tension side first, M_y(P) = (sigma_y - P / A) S
  bool axial_coupling = false;
  int fibres = 40;          ///< strips of fibres across the diameter of the section
  /// -, outer-fibre strain past which the wire is flagged (StepInfo::strain_limit): the last point
  /// of the default tensile table, beyond which the curve is extrapolated flat
  double strain_limit = 0.3;
  double density = 2700.0;  ///< kg/m^3
  double damping = 1e-5;    ///< s, Kelvin-Voigt retardation time of the bending joints
};

/// Rotational compliance of the two hinge grips.
struct GripDef {
  double stiffness = 0.01;  ///< N m/rad, rotational stiffness of each grip (0: free hinge)
  double damping = 1e-5;    ///< N m s/rad, rotational damping of each grip
};

/// The controlled gripper: a velocity motor on a prismatic axis aligned with the straight wire.
struct GripperDef {
  double max_force = 2.5;     ///< N, motor force limit (paper: 2.5)
  double max_speed = 0.02;    ///< m/s, target speed at |action| = 1
  double mass = 0.1;          ///< kg, moving mass of the gripper
  double travel_min = 0.5;    ///< wire lengths, nearest allowed distance between the grips
  double travel_max = 1.005;  ///< wire lengths, farthest allowed distance between the grips
  // the paper's harder action modes (task.action): the grip also rotates about its hinge axis
  double max_angular_speed = 0.5;  ///< rad/s, target angular speed of the grip at |action| = 1
  double max_torque = 0.005;       ///< N m, torque limit of the grip's rotation motor (2.5 M_p)
  /// N m/rad, range of the commanded grip stiffness (linear_angular_compliance), log-uniform in the action
  std::vector<double> stiffness_range = {0.002, 0.05};
};

/// Time integration.
struct SimDef {
  double dt = 0.02;            ///< s, simulation step (paper: 0.02)
  int substeps = 1;            ///< implicit solves per simulation step (each may split itself)
  int action_repeat = 2;       ///< simulation steps per control step (paper: 2, i.e. 25 Hz)
  double gravity = 9.81;       ///< m/s^2, along -y in the plane of the wire
  double inertia_scale = 1.0;  ///< multiplies the inertia of the wire (not its weight)
  int max_iterations = 40;     ///< Newton iterations per substep before giving up
  double tolerance = 1e-9;     ///< N, force residual at which a substep has converged
};

/// The shape-control task.
struct TaskDef {
  int tracked_points = 11;        ///< points tracked along the wire (curvature has this minus 2)
  double curvature_scale = 0.01;  ///< m, curvature is observed as kappa * curvature_scale
  bool signed_curvature = false;  ///< observe the signed planar curvature instead of eq. (1)
  double threshold = 0.06;        ///< distance L below which the goal counts as reached, eq. (5)
  double reward_max = 1.5;        ///< r_max of eq. (5)
  double reward_clip = 1.5;       ///< rewards are clipped to [-reward_clip, reward_clip]
  int episode_steps = 1000;       ///< control steps per episode (time limit: a truncation)
  double torque_scale = 1e-3;     ///< N m, gripper torque is observed as tau / torque_scale
  /// -, a precision term inside the threshold: the reward there is r_max - |a| - precision * L /
  /// threshold, so it keeps rising as L falls (0: eq. (5), flat inside the threshold)
  double precision = 0.0;
  /// "paper": one goal, observation [kappa, F, tau] (section III-C); "goal_conditioned": every
  /// episode draws its goal from the family in [goals] and the goal curvature is observed too
  std::string mode = "paper";
  /// what the policy commands: "linear" (the grip's speed, the paper's experiments),
  /// "linear_angular" (also its angular speed) or "linear_angular_compliance" (also its stiffness)
  std::string action = "linear";
  /// -, a blow-up ends the episode as a termination with reward -blowup_penalty; the default is
  /// reward_clip / (1 - 0.99), the worst return of continuing for ever at the agents' discount
  double blowup_penalty = 150.0;
  /// what is observed besides the curvature: "paper" ([F_x, F_y, F_z, tau_x, tau_y, tau_z], the
  /// paper's six loads, three of them always 0 in the plane) or "planar" ([F_x, F_y, tau_z, grip
  /// depth]: the three loads of the plane and how far the moving grip is in, in wire lengths)
  std::string observation = "paper";
  /// -, std of the Gaussian noise added to every commanded action before it is clipped to [-1, 1]
  /// (a new draw each control step; the reward's action term uses the command)
  double action_noise = 0.0;
  /// m, std of the Gaussian noise on each coordinate of the tracked points the observed curvature
  /// is computed from (the reward and success use the true curvature)
  double tracker_noise = 0.0;
  /// control steps of history in the observation: it also holds, newest first, each of the last
  /// `history` steps' observation (curvature, loads and action-mode extras; not the goal) and the
  /// action commanded after it (clipped to [-1, 1], before noise and gain). At an episode's start
  /// every slot holds the first observation and a zero action. 0: the present only
  int history = 0;
};

/// Where the goal-conditioned task draws its goals and start states from (one family).
struct GoalFamilyDef {
  std::vector<double> amplitude = {0.01, 0.04};  ///< m, range of the sine's amplitude A
  std::vector<double> period = {6.0, 12.0};      ///< s, range of the sine's period P
  std::vector<double> duration = {1.0, 6.0};     ///< s, range of the sine's duration D
  /// -, a drawn goal nearer than this to the straight wire (L) is drawn again (up to 100 times)
  double min_distance = 0.12;
  std::string folder;       ///< a folder of goal files to draw from instead of the sine family (empty: sines)
  double bent_start = 0.0;  ///< -, probability that an episode starts from a wire bent by a random push
  std::vector<double> bent_push = {0.05, 0.25};  ///< L, range of that push's depth (in wire lengths)
  /// make every goal on its episode's instance: the recipe runs on the randomised model from the
  /// episode's start (the sine relative to where the grip starts), so that every goal is reachable;
  /// false: on the unscaled model from the straight wire (the goal-conditioned task of version 1)
  bool on_instance = false;
};

/// Domain randomisation: every episode scales material and grip values by factors drawn uniformly
/// from these ranges (the goal is made with the unscaled values).
struct DomainDef {
  bool randomize = false;
  std::vector<double> yield_stress_scale = {0.9, 1.1};      ///< -, multiplies material.yield_stress
  std::vector<double> youngs_modulus_scale = {0.95, 1.05};  ///< -, multiplies material.youngs_modulus
  std::vector<double> grip_stiffness_scale = {0.5, 2.0};    ///< -, multiplies grip.stiffness
  std::vector<double> actuator_gain_scale = {1.0, 1.0};     ///< -, multiplies every commanded speed
};

/// Obstacles around the wire and how contact with them is resolved (docs/physics.md, "Contact").
/// Positions are in the plane of the wire: the fixed grip at the origin, the straight wire along
/// +x, gravity along -y. Empty arrays and no floor (the default) make the wire of the paper.
struct SceneDef {
  /// pins and mandrels (circles), 4 values each: x (m), y (m), radius (m), friction coefficient (-)
  std::vector<double> pins;
  /// blocks (rectangles), 6 values each: centre x, y (m), half width, half height (m), rotation
  /// (rad, counter-clockwise), friction coefficient (-)
  std::vector<double> boxes;
  bool floor = false;              ///< a table below the wire: the line y = floor_height
  double floor_height = -0.03;     ///< m
  double floor_friction = 0.3;     ///< -, Coulomb coefficient of the table
  double contact_distance = 1e-5;  ///< m, gap below which the contact barrier acts (d-hat)
  double contact_stiffness = 1e5;  ///< N/m, stiffness kappa of the barrier kappa (d - dhat)^2 ln(dhat / d)
  double friction_speed = 1e-4;    ///< m/s, sliding speed below which friction is smoothed (sticking)
  /// the wire touches itself through the same barrier and friction (parts of it at least two
  /// segments apart along it); off, a wire that crosses itself ends the episode as a blow-up
  bool self_contact = true;
  double self_friction = 0.3;  ///< -, Coulomb coefficient of the wire on itself
};

/// The whole configuration: the immutable model of one wire, gripper and task.
struct Config {
  WireDef wire;
  MaterialDef material;
  GripDef grip;
  GripperDef gripper;
  SimDef sim;
  TaskDef task;
  GoalFamilyDef goals;
  DomainDef domain;
  SceneDef scene;
};

/// Configuration error: the message names the key and what is allowed. Maps to exit code 2.
struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Description of one configuration key.
struct FieldInfo {
  std::string key;   ///< "section.name"
  std::string type;  ///< "float", "integer", "boolean", "string" or "array"
  std::string unit;  ///< SI unit or "-"
  double min = 0, max = 0;
  std::string doc;
};

/// A table of named references to configuration fields: TOML loading, `--set key=value`,
/// range checks and printing for any set of definition structs (the wire's Config, the agents').
class Settings {
public:
  void add(const char* key, double& ref, double min, double max, const char* unit, const char* doc);
  void add(const char* key, int& ref, double min, double max, const char* unit, const char* doc);
  void add(const char* key, bool& ref, double min, double max, const char* unit, const char* doc);
  /// A string key; `allowed` lists the accepted values (empty: any).
  void add(const char* key, std::string& ref, std::vector<std::string> allowed, const char* doc);
  /// An array of numbers, each in [min, max], with `min_size` .. `max_size` elements.
  void add(const char* key, std::vector<double>& ref, double min, double max, int min_size, int max_size,
           const char* unit, const char* doc);
  /// Applies a TOML document; throws ConfigError naming the key (or file and line).
  void apply_toml(const std::string& toml_text, const std::string& source);
  void load_file(const std::string& path);
  /// One "section.key=value" override, the value parsed as a TOML value.
  void apply_override(const std::string& assignment);
  /// Checks every value against its range.
  void check_ranges() const;
  /// The value of a key as TOML text (what to_toml() writes after "key = ").
  std::string text(const std::string& key) const;
  /// Value of a key as a double (booleans 0/1; strings and arrays are not numbers: ConfigError);
  /// throws ConfigError for an unknown key.
  double value(const std::string& key) const;
  std::vector<FieldInfo> fields() const;
  /// All keys as a TOML document with units and descriptions as comments.
  std::string to_toml() const;

private:
  struct Entry {
    FieldInfo info;
    std::variant<double*, int*, bool*, std::string*, std::vector<double>*> ref;
    std::vector<std::string> allowed;
    int min_size = 0, max_size = 0;
  };
  template <class T>
  void add_entry(const char* key, T& ref, double lo, double hi, const char* unit, const char* doc);
  const Entry& find(const std::string& key) const;
  void set(const std::string& key, const void* toml_node);  // a toml::node, kept out of this header
  std::vector<Entry> entries_;
};

/// Shortest decimal text that reads back to the same double.
std::string format_number(double v);

/// Registers every key of a Config (the wire, material, grips, gripper, simulation, task).
void bind(Settings& s, Config& cfg);

/// All keys, in declaration order.
const std::vector<FieldInfo>& config_fields();

/// Applies a TOML document (file contents) to `cfg`. Throws ConfigError naming the key.
void apply_toml(Config& cfg, const std::string& toml_text, const std::string& source);
/// Refuses (ConfigError) a TOML document with a table other than `allowed` ones.
void check_toml_sections(const std::string& toml_text, const std::string& source,
                         const std::vector<std::string>& allowed);
/// Loads a TOML file onto `cfg`. Throws ConfigError.
void load_config_file(Config& cfg, const std::string& path);
/// Applies one "section.key=value" override. The value is parsed as a TOML value.
void apply_override(Config& cfg, const std::string& assignment);
/// Rigid segments of the wire: round(wire.length * wire.segments_per_metre).
int segment_count(const Config& cfg);
/// Checks ranges and cross-field constraints. Throws ConfigError.
void validate(const Config& cfg);
/// The scene's part of validate(): array lengths, radii, sizes, friction. (Whether an obstacle
/// overlaps the straight wire is checked when the wire's model is built.)
void validate_scene(const Config& cfg);
/// Most pins and most boxes a scene may hold.
constexpr int kMaxObstacles = 64;
/// The resolved configuration as a TOML document.
std::string to_toml(const Config& cfg);
/// Value of one key as a double (booleans 0/1). Throws ConfigError for an unknown key.
double get_value(const Config& cfg, const std::string& key);
/// Value of one key as TOML text (numbers, booleans, quoted strings, arrays).
std::string get_text(const Config& cfg, const std::string& key);
/// Keys whose values differ between a and b (restricted to keys starting with one of `prefixes`).
std::vector<std::string> differing_keys(const Config& a, const Config& b, const std::vector<std::string>& prefixes);

/// Convenience for the command line: defaults, then the file (if any), then overrides; validated.
Config resolve_config(const std::string& file, const std::vector<std::string>& overrides);
/// The same with several files, applied in order (a task preset, then the user's file), then
/// TOML documents given as text (`documents`: name and text), then the overrides.
Config resolve_config(const std::vector<std::string>& files, const std::vector<std::string>& overrides,
                      const std::vector<std::pair<std::string, std::string>>& documents = {});

}  // namespace ductile
