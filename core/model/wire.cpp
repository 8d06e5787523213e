#include "core/model/wire.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace ductile {
namespace {

using Eigen::Matrix2d;
using Eigen::Vector2d;

constexpr int kBand = 5;                  // node i couples with i +/- 2: 2 * 2 + 1 scalar offsets
constexpr double kMotorSmoothing = 1e-7;  // m, width of the Huber kink of the motor potential
constexpr double kStepTolerance = 1e-12;  // m, Newton step at which a substep has converged

// angle phi(v) = atan2(v_y, v_x): gradient and Hessian with respect to v
inline void phi_derivatives(const Vector2d& v, Vector2d& g, Matrix2d& H) {
  const double q = v.squaredNorm();
  const double q2 = q * q;
  g = Vector2d(-v.y(), v.x()) / q;
  const double hxy = 2.0 * v.x() * v.y() / q2;
  const double hd = (v.y() * v.y() - v.x() * v.x()) / q2;
  H << hxy, hd, hd, -hxy;
}

inline double signed_angle(const Vector2d& a, const Vector2d& b) {
  return std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b));
}

// adds t g g^T + m Htheta for a term whose angle depends on `k` consecutive nodes
template <int K>
void add_angle_term(BandMatrix& H, int start_dof, double t, double m, const Eigen::Matrix<double, 2 * K, 1>& g,
                    const Eigen::Matrix<double, 2 * K, 2 * K>& Ht) {
  Eigen::Matrix<double, 2 * K, 2 * K, Eigen::RowMajor> blk = t * g * g.transpose() + m * Ht;
  H.add_block(start_dof, 2 * K, blk.data());
}

// Huber function of the motor: F_max |s| smoothed over |s| < eps
inline double huber(double s, double eps) {
  const double a = std::abs(s);
  return a > eps ? a - 0.5 * eps : 0.5 * s * s / eps;
}
inline double huber_d1(double s, double eps) { return std::clamp(s / eps, -1.0, 1.0); }
inline double huber_d2(double s, double eps) { return std::abs(s) > eps ? 0.0 : 1.0 / eps; }

}  // namespace

// the joint of a grip of stiffness kg: the half segment of wire it holds in series with its spring,
// whose moment the moving grip's rotation motor limits in the angular action modes
static JointLaw grip_joint_law(const WireModel& m, double kg, bool moving = false) {
  const double EI = m.section.EI, td = m.cfg.material.damping;
  const double kw = 2.0 * EI / m.l;
  const double k = std::isinf(kg) ? kw : kg * kw / (kg + kw);
  JointLaw law{0.5 * m.l, kg, m.cfg.grip.damping + td * k, k};
  if (moving && m.angular) law.grip_limit = m.cfg.gripper.max_torque;
  return law;
}

WireModel WireModel::build(const Config& cfg, const WireScene& scene) {
  validate(cfg);
  WireModel m;
  m.cfg = cfg;
  m.scene = scene;
  m.n = segment_count(cfg);
  m.l = cfg.wire.length / m.n;
  const Section sec = round_section(cfg.wire.radius);
  m.k_axial = cfg.material.youngs_modulus * sec.area / m.l;
  const double seg_mass = cfg.material.density * sec.area * m.l;
  m.mass.assign(m.n + 1, seg_mass);
  m.mass.front() = m.mass.back() = 0.5 * seg_mass;
  m.max_axial_strain = cfg.material.yield_stress / cfg.material.youngs_modulus;
  m.section = SectionLaw::build(cfg.material, cfg.wire.radius, cfg.material.fibres);
  const double EI = m.section.EI, td = cfg.material.damping;
  m.inner = {m.l, -1.0, td * EI / m.l, EI / m.l};
  const double ka = scene.grip_a_stiffness < 0 ? cfg.grip.stiffness : scene.grip_a_stiffness;
  const double kb = scene.grip_b_stiffness < 0 ? cfg.grip.stiffness : scene.grip_b_stiffness;
  m.grip_a = grip_joint_law(m, ka);
  m.angular = cfg.task.action != "linear" && scene.end_mode == EndMode::Motor;
  m.grip_b = grip_joint_law(m, kb, true);
  m.has_joint_a = ka > 0 && scene.hold_start;
  m.has_joint_b = scene.end_mode != EndMode::Free && kb > 0;
  m.obstacles = scene_obstacles(cfg);
  m.barrier = {cfg.scene.contact_distance, cfg.scene.contact_stiffness};
  m.self_contact = cfg.scene.self_contact;
  m.self_friction = cfg.scene.self_friction;
  m.self_skip = std::max(2, static_cast<int>(std::ceil(1.5 * (2 * cfg.wire.radius + m.barrier.dhat) / m.l)));
  return m;
}

WireSolver::WireSolver(const WireModel& model) : m_(model) {
  const int N = m_.num_dofs();
  pred_.setZero(N);
  theta0_.setZero(m_.n + 1);
  g_.setZero(N);
  dx_.setZero(N);
  trial_.setZero(N);
  H_.resize(N, kBand);
  Hbase_.resize(N, kBand);
  fixed_.assign(N, 0);
  if (!m_.obstacles.empty()) {
    world_ = std::make_shared<ContactWorld>(m_.obstacles);
    offsets_.assign(m_.obstacles.size(), Eigen::Vector2d::Zero());
    offsets_committed_ = offsets_;
  }
}

// the moving grip's joint angle when its axis is turned by psi: psi - phi(e), wrapped into
// (-pi, pi] (its derivatives in x are those of -phi(e))
static double turned_grip_angle(const Vector2d& e, double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  return -std::atan2(c * e.y() - s * e.x(), c * e.x() + s * e.y());
}

WireState WireSolver::initial_state() const {
  WireState s;
  const int N = m_.num_dofs();
  s.x.setZero(N);
  s.v.setZero(N);
  for (int i = 0; i <= m_.n; ++i) s.x[2 * i] = i * m_.l;
  s.eps_p.assign(static_cast<size_t>(m_.n + 1) * m_.section.state_size(), 0.0);
  s.plastic.assign(m_.n + 1, JointPlastic{});
  apply_history(s);
  refresh_caches(s);
  if (m_.scene.end_mode == EndMode::Free && has_history()) {
    // a free end: the wire starts in its rest shape, each joint at its zero-moment angle
    double phi = m_.has_joint(0) ? s.plastic[0].rest : 0.0;
    for (int i = 0; i < m_.n; ++i) {
      if (i > 0) phi += s.plastic[i].rest;
      s.x[2 * i + 2] = s.x[2 * i] + m_.l * std::cos(phi);
      s.x[2 * i + 3] = s.x[2 * i + 1] + m_.l * std::sin(phi);
    }
  }
  if (m_.self_contact && has_history() && !(self_gap(s.x) > m_.barrier.dhat))
    throw ConfigError("wire.rest_curvature: the wire's rest shape (rest curvature, imperfection, coil set) turns "
                      "onto itself; a free wire cannot start in it");
  // settle under gravity: the wire's inertia is negligible, so a few long substeps reach rest
  WireSolver settle(*this);
  settle.set_angular_speed(0.0);  // the start is not turned
  for (int k = 0; k < 3; ++k)
    settle.substep(s, m_.cfg.sim.dt, m_.scene.end_mode == EndMode::Kinematic ? m_.cfg.wire.length : 0.0);
  s.v.setZero();
  s.grip_viscous[0] = s.grip_viscous[1] = 0.0;  // the start is at rest
  s.time = 0;
  s.substeps = 0;
  return s;
}

// the wire's history before the grips (wire.rest_curvature, wire.imperfection, wire.coil_radius):
// the stress-free rest curvature of each joint's section, then the coil set on top; the bow of
// the imperfection is also where the nodes start (the grips straighten the rest when it settles)
void WireSolver::apply_history(WireState& s) const {
  const WireDef& w = m_.cfg.wire;
  const double L = w.length;
  if (!has_history()) return;
  const int S = m_.section.state_size();
  auto profile = [&](double arc) {
    double k = 0;
    const auto& rc = w.rest_curvature;
    if (!rc.empty()) {
      const double u = std::clamp(arc / L, 0.0, 1.0) * static_cast<double>(rc.size() - 1);
      const size_t i = std::min(rc.size() - 2, static_cast<size_t>(u));
      k += rc[i] + (rc[i + 1] - rc[i]) * (u - static_cast<double>(i));
    }
    // y = a sin(pi s / L): the angle a pi / L cos(pi s / L) turns at -a (pi / L)^2 sin(pi s / L)
    k -= w.imperfection * (kPi / L) * (kPi / L) * std::sin(kPi * arc / L);
    return k;
  };
  const double coil = w.coil_radius == 0 ? 0.0 : std::copysign(1.0 / (std::abs(w.coil_radius) + w.radius), w.coil_radius);
  for (int j = 0; j <= m_.n; ++j) {
    double* ep = s.eps_p.data() + static_cast<size_t>(j) * S;
    const double k0 = profile(j * m_.l);
    if (k0 != 0) m_.section.add_rest_curvature(ep, k0);
    if (coil != 0) {
      m_.section.wind_and_release(ep, coil);
      s.plastic[j].peak_strain = w.radius * std::abs(coil);  // the drum's strain counts towards the limit
    }
  }
  if (w.imperfection != 0) {
    for (int i = 0; i < m_.n; ++i) {
      const double phi = std::atan(w.imperfection * kPi / L * std::cos(kPi * (i + 0.5) * m_.l / L));
      s.x[2 * i + 2] = s.x[2 * i] + m_.l * std::cos(phi);
      s.x[2 * i + 3] = s.x[2 * i + 1] + m_.l * std::sin(phi);
    }
    s.x[2 * m_.n + 1] = 0.0;  // the moving grip holds its end on the axis
  }
}

bool WireSolver::has_history() const {
  const WireDef& w = m_.cfg.wire;
  return !w.rest_curvature.empty() || w.imperfection != 0 || w.coil_radius != 0;
}

WireState WireSolver::state_at(const Eigen::VectorXd& x) const {
  if (x.size() != m_.num_dofs())
    throw std::invalid_argument("state_at: " + std::to_string(x.size()) + " coordinates for " +
                                std::to_string(m_.num_dofs()));
  WireState s;
  s.x = x;
  s.v.setZero(x.size());
  s.eps_p.assign(static_cast<size_t>(m_.n + 1) * m_.section.state_size(), 0.0);
  s.plastic.assign(m_.n + 1, JointPlastic{});
  refresh_caches(s);
  return s;
}

double WireSolver::joint_angle(const WireState& s, int j) const {
  const int n = m_.n;
  if (j == 0) return std::atan2(s.x[3] - s.x[1], s.x[2] - s.x[0]);
  if (j == n) {
    const Vector2d e(s.x[2 * n] - s.x[2 * n - 2], s.x[2 * n + 1] - s.x[2 * n - 1]);
    return m_.angular ? turned_grip_angle(e, s.grip_angle) : -std::atan2(e.y(), e.x());
  }
  return signed_angle(node(s.x, j) - node(s.x, j - 1), node(s.x, j + 1) - node(s.x, j));
}

JointLaw WireSolver::law(const WireState& s, int j) const {
  if (j != m_.n || !std::isfinite(s.grip_stiffness)) return m_.law(j);
  return grip_joint_law(m_, s.grip_stiffness, true);
}

double WireSolver::joint_moment(const WireState& s, int j) const {
  if (!m_.has_joint(j)) return 0.0;
  return evaluate_joint(m_.section, law(s, j), joint_fibres(s, j), s.plastic[j].cache, joint_angle(s, j)).moment;
}

double WireSolver::joint_curvature(const WireState& s, int j) const {
  if (!m_.has_joint(j)) return 0.0;
  double phi = 0;
  evaluate_joint(m_.section, law(s, j), joint_fibres(s, j), s.plastic[j].cache, joint_angle(s, j), &phi);
  return phi / m_.law(j).length;
}

double WireSolver::joint_axial_force(const Eigen::VectorXd& x, int j) const {
  auto segment = [&](int i) { return m_.k_axial * ((node(x, i + 1) - node(x, i)).norm() - m_.l); };
  if (j == 0) return segment(0);
  if (j == m_.n) return segment(m_.n - 1);
  return 0.5 * (segment(j - 1) + segment(j));
}

void WireSolver::refresh_caches(WireState& s) const {
  for (int j = 0; j <= m_.n; ++j) {
    JointPlastic& p = s.plastic[j];
    p.cache = m_.section.cache(joint_fibres(s, j), m_.section.axial ? joint_axial_force(s.x, j) : 0.0);
    p.rest = m_.law(j).length * m_.section.rest_curvature(p.cache);
  }
}

const char* blowup_name(BlowUp b) {
  switch (b) {
    case BlowUp::None:
      return "none";
    case BlowUp::NotConverged:
      return "no local minimum found at the finest substep";
    case BlowUp::NonFinite:
      return "non-finite value";
    case BlowUp::Stretch:
      return "segment stretched beyond the axial yield strain";
    case BlowUp::Wrap:
      return "joint angle wrapped";
    case BlowUp::Crossing:
      return "segments of the wire cross";
  }
  return "?";
}

double WireSolver::max_plastic_rotation(const WireState& s) {
  double r = 0;
  for (const auto& p : s.plastic) r = std::max(r, std::abs(p.rest));
  return r;
}

// energy of the incremental potential at x; with `hessian`, also fills g_ and H_ (fixed dofs
// pinned) and the sensor values
double WireSolver::evaluate(const Eigen::VectorXd& x, bool hessian) {
  const int n = m_.n;
  const int N = m_.num_dofs();
  const double h = h_, h2 = h * h;
  const Config& c = m_.cfg;
  const bool gripped = m_.scene.end_mode != EndMode::Free;
  const double grav = m_.scene.gravity ? c.sim.gravity : 0.0;
  double E = 0;
  if (hessian) {
    g_.setZero();
    H_.set_zero();
  }

  // inertia and weight
  for (int i = 0; i <= n; ++i) {
    double mi = m_.mass[i] * c.sim.inertia_scale;
    for (int a = 0; a < 2; ++a) {
      const int d = 2 * i + a;
      double md = mi;
      if (d == 2 * n && gripped) md += c.gripper.mass;
      const double r = x[d] - pred_[d];
      E += 0.5 * md / h2 * r * r;
      if (hessian) {
        g_[d] += md / h2 * r;
        H_.at(d, d) += md / h2;
      }
    }
    E += m_.mass[i] * grav * x[2 * i + 1];
    if (hessian) g_[2 * i + 1] += m_.mass[i] * grav;
  }

  // segment length (axial stiffness of the wire)
  for (int sidx = 0; sidx < n; ++sidx) {
    const Vector2d e = node(x, sidx + 1) - node(x, sidx);
    const double L = e.norm();
    const double dl = L - m_.l;
    E += 0.5 * m_.k_axial * dl * dl;
    if (hessian) {
      const Vector2d u = e / L;
      const Vector2d f = m_.k_axial * dl * u;
      g_.segment<2>(2 * sidx) -= f;
      g_.segment<2>(2 * sidx + 2) += f;
      const Matrix2d K =
          m_.k_axial * (u * u.transpose() + (1.0 - m_.l / L) * (Matrix2d::Identity() - u * u.transpose()));
      Eigen::Matrix<double, 4, 4, Eigen::RowMajor> blk;
      blk << K, -K, -K, K;
      H_.add_block(2 * sidx, 4, blk.data());
    }
  }

  // elastoplastic joints with Kelvin-Voigt damping
  const int S = m_.section.state_size();
  const JointLaw grip_b = law(*s0_, n);  // the moving grip's, as commanded
  auto joint_energy = [&](int j, double theta, double& moment, double& tangent) {
    const JointLaw& law = j == n ? grip_b : m_.law(j);
    const SectionResponse r =
        evaluate_joint(m_.section, law, s0_->eps_p.data() + static_cast<size_t>(j) * S, s0_->plastic[j].cache, theta);
    const double dth = theta - theta0_[j];
    moment = r.moment + law.damping / h * dth;
    tangent = r.tangent + law.damping / h;
    return r.energy + 0.5 * law.damping / h * dth * dth;
  };
  Vector2d ga, gb;
  Matrix2d Ha, Hb;
  for (int j = 1; j < n; ++j) {
    const Vector2d a = node(x, j) - node(x, j - 1);
    const Vector2d b = node(x, j + 1) - node(x, j);
    const double theta = signed_angle(a, b);
    double mom, tan;
    E += joint_energy(j, theta, mom, tan);
    if (!hessian) continue;
    phi_derivatives(a, ga, Ha);
    phi_derivatives(b, gb, Hb);
    Eigen::Matrix<double, 6, 1> g;
    g << ga, -ga - gb, gb;
    Eigen::Matrix<double, 6, 6> Ht = Eigen::Matrix<double, 6, 6>::Zero();
    Ht.block<2, 2>(0, 0) = -Ha;
    Ht.block<2, 2>(0, 2) = Ha;
    Ht.block<2, 2>(2, 0) = Ha;
    Ht.block<2, 2>(2, 2) = -Ha + Hb;
    Ht.block<2, 2>(2, 4) = -Hb;
    Ht.block<2, 2>(4, 2) = -Hb;
    Ht.block<2, 2>(4, 4) = Hb;
    g_.segment<6>(2 * (j - 1)) += mom * g;
    add_angle_term<3>(H_, 2 * (j - 1), tan, mom, g, Ht);
  }
  // grip joints: angle between the grip's axis (+x) and the end segment
  auto grip_term = [&](int j, int first_node, double sign) {
    const Vector2d e = node(x, first_node + 1) - node(x, first_node);
    // the moving grip's axis turned by psi: the angle relative to it, so that it never wraps
    const double theta = j == n && m_.angular ? turned_grip_angle(e, psi_ref_) : sign * std::atan2(e.y(), e.x());
    double mom, tan;
    E += joint_energy(j, theta, mom, tan);
    if (!hessian) return;
    phi_derivatives(e, ga, Ha);
    Eigen::Matrix<double, 4, 1> g;
    g << -sign * ga, sign * ga;
    Eigen::Matrix<double, 4, 4> Ht;
    Ht << sign * Ha, -sign * Ha, -sign * Ha, sign * Ha;
    g_.segment<4>(2 * first_node) += mom * g;
    add_angle_term<2>(H_, 2 * first_node, tan, mom, g, Ht);
  };
  if (m_.has_joint_a) grip_term(0, 0, 1.0);
  if (m_.has_joint_b) grip_term(n, n - 1, -1.0);

  // motor: dissipation potential of a velocity servo with saturated force
  if (m_.scene.end_mode == EndMode::Motor) {
    const int d = 2 * n;
    const double s = x[d] - motor_x0_ - h * command_;
    const double F = c.gripper.max_force;
    E += F * huber(s, kMotorSmoothing);
    if (hessian) {
      g_[d] += F * huber_d1(s, kMotorSmoothing);
      H_.at(d, d) += F * huber_d2(s, kMotorSmoothing);
    }
  }
  // point load on a free end
  if (m_.scene.end_mode == EndMode::Free) {
    E -= m_.scene.tip_load.dot(node(x, n));
    if (hessian) g_.segment<2>(2 * n) -= m_.scene.tip_load;
  }
  if (!m_.scene.hold_start) {
    E -= m_.scene.start_load.dot(node(x, 0));
    if (hessian) g_.segment<2>(0) -= m_.scene.start_load;
  }

  if (has_contact()) E += contact_energy(x, hessian);

  if (hessian)
    for (int d = 0; d < N; ++d)
      if (fixed_[d]) {
        g_[d] = 0.0;
        H_.pin(d);
      }
  return E;
}

void WireSolver::begin_substep(const WireState& s, double h, double command) {
  h_ = h;
  command_ = command;
  s0_ = &s;
  motor_x0_ = s.x[2 * m_.n];
  psi_ref_ = s.grip_angle + h * omega_;  // the rotation motor's target for the end of the substep
  for (int j = 0; j <= m_.n; ++j) theta0_[j] = joint_angle(s, j);
  pred_ = s.x + h * s.v;
  if (has_contact()) lag_friction(s);
}

double WireSolver::incremental_potential(const WireState& s, double h, double command, const Eigen::VectorXd& x,
                                         Eigen::VectorXd* grad, Eigen::MatrixXd* hess) {
  begin_substep(s, h, command);
  std::fill(fixed_.begin(), fixed_.end(), 0);
  gather_pairs(x, nullptr);
  const double E = evaluate(x, grad || hess);
  if (grad) *grad = g_;
  if (hess) {
    const int N = m_.num_dofs();
    hess->setZero(N, N);
    for (int i = 0; i < N; ++i)
      for (int j = i; j <= std::min(N - 1, i + H_.bandwidth()); ++j) (*hess)(i, j) = (*hess)(j, i) = H_.at(i, j);
    for (const BandMatrix::Far& f : H_.far()) {
      (*hess)(f.i, f.j) += f.v;
      (*hess)(f.j, f.i) += f.v;
    }
  }
  s0_ = nullptr;
  return E;
}

SolveStats WireSolver::substep(WireState& s, double h, double command) { return solve_adaptive(s, h, command, 0); }

// a substep that does not converge is retried as two half substeps (e.g. through a buckling
// bifurcation); only a failure at the finest level is a blow-up
SolveStats WireSolver::solve_adaptive(WireState& s, double h, double command, int depth) {
  constexpr int kMaxDepth = 8;
  // solve_once leaves s untouched unless it succeeds (or fails for good at the finest level)
  SolveStats st = solve_once(s, h, command, depth == kMaxDepth);
  if (st.converged || s.blown_up || depth == kMaxDepth) return st;
  const bool kin = m_.scene.end_mode == EndMode::Kinematic;
  const double mid = kin ? 0.5 * (s.x[2 * m_.n] + command) : command;
  // obstacles moved since the last substep (set_obstacle_offset) go half of the way in the first half
  const bool moved = offsets_ != offsets_committed_;
  std::vector<Eigen::Vector2d> target;
  if (moved) {
    target = offsets_;
    for (size_t k = 0; k < offsets_.size(); ++k)
      set_obstacle_offset(static_cast<int>(k), 0.5 * (offsets_committed_[k] + target[k]));
  }
  SolveStats a = solve_adaptive(s, 0.5 * h, mid, depth + 1);
  if (moved)
    for (size_t k = 0; k < offsets_.size(); ++k) set_obstacle_offset(static_cast<int>(k), target[k]);
  if (s.blown_up) return a;
  SolveStats b = solve_adaptive(s, 0.5 * h, command, depth + 1);
  b.iterations += a.iterations + st.iterations;
  return b;
}

SolveStats WireSolver::solve_once(WireState& s, double h, double command, bool last_try) {
  SolveStats st;
  if (s.blown_up) return st;
  const int n = m_.n;
  const int N = m_.num_dofs();
  const Config& c = m_.cfg;
  const EndMode mode = m_.scene.end_mode;
  const int gx = 2 * n;  // dof of the moving grip along its axis
  begin_substep(s, h, command);
  auto give_up = [&] {  // at the finest level, for good
    if (last_try) {
      s.blown_up = true;
      s.blowup = BlowUp::NotConverged;
    }
    return st;
  };

  // fixed degrees of freedom and the starting guess
  std::fill(fixed_.begin(), fixed_.end(), 0);
  Eigen::VectorXd x = pred_;
  if (m_.scene.hold_start) {
    fixed_[0] = fixed_[1] = 1;
    x[0] = s.x[0];
    x[1] = s.x[1];
  }
  int limit = s.at_limit;
  if (mode != EndMode::Free) {
    fixed_[gx + 1] = 1;
    x[gx + 1] = s.x[gx + 1];
    if (mode == EndMode::Kinematic) {
      fixed_[gx] = 1;
      x[gx] = command;
    } else {
      x[gx] = pred_[gx];  // the inertial predictor; the motor potential pulls it to the target
    }
  }
  auto apply_limit = [&]() {
    if (mode != EndMode::Motor) return;
    const double lo = c.gripper.travel_min * c.wire.length, hi = c.gripper.travel_max * c.wire.length;
    if (limit == 0 && x[gx] < lo) limit = -1;
    if (limit == 0 && x[gx] > hi) limit = +1;
    if (limit != 0) {
      x[gx] = limit < 0 ? lo : hi;
      fixed_[gx] = 1;
    }
  };
  apply_limit();
  if (has_contact()) {
    // an obstacle moved since the last substep must not pass through the wire: it may move by
    // less than half its gap (otherwise the caller splits the substep and its move)
    for (size_t k = 0; k < offsets_.size(); ++k) {
      const double moved = (offsets_[k] - offsets_committed_[k]).norm();
      if (moved > 0 && !(moved < 0.5 * wire_gap(m_.obstacles[k], offsets_committed_[k], s.x, c.wire.radius)))
        return give_up();
    }
    // the prescribed dofs first, which must not close a gap, then the free ones towards the guess
    // only as far as no gap closes
    dx_ = x - s.x;
    ccd_start_ = s.x;
    for (int d = 0; d < N; ++d)
      if (fixed_[d]) {
        ccd_start_[d] = x[d];
        dx_[d] = x[d] - s.x[d];
      } else {
        dx_[d] = 0;
      }
    if (dx_.lpNorm<Eigen::Infinity>() > 0 && step_bound(s.x, dx_) < 1.0) return give_up();
    dx_ = x - ccd_start_;
    const double a = step_bound(ccd_start_, dx_);
    if (a < 1.0) x = ccd_start_ + a * dx_;  // (at 1, x stays the guess bit for bit)
  }

  // Newton's method with a backtracking line search, accepted only at a local minimum
  bool small_step = false, definite = false;
  for (st.iterations = 0; st.iterations < c.sim.max_iterations; ++st.iterations) {
    const bool limit_active = limit != 0;
    fixed_[gx] = (mode == EndMode::Kinematic || limit_active) ? 1 : 0;
    if (mode == EndMode::Free) fixed_[gx] = 0;
    gather_pairs(x, nullptr);
    const double E = evaluate(x, true);
    st.residual = g_.lpNorm<Eigen::Infinity>();
    if (!std::isfinite(E) || !std::isfinite(st.residual)) break;
    Hbase_ = H_;
    definite = H_.factorize();
    if (st.residual < c.sim.tolerance || small_step) {
      if (limit_active) {
        // release the travel limit if the grip would move back into range
        fixed_[gx] = 0;
        evaluate(x, true);
        const double g_axis = g_[gx];
        if ((limit < 0 && g_axis < 0) || (limit > 0 && g_axis > 0)) {
          limit = 0;
          small_step = false;
          continue;
        }
        fixed_[gx] = 1;
      }
      if (definite) {
        st.converged = st.positive_definite = true;
        break;
      }
      // a stationary point that is not a minimum (a compressed straight wire): leave it along
      // the direction of most negative curvature
      if (!negative_curvature_step(x, E)) break;
      ++st.negative_curvature_steps;
      small_step = false;
      apply_limit();
      continue;
    }
    // factor, regularising with a diagonal shift when the Hessian is indefinite
    double shift = 0;
    bool factored = definite;
    if (!factored) {
      double dmax = 0;
      for (int d = 0; d < N; ++d) dmax = std::max(dmax, Hbase_.at(d, d));
      for (shift = 1e-8 * dmax; shift <= 1e3 * dmax && !factored; shift *= 10) {
        H_ = Hbase_;
        for (int d = 0; d < N; ++d)
          if (!fixed_[d]) H_.at(d, d) += shift;
        factored = H_.factorize();
        if (factored) break;
      }
    }
    if (!factored) break;  // no shift makes it definite: give up on this substep
    dx_ = -g_;
    H_.solve(dx_.data());
    for (int d = 0; d < N; ++d)
      if (fixed_[d]) dx_[d] = 0;
    const double slope = g_.dot(dx_);
    // the longest step that closes no gap (contact); the pairs then cover the whole step
    const double alpha_max = has_contact() ? step_bound(x, dx_) : 1.0;
    double alpha = alpha_max;
    bool accepted = false;
    if (-slope < 1e-12 * std::max(std::abs(E), 1e-12)) {
      // the predicted decrease is below the energy's rounding: take the full Newton step
      trial_ = x + alpha * dx_;
      accepted = trial_.allFinite();
    }
    // the motor's potential is linear outside a 0.1 um kink; when the full step crosses into or
    // over the kink, the second trial lands on the kink's edge (otherwise the search halves the
    // step some 15 times to get there)
    double alpha_edge = 0;
    if (mode == EndMode::Motor && !fixed_[gx] && dx_[gx] != 0) {
      const double s_now = x[gx] - motor_x0_ - h * command, s_new = s_now + dx_[gx];
      if (std::abs(s_now) > kMotorSmoothing && (s_new * s_now < 0 || std::abs(s_new) < kMotorSmoothing))
        alpha_edge = ((s_now > 0 ? 0.999 : -0.999) * kMotorSmoothing - s_now) / dx_[gx];
    }
    for (int ls = 0; ls < 30 && !accepted; ++ls) {
      if (ls == 1 && alpha_edge > 0 && alpha_edge < alpha_max) alpha = alpha_edge;
      trial_ = x + alpha * dx_;
      const double Et = evaluate(trial_, false);
      if (std::isfinite(Et) && Et <= E + 1e-4 * alpha * slope + 1e-14 * std::abs(E)) {
        accepted = true;
        // along a direction of negative curvature (shifted Hessian), extend the step while the
        // energy keeps falling
        double Ebest = Et;
        for (int ex = 0; shift > 0 && alpha == 1.0 && ex < 12; ++ex) {
          if (has_contact()) {
            w_ = 2.0 * dx_;
            if (step_bound(x, w_) < 1.0) break;
          }
          dx_ *= 2.0;
          trial_ = x + dx_;
          const double Ee = evaluate(trial_, false);
          if (!(Ee < Ebest)) {
            dx_ *= 0.5;
            trial_ = x + dx_;
            break;
          }
          Ebest = Ee;
        }
        break;
      }
      alpha *= 0.5;
    }
    if (!accepted) {
      if (definite) break;  // no further decrease possible at this precision
      // the shifted step found nothing: try the negative-curvature direction itself
      if (!negative_curvature_step(x, E)) break;
      ++st.negative_curvature_steps;
      apply_limit();
      continue;
    }
    x = trial_;
    apply_limit();
    // a full Newton step below a picometre: converged to the precision of the coordinates
    small_step = alpha == 1.0 && dx_.lpNorm<Eigen::Infinity>() < kStepTolerance && st.residual < 1e-4;
  }

  // a stalled line search (or the last iteration) at a tiny residual at a minimum is convergence
  // at machine precision; the point is evaluated afresh, since the loop may have ended on a step
  if (!st.converged && x.allFinite()) {
    const bool limit_active = limit != 0;
    fixed_[gx] = (mode == EndMode::Kinematic || limit_active) ? 1 : 0;
    if (mode == EndMode::Free) fixed_[gx] = 0;
    gather_pairs(x, nullptr);
    const double E = evaluate(x, true);
    st.residual = g_.lpNorm<Eigen::Infinity>();
    definite = std::isfinite(E) && H_.factorize();
    if (definite && std::isfinite(st.residual) && (small_step || st.residual < 1e3 * c.sim.tolerance))
      st.converged = st.positive_definite = true;
  }

  BlowUp why = x.allFinite() && std::isfinite(st.residual) ? BlowUp::None : BlowUp::NonFinite;
  if (why == BlowUp::None && !st.converged) why = BlowUp::NotConverged;
  if (why == BlowUp::None) why = check_state(s, x);
  if (why != BlowUp::None) {
    st.converged = false;
    if (last_try) {  // otherwise the caller retries with smaller substeps
      s.blown_up = true;
      s.blowup = why;
    }
    return st;
  }
  if (has_contact()) contact_report(x, s);
  s.v = (x - s.x) / h;
  s.x.swap(x);
  if (m_.angular) s.grip_angle = psi_ref_;  // commit() takes off what the grip slipped
  // the damping moments of the two joints next to the moving grip, part of its load
  for (int k = 0; k < 2; ++k) {
    const int j = m_.n - 1 + k;
    s.grip_viscous[k] = j > 0 && m_.has_joint(j) ? law(s, j).damping / h * (joint_angle(s, j) - theta0_[j]) : 0.0;
  }
  commit(s);
  if (mode == EndMode::Motor) {
    const double slip = s.x[gx] - motor_x0_ - h * command;
    s.motor_force = -c.gripper.max_force * huber_d1(slip, kMotorSmoothing);
  }
  s.at_limit = limit;
  s.time += h;
  ++s.substeps;
  return st;
}

// commits plastic flow at the converged angles (only joints that left their elastic range)
void WireSolver::commit(WireState& s) const {
  const double r = m_.section.radius;
  for (int j = 0; j <= m_.n; ++j) {
    if (!m_.has_joint(j)) continue;
    JointPlastic& p = s.plastic[j];
    double* ep = s.eps_p.data() + static_cast<size_t>(j) * m_.section.state_size();
    double phi = 0;
    const JointLaw lw = law(s, j);
    const double theta = joint_angle(s, j);
    const SectionResponse resp = evaluate_joint(m_.section, lw, ep, p.cache, theta, &phi);
    const double kappa = phi / lw.length;
    if (j == m_.n && m_.angular) {
      // the grip's axis lags its target by the slip beyond the spring's saturated deflection
      const double d = theta - phi, dmax = lw.grip_limit / lw.grip;
      s.grip_angle -= d - std::clamp(d, -dmax, dmax);
    }
    p.flowing = kappa < p.cache.lo || kappa > p.cache.hi;
    if (p.flowing) {
      p.cache = m_.section.commit(ep, kappa, p.cache.axial);
      p.rest = m_.law(j).length * m_.section.rest_curvature(p.cache);
    }
    // axial coupling: the next substep's sections are in equilibrium with the axial force here
    if (m_.section.axial) p.cache = m_.section.with_axial(ep, p.cache, joint_axial_force(s.x, j));
    p.peak_strain = std::max(p.peak_strain, r * std::abs(kappa));
    p.peak_moment = std::max(p.peak_moment, std::abs(resp.moment));
  }
}

// a converged point the model cannot represent: axial yield, a wrapped angle, a crossing
BlowUp WireSolver::check_state(const WireState& s0, const Eigen::VectorXd& x) const {
  const int n = m_.n;
  for (int sidx = 0; sidx < n; ++sidx) {
    const double L = (node(x, sidx + 1) - node(x, sidx)).norm();
    if (std::abs(L / m_.l - 1.0) > m_.max_axial_strain) return BlowUp::Stretch;
  }
  WireState probe;
  probe.x = x;
  probe.grip_angle = m_.angular ? psi_ref_ : 0.0;
  for (int j = 0; j <= n; ++j) {
    if (!m_.has_joint(j) && (j == 0 || j == n)) continue;
    const double th = joint_angle(probe, j), th0 = joint_angle(s0, j);
    if (std::abs(th) > 0.9 * kPi || std::abs(th - th0) > 0.5 * kPi) return BlowUp::Wrap;
  }
  // segments crossing: sweep over segments sorted by their lowest x
  std::vector<std::pair<double, int>>& order = order_;
  order.resize(n);
  for (int i = 0; i < n; ++i) order[i] = {std::min(x[2 * i], x[2 * i + 2]), i};
  std::sort(order.begin(), order.end());
  auto cross = [](const Vector2d& p, const Vector2d& q, const Vector2d& a, const Vector2d& b) {
    auto orient = [](const Vector2d& u, const Vector2d& v, const Vector2d& w) {
      return (v.x() - u.x()) * (w.y() - u.y()) - (v.y() - u.y()) * (w.x() - u.x());
    };
    const double d1 = orient(a, b, p), d2 = orient(a, b, q), d3 = orient(p, q, a), d4 = orient(p, q, b);
    return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0)) && d1 != 0 && d2 != 0 && d3 != 0 && d4 != 0;
  };
  for (int a = 0; a < n; ++a) {
    const int i = order[a].second;
    const double xmax_i = std::max(x[2 * i], x[2 * i + 2]);
    for (int b = a + 1; b < n && order[b].first <= xmax_i; ++b) {
      const int k = order[b].second;
      if (std::abs(i - k) < 2) continue;  // neighbours share a node
      if (cross(node(x, i), node(x, i + 1), node(x, k), node(x, k + 1))) return BlowUp::Crossing;
    }
  }
  return BlowUp::None;
}

// one step from x along the eigenvector of the most negative eigenvalue of the (unshifted)
// Hessian in Hbase_, found by inverse iteration on a shifted factor. The side is chosen
// deterministically: the one that moves the wire's nodes down on average (-y, the side gravity
// takes), or, for a direction with no vertical part, the one whose first nonzero component is
// negative.
bool WireSolver::negative_curvature_step(Eigen::VectorXd& x, double E) {
  const int N = m_.num_dofs();
  double dmax = 0;
  for (int d = 0; d < N; ++d) dmax = std::max(dmax, Hbase_.at(d, d));
  // the smallest shift (in decades) that makes the Hessian definite
  double shift = 1e-8 * dmax;
  bool factored = false;
  for (; shift <= 1e3 * dmax; shift *= 10) {
    H_ = Hbase_;
    for (int d = 0; d < N; ++d)
      if (!fixed_[d]) H_.at(d, d) += shift;
    if ((factored = H_.factorize())) break;
  }
  if (!factored) return false;
  // inverse iteration from a deterministic start: a downward bow of the free lateral dofs
  v_.setZero(N);
  for (int i = 0; i <= m_.n; ++i) v_[2 * i + 1] = -std::sin(kPi * (i + 0.5) / (m_.n + 1)) - 0.1 * i / (m_.n + 1);
  for (int d = 0; d < N; ++d)
    if (fixed_[d]) v_[d] = 0;
  if (v_.norm() == 0) v_.setConstant(1.0);
  for (int it = 0; it < 40; ++it) {
    v_.normalize();
    H_.solve(v_.data());
    for (int d = 0; d < N; ++d)
      if (fixed_[d]) v_[d] = 0;
    if (!v_.allFinite() || v_.norm() == 0) return false;
  }
  v_.normalize();
  // Rayleigh quotient with the unshifted Hessian
  w_.setZero(N);
  Hbase_.multiply(v_.data(), w_.data());
  const double q = v_.dot(w_);
  if (!(q < 0)) return false;
  // the side: downhill where the gradient matters at the first trial step (a point that is not
  // stationary), otherwise the deterministic rule above
  const double t0 = 1e-3 * m_.l, gv = g_.dot(v_);
  double sign = 1.0;
  if (std::abs(gv) > 0.5 * t0 * std::abs(q)) {
    sign = gv > 0 ? -1.0 : 1.0;
  } else {
    double down = 0;
    for (int i = 0; i <= m_.n; ++i) down += v_[2 * i + 1];
    sign = down < 0 ? 1.0 : -1.0;
    if (down == 0)
      for (int d = 0; d < N; ++d)
        if (v_[d] != 0) {
          sign = v_[d] < 0 ? 1.0 : -1.0;
          break;
        }
  }
  v_ *= sign;
  // step length: from 1e-3 segment lengths, doubled while the energy falls, at most 16 segments
  double best_t = 0, best_E = E, t_max = 16 * m_.l;
  if (has_contact()) {
    w_ = t_max * v_;
    t_max *= step_bound(x, w_);
  }
  for (double t = t0; t <= t_max; t *= 2) {
    trial_ = x + t * v_;
    const double Et = evaluate(trial_, false);
    if (!(Et < best_E)) {
      if (best_t > 0) break;
      continue;
    }
    best_E = Et;
    best_t = t;
  }
  if (best_t == 0) return false;
  x += best_t * v_;
  return true;
}

SolveStats WireSolver::step(WireState& s, double command) {
  SolveStats st;
  const int k = m_.cfg.sim.substeps;
  const double h = m_.cfg.sim.dt / k;
  for (int i = 0; i < k && !s.blown_up; ++i) st = substep(s, h, command);
  return st;
}

GripLoad WireSolver::grip_load(const WireState& s) const {
  GripLoad out;
  const int n = m_.n;
  // segment n-1 pulls on node n
  const Vector2d e = node(s.x, n) - node(s.x, n - 1);
  const double L = e.norm();
  Vector2d f_node = -m_.k_axial * (L - m_.l) * e / L;  // force of the wire on node n
  // bending moments of joints n-1 and n act on node n through the angle gradients
  Vector2d ga, gb;
  Matrix2d Ha, Hb;
  if (n >= 2) {
    phi_derivatives(e, gb, Hb);
    f_node -= (joint_moment(s, n - 1) + s.grip_viscous[0]) * gb;  // d theta_{n-1} / d p_n = g_phi(b)
  }
  if (m_.has_joint_b) {
    phi_derivatives(e, ga, Ha);
    const double moment = joint_moment(s, n) + s.grip_viscous[1];  // the material's and the damping's
    f_node -= moment * (-ga);                                       // theta_n = -phi(e)
    out.torque = -moment;
  }
  out.force = f_node;
  out.motor_force = m_.scene.end_mode == EndMode::Motor ? s.motor_force : -f_node.x();
  return out;
}

}  // namespace ductile
