// ductile — the wire's material law, in one place.
//
// The wire is a chain of rigid segments of length l. Each joint between two segments is a lumped
// elastoplastic hinge standing for one segment length of wire (half a segment at a grip):
//
//   bending stiffness   k   = E I / l_j            I   = pi r^4 / 4      (N m / rad)
//   yield moment        M_y = sigma_y * Z_p        Z_p = 4 r^3 / 3       (N m, full plastic moment)
//   hardening           k_h = H I / l_j            (N m / rad of plastic rotation)
//   damping             c   = t_d * k              (N m s / rad, Kelvin-Voigt)
//
// with l_j = l for an inner joint and l / 2 at a grip. The state of a joint is its rest angle
// theta_bar (plastic rotation) and its accumulated plastic rotation alpha. The moment is
// M = k (theta - theta_bar); while |M| < M_y + k_h alpha the joint is elastic, beyond it the rest
// angle drifts (associative flow, linear isotropic hardening) so that |M| = M_y + k_h alpha.
//
// The implicit solver needs the law as an incremental potential psi(theta) given the state at the
// start of the step (variational constitutive update): psi' is the returned moment and psi'' the
// consistent tangent k k_h / (k + k_h) while flowing.
#pragma once

#include <cmath>

#include "core/config.hpp"

namespace ductile {

constexpr double kPi = 3.14159265358979323846;

/// Cross-section of a solid round wire.
struct Section {
  double area = 0;             ///< m^2, pi r^2
  double second_moment = 0;    ///< m^4, I = pi r^4 / 4
  double plastic_modulus = 0;  ///< m^3, Z_p = 4 r^3 / 3
};

inline Section round_section(double r) { return {kPi * r * r, kPi * r * r * r * r / 4.0, 4.0 * r * r * r / 3.0}; }

/// Constants of one elastoplastic joint.
struct JointLaw {
  double k = 0;    ///< N m/rad, elastic stiffness
  double m_y = 0;  ///< N m, initial yield moment
  double k_h = 0;  ///< N m/rad, isotropic hardening per radian of plastic rotation
  double c = 0;    ///< N m s/rad, viscous damping
};

/// Plastic state of one joint.
struct JointPlastic {
  double rest = 0;   ///< rad, rest angle theta_bar (the permanent bend)
  double alpha = 0;  ///< rad, accumulated plastic rotation (drives hardening)
};

/// Incremental response of a joint at trial angle theta.
struct JointResponse {
  double energy = 0;   ///< J, incremental potential psi(theta)
  double moment = 0;   ///< N m, psi'(theta)
  double tangent = 0;  ///< N m/rad, psi''(theta)
  double dgamma = 0;   ///< rad, plastic increment (>= 0) the step would take
};

/// Inner joint of a wire, per unit of segment length `l_joint` (l, or l/2 at a grip).
inline JointLaw wire_joint(const Config& c, double l_joint) {
  const Section s = round_section(c.wire.radius);
  JointLaw j;
  j.k = c.material.youngs_modulus * s.second_moment / l_joint;
  j.m_y = c.material.yield_stress * s.plastic_modulus;
  j.k_h = c.material.hardening_modulus * s.second_moment / l_joint;
  j.c = c.material.damping * j.k;
  return j;
}

/// A grip: the elastic grip spring in series with the half segment of wire it holds.
/// The series pair is again an elastoplastic joint, with stiffness k_g k_w / (k_g + k_w).
inline JointLaw grip_joint(const Config& c, double segment_length, double grip_stiffness) {
  JointLaw j = wire_joint(c, segment_length / 2.0);
  const double kw = j.k;
  j.k = std::isinf(grip_stiffness) ? kw : grip_stiffness * kw / (grip_stiffness + kw);
  j.c = c.grip.damping + c.material.damping * j.k;
  return j;
}

/// Evaluates the incremental elastoplastic potential (return mapping) at angle theta.
inline JointResponse evaluate_joint(const JointLaw& law, const JointPlastic& st, double theta) {
  JointResponse r;
  if (law.k <= 0) return r;
  const double d = theta - st.rest;
  const double limit = law.m_y + law.k_h * st.alpha;
  const double trial = law.k * std::abs(d);
  if (trial <= limit) {
    r.energy = 0.5 * law.k * d * d;
    r.moment = law.k * d;
    r.tangent = law.k;
    return r;
  }
  // plastic flow: minimise over dgamma >= 0 of
  //   k/2 (|d| - dgamma)^2 + m_y dgamma + k_h/2 ((alpha + dgamma)^2 - alpha^2)
  const double dg = (trial - limit) / (law.k + law.k_h);
  const double e = std::abs(d) - dg;
  const double sgn = d > 0 ? 1.0 : -1.0;
  r.dgamma = dg;
  r.energy = 0.5 * law.k * e * e + law.m_y * dg + 0.5 * law.k_h * (2.0 * st.alpha * dg + dg * dg);
  r.moment = sgn * law.k * e;
  r.tangent = law.k * law.k_h / (law.k + law.k_h);
  return r;
}

/// Commits the plastic increment of a converged step.
inline void commit_joint(const JointLaw& law, JointPlastic& st, double theta) {
  const JointResponse r = evaluate_joint(law, st, theta);
  if (r.dgamma > 0) {
    st.rest += (theta > st.rest ? 1.0 : -1.0) * r.dgamma;
    st.alpha += r.dgamma;
  }
}

}  // namespace ductile
