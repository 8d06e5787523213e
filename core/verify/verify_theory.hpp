// ductile — what the checks of `ductile verify` share (verify.cpp, verify_contact.cpp): the
// theory's closed forms of a solid round section, written apart from the model, and how a
// model-vs-theory row is scored.
#pragma once

#include <cmath>
#include <limits>

#include "core/util/config.hpp"
#include "core/verify/verify.hpp"

namespace ductile::verify_theory {

inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
inline constexpr double kPiT = 3.14159265358979323846;  // the theory's own pi

/// Relative error against the theory, pass within the tolerance.
inline Check finish(Check c) {
  c.relative_error = c.model == c.theory ? 0.0 : std::abs(c.model - c.theory) / std::abs(c.theory);
  c.pass = std::isfinite(c.relative_error) && c.relative_error <= c.tolerance;
  return c;
}
/// A one-sided check: the model must not fall below the theory's bound.
inline Check finish_bound(Check c) {
  c.tolerance = 0;
  c.relative_error = c.model >= c.theory ? 0.0 : (c.theory - c.model) / std::abs(c.theory);
  c.pass = std::isfinite(c.model) && c.model >= c.theory;
  return c;
}

inline double theory_EI(const Config& cfg) {
  const double r = cfg.wire.radius;
  return cfg.material.youngs_modulus * kPiT * r * r * r * r / 4.0;
}
inline double theory_Me(const Config& cfg) {
  const double r = cfg.wire.radius;
  return cfg.material.yield_stress * kPiT * r * r * r / 4.0;
}
inline double theory_kappa_e(const Config& cfg) {
  return cfg.material.yield_stress / (cfg.material.youngs_modulus * cfg.wire.radius);
}

}  // namespace ductile::verify_theory
