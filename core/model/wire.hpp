// ductile — the elastoplastic wire: model (immutable), state (mutable) and the implicit solver.
//
// The wire is a chain of n rigid segments between nodes p_0 .. p_n in the vertical x-y plane
// (gravity along -y). Node p_0 is held by the fixed grip at the origin, node p_n by the moving
// grip, which slides on the x axis. Each substep minimises the backward-Euler incremental
// potential over all node positions (see docs/physics.md):
//
//   Pi(x) = sum_i m_i / (2 h^2) |p_i - p_i^pred|^2 + sum_i m_i g y_i           inertia, weight
//         + sum_s k_a / 2 (|e_s| - l)^2                                        segment length
//         + sum_j psi_j(theta_j) + c_j / (2 h) (theta_j - theta_j^0)^2          material (material.hpp)
//         + F_max rho(x_n - x_n^0 - h v_target) + m_g / (2 h^2) (x_n - x_n^pred)^2   motor
//         + sum_pairs B(d_k(x)) + sum_touching D_k(x)                               contact (contact.hpp)
//
// by Newton's method on a banded Hessian with a line search; the motor's dissipation potential
// rho is a Huber function, which reproduces a velocity servo whose force saturates at F_max.
// A substep is accepted only at a local minimum: where the Hessian is indefinite the solver moves
// along a direction of negative curvature, which is how a straight wire buckles.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "core/model/banded.hpp"
#include "core/util/config.hpp"
#include "core/model/contact.hpp"
#include "core/model/material.hpp"

namespace ductile {

/// Node i of positions laid out as WireState::x (x0, y0, x1, y1, ...), m.
inline Eigen::Vector2d node(const Eigen::VectorXd& x, int i) { return {x[2 * i], x[2 * i + 1]}; }

/// How the moving end of the wire is held.
enum class EndMode {
  Motor,      ///< gripped; the grip slides on the x axis, driven by the velocity motor
  Kinematic,  ///< gripped; the grip's x position is prescribed (verification, goal replay)
  Free,       ///< not held; an optional point load acts on the end (cantilever checks)
};

/// Boundary conditions of a scene built on a configuration.
struct WireScene {
  EndMode end_mode = EndMode::Motor;
  double grip_a_stiffness = -1;          ///< N m/rad; < 0 uses grip.stiffness; inf clamps
  double grip_b_stiffness = -1;          ///< N m/rad; < 0 uses grip.stiffness; inf clamps
  bool gravity = true;                   ///< apply sim.gravity
  Eigen::Vector2d tip_load{0.0, 0.0};    ///< N, point load on the free end
  bool hold_start = true;                ///< the fixed grip holds node 0; false: node 0 is free
  Eigen::Vector2d start_load{0.0, 0.0};  ///< N, point load on node 0 when it is free
};

/// Immutable description of one wire built from a Config and a scene.
struct WireModel {
  Config cfg;
  WireScene scene;
  int n = 0;                    ///< number of segments
  double l = 0;                 ///< m, segment length
  double k_axial = 0;           ///< N/m, E A / l of one segment
  double max_axial_strain = 0;  ///< -, |stretch| beyond which the elastic axial model is invalid (sigma_y / E)
  std::vector<double> mass;     ///< kg, lumped mass per node (n + 1)
  SectionLaw section;           ///< the cross-section's fibres and their law
  JointLaw inner;               ///< inner joints 1 .. n-1 (length l)
  JointLaw grip_a, grip_b;      ///< the grip joints 0 and n (length l / 2, in series with the grip spring)
  bool has_joint_a = true, has_joint_b = true;
  bool angular = false;             ///< the moving grip rotates under its motor (task.action is not "linear")
  std::vector<Obstacle> obstacles;  ///< the scene's pins, boxes and floor (scene.*)
  Barrier barrier;                  ///< scene.contact_distance and scene.contact_stiffness
  bool self_contact = false;        ///< the wire touches itself (scene.self_contact)
  double self_friction = 0;         ///< -, Coulomb coefficient of the wire on itself (scene.self_friction)
  /// a node and a segment touch only if they are at least this many nodes apart along the wire
  /// (closer parts stay apart through the bending stiffness; the straight wire keeps them more
  /// than half again the contact distance 2 r apart)
  int self_skip = 2;

  /// Builds the model. Throws ConfigError for an invalid configuration.
  static WireModel build(const Config& cfg, const WireScene& scene = {});
  int num_nodes() const { return n + 1; }
  int num_dofs() const { return 2 * (n + 1); }
  const JointLaw& law(int j) const { return j == 0 ? grip_a : (j == n ? grip_b : inner); }
  bool has_joint(int j) const { return (j != 0 || has_joint_a) && (j != n || has_joint_b); }
};

/// Plastic state of one joint, derived from its fibres' plastic strains (WireState::eps_p).
struct JointPlastic {
  SectionCache cache;      ///< elastic range and linear response of the section
  double rest = 0;         ///< rad, permanent bend: the wire's angle at zero moment (l_j * rest curvature)
  double peak_strain = 0;  ///< -, largest |outer-fibre strain| r |kappa| the joint has reached
  double peak_moment = 0;  ///< N m, largest |moment| the joint has carried
  bool flowing = false;    ///< the last substep's curvature left the elastic range (plastic flow)
};

/// Why a substep was refused for good.
enum class BlowUp {
  None,
  NotConverged,  ///< Newton did not reach a local minimum at the finest substep
  NonFinite,     ///< a value became NaN or infinite
  Stretch,       ///< a segment stretched or shortened beyond the axial yield strain
  Wrap,          ///< a joint angle passed +/-0.9 pi or jumped by more than pi / 2 in one substep
  Crossing,      ///< two segments of the wire cross each other
};
const char* blowup_name(BlowUp b);

/// The wire's contact with itself in the last substep.
struct SelfContact {
  /// m, smallest surface gap between parts self_skip apart (WireSolver::self_gap; WireEnv fills it
  /// after each control step, the solver leaves it at +inf)
  double gap = std::numeric_limits<double>::infinity();
  double force = 0;  ///< N, sum of the normal forces of the pairs inside the barrier's reach
  int pairs = 0;     ///< node-segment pairs inside the barrier's reach
};

/// Everything that changes during a simulation. Copying it is an exact snapshot.
struct WireState {
  Eigen::VectorXd x;                  ///< m, node positions (x0, y0, x1, y1, ...), 2 (n + 1)
  Eigen::VectorXd v;                  ///< m/s, node velocities, same layout
  std::vector<JointPlastic> plastic;  ///< plastic state per joint (0 .. n; 0 and n are the grips)
  std::vector<double> eps_p;          ///< layer plastic strains, (n + 1) x fibres x layers
  double time = 0;                    ///< s
  int64_t substeps = 0;               ///< substeps taken
  int at_limit = 0;                   ///< -1 / +1 if the grip rests on its lower / upper travel limit
  double motor_force = 0;             ///< N, force of the motor on the grip in the last substep
  bool blown_up = false;              ///< a substep failed for good; the state is the last valid one
  BlowUp blowup = BlowUp::None;       ///< why
  // the moving grip's own degrees of freedom in the angular action modes (0 and NaN otherwise)
  double grip_angle = 0;                 ///< rad, rotation of the grip's hinge axis from +x (counter-clockwise)
  double grip_stiffness = std::nan("");  ///< N m/rad, commanded grip stiffness (NaN: grip.stiffness)
  std::vector<ContactForce> contacts;    ///< per obstacle: what it took from the wire in the last substep
  SelfContact self_contact;              ///< the wire on itself in the last substep (scene.self_contact)
  /// N m, Kelvin-Voigt damping moments of joints n - 1 and n in the last substep (the grip's load)
  double grip_viscous[2] = {0.0, 0.0};
};

/// Diagnostics of the last substep.
struct SolveStats {
  int iterations = 0;
  double residual = 0;  ///< N, max norm of the free force residual at exit
  bool converged = false;
  bool positive_definite = false;    ///< the Hessian at the accepted point factored without a shift
  int negative_curvature_steps = 0;  ///< steps taken along a direction of negative curvature
};

/// Forces the wire exerts on the moving grip: the segment's axial force and the moments of the two
/// joints next to it, each its material's moment plus its damping moment of the last substep.
struct GripLoad {
  Eigen::Vector2d force{0, 0};  ///< N, in the plane
  double torque = 0;            ///< N m, about the z axis
  double motor_force = 0;       ///< N, force the motor (or the prescription) applies along x
};

/// The solver. Holds scratch memory only; all state is in WireState.
class WireSolver {
public:
  explicit WireSolver(const WireModel& model);
  const WireModel& model() const { return m_; }

  /// The straight wire at rest between the grips.
  WireState initial_state() const;
  /// A virgin wire (no plastic strain) at rest at node positions x (2 (n + 1)), not settled.
  WireState state_at(const Eigen::VectorXd& x) const;

  /// Advances one substep of h seconds. `command` is the motor's target speed (m/s) in Motor
  /// mode or the grip's target x position (m) in Kinematic mode; ignored when Free.
  SolveStats substep(WireState& s, double h, double command);

  /// Advances one simulation step (sim.dt) in sim.substeps substeps.
  SolveStats step(WireState& s, double command);
  /// The grip rotation motor's target angular speed (rad/s) for the following substeps: the grip's
  /// axis turns by h * omega a substep while the torque stays below gripper.max_torque, and slips
  /// beyond it. Only in the angular action modes (task.action); 0 by default.
  void set_angular_speed(double omega) { omega_ = omega; }
  /// The law of joint j in state s (the moving grip's commanded stiffness and torque limit).
  JointLaw law(const WireState& s, int j) const;

  /// The incremental potential Pi(x) of a substep from state s (no degrees of freedom fixed),
  /// with its gradient and Hessian ((2n + 2) x (2n + 2)) if asked. For derivative tests.
  double incremental_potential(const WireState& s, double h, double command, const Eigen::VectorXd& x,
                               Eigen::VectorXd* grad = nullptr, Eigen::MatrixXd* hess = nullptr);

  /// Joint angle theta_j (rad), j = 0 .. n (0 and n are the grips).
  double joint_angle(const WireState& s, int j) const;
  /// Bending moment carried by joint j (N m) in the committed state.
  double joint_moment(const WireState& s, int j) const;
  /// Curvature of the wire at joint j (1/m): its share of the joint angle over l_j.
  double joint_curvature(const WireState& s, int j) const;
  /// Plastic strains of joint j's fibres (fibres x layers).
  const double* joint_fibres(const WireState& s, int j) const {
    return s.eps_p.data() + static_cast<size_t>(j) * m_.section.state_size();
  }
  /// Whether positions x, reached from state s0 in one substep, are a state the model can
  /// represent (segment stretch within the axial yield strain, no wrapped joint, no crossing).
  BlowUp check_state(const WireState& s0, const Eigen::VectorXd& x) const;
  /// Writes the wire's history before the grips into a virgin straight state (initial_state()).
  void apply_history(WireState& s) const;
  /// Whether the wire has a history before the grips (rest curvature, imperfection, coil set).
  bool has_history() const;
  /// N, axial force at joint j for node positions x (tension > 0): the mean of its segments'.
  double joint_axial_force(const Eigen::VectorXd& x, int j) const;
  /// Recomputes every joint's cache from the plastic strains (after loading a state).
  void refresh_caches(WireState& s) const;
  /// Load of the wire on the moving grip at the state's current positions.
  GripLoad grip_load(const WireState& s) const;
  /// Maximum |rest angle| over all joints (rad).
  static double max_plastic_rotation(const WireState& s);

  /// Moves obstacle k by `offset` (m) from where the scene puts it, from the next substep on
  /// (a kinematic obstacle: the checks' pusher, a pin dragged in the GUI).
  void set_obstacle_offset(int k, const Eigen::Vector2d& offset);
  const Eigen::Vector2d& obstacle_offset(int k) const { return offsets_[k]; }
  /// Puts every obstacle back where the scene puts it, at once (a state that starts again).
  void reset_obstacles();
  /// Smallest surface gap (m) between a node and a segment at least model().self_skip nodes
  /// apart at positions x, exhaustively (by boxes of runs of segments); +inf if there is no such pair.
  double self_gap(const Eigen::VectorXd& x) const;
  /// Box2D's world of the obstacles (null without obstacles).
  const ContactWorld* contact_world() const { return world_.get(); }
  /// Seconds spent in Box2D's broad phase since construction, and the number of queries.
  double box2d_query_seconds() const { return query_seconds_; }
  int64_t box2d_queries() const { return queries_; }
  /// Times the broad phase (steady clock around the queries; off by default).
  void set_profiling(bool on) { profile_ = on; }

private:
  void begin_substep(const WireState& s, double h, double command);
  double evaluate(const Eigen::VectorXd& x, bool hessian);
  SolveStats solve_adaptive(WireState& s, double h, double command, int depth);
  SolveStats solve_once(WireState& s, double h, double command, bool last_try);
  bool negative_curvature_step(Eigen::VectorXd& x, double E);
  void commit(WireState& s) const;
  bool dof_fixed(int d) const { return fixed_[d] != 0; }
  // contact (wire_contact.cpp)
  void gather_pairs(const Eigen::VectorXd& x, const Eigen::VectorXd* dx,
                    const std::vector<Eigen::Vector2d>* offsets = nullptr);
  void gather_self_pairs(const Eigen::VectorXd& x, const Eigen::VectorXd* dx);
  template <class F>
  void sweep_segments(const Eigen::VectorXd& x, const Eigen::VectorXd* dx, double reach, F&& f) const;
  template <class F>
  void node_segment_pairs(int s, int t, double reach, F&& f) const;
  double step_bound(const Eigen::VectorXd& x, const Eigen::VectorXd& dx);
  void lag_friction(const WireState& s);
  double contact_energy(const Eigen::VectorXd& x, bool hessian);
  void contact_report(const Eigen::VectorXd& x_new, WireState& s);
  bool has_contact() const { return !m_.obstacles.empty() || m_.self_contact; }

  WireModel m_;
  // per-substep context
  double h_ = 0, command_ = 0, motor_x0_ = 0, omega_ = 0, psi_ref_ = 0;
  const WireState* s0_ = nullptr;
  Eigen::VectorXd pred_, theta0_;
  std::vector<char> fixed_;
  // scratch
  Eigen::VectorXd g_, dx_, trial_, v_, w_;
  mutable std::vector<std::pair<double, int>> order_;  // check_state's segments sorted by x
  // contact: Box2D's obstacles (shared by copies of the solver; only queried), where they are,
  // the pairs within reach of the current iterate, the friction lagged at the substep's start
  struct FrictionLag {
    ContactPair pair;
    double force = 0;         ///< N, mu lambda
    Eigen::Vector2d tangent;  ///< contact tangent at the start
    double w[3] = {0, 0, 0};  ///< weights of the pair's nodes in the contact point's slip
    Eigen::Vector2d shift;    ///< m, the obstacle's displacement since the last substep
  };
  std::shared_ptr<ContactWorld> world_;
  std::vector<Eigen::Vector2d> offsets_, offsets_committed_;
  std::vector<ContactPair> pairs_;
  std::vector<FrictionLag> lag_;
  std::vector<int> hits_;
  // self-contact's broad phase: boxes per node and per segment, segments in sweep order
  mutable std::vector<Eigen::Vector2d> box_lo_, box_hi_, seg_lo_, seg_hi_;
  mutable std::vector<int> sweep_;
  Eigen::VectorXd ccd_, ccd_start_;  // step_bound's points along the step; the start of a substep
  double query_seconds_ = 0;
  int64_t queries_ = 0;
  bool profile_ = false;
  BandMatrix H_, Hbase_;
};

}  // namespace ductile
