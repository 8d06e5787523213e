// ductile — contact checks of `ductile verify`: the wire against pins, with beam theory, the
// capstan relation and a tunnelling test. The theory column comes from closed forms written here;
// the gaps of the no-penetration bounds are measured by Box2D's b2Distance, not by the solver.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/verify/verify.hpp"
#include "core/verify/verify_theory.hpp"
#include "core/model/wire.hpp"

namespace ductile {
namespace {

using namespace verify_theory;  // finish, finish_bound, kPiT, kNaN, theory_EI, theory_Me

// the wire's height at abscissa x, interpolated between its nodes
double height_at(const WireState& s, double x) {
  const int nodes = static_cast<int>(s.x.size() / 2);
  for (int i = 0; i + 1 < nodes; ++i) {
    const double x0 = s.x[2 * i], x1 = s.x[2 * i + 2];
    if ((x0 - x) * (x1 - x) <= 0 && x0 != x1) {
      const double f = (x - x0) / (x1 - x0);
      return (1 - f) * s.x[2 * i + 1] + f * s.x[2 * i + 3];
    }
  }
  return kNaN;
}

// the straight wire's nodes
Eigen::VectorXd straight(const WireModel& m) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(m.num_dofs());
  for (int i = 0; i <= m.n; ++i) x[2 * i] = i * m.l;
  return x;
}

// the smallest gap to any obstacle, by Box2D's narrow phase and by the solver's exact gaps
void track_gaps(const WireSolver& solver, const WireState& s, double& box2d, double& exact) {
  const ContactWorld* w = solver.contact_world();
  for (int k = 0; w && k < w->size(); ++k) {
    box2d = std::min(box2d, w->box2d_wire_gap(s.x, solver.model().cfg.wire.radius, k));
    exact = std::min(exact, s.contacts.empty() ? exact : s.contacts[k].gap);
  }
}

// a quasi-static substep: 1 s makes the wire's inertia negligible
bool quasi_static_substep(WireSolver& solver, WireState& s, double command) {
  solver.substep(s, 1.0, command);
  return !s.blown_up;
}

}  // namespace

Check check_three_point_bending(const Config& base) {
  Check c{"contact: three-point bending stiffness F / delta", "N/m"};
  c.tolerance = 0.05;
  Config cfg = base;
  const double L = cfg.wire.length, r = cfg.wire.radius, R = 0.01 * L, g0 = 3 * cfg.scene.contact_distance;
  const double a = 0.1 * L, S = L - 2 * a;  // supports at a and L - a
  const double rho = R + r + g0;
  cfg.scene = SceneDef{};
  cfg.scene.contact_distance = base.scene.contact_distance;
  cfg.scene.contact_stiffness = base.scene.contact_stiffness;
  cfg.scene.pins = {a, -rho, R, 0.0, L - a, -rho, R, 0.0, 0.5 * L, rho, R, 0.0};
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.hold_start = false;  // the wire lies on the supports alone
  sc.gravity = false;
  WireSolver solver(WireModel::build(cfg, sc));
  const WireModel& m = solver.model();
  WireState s = solver.state_at(straight(m));
  const double EI = theory_EI(cfg);
  // mid-span moment F S / 4 at most half the first yield, deflection at most 0.5 % of the span
  // (small deflections: the wire's slide over the supports and its stretch stay negligible)
  const double F = std::min(2.0 * theory_Me(cfg) / S, 48.0 * EI * 0.005 * S / (S * S * S));
  const double delta = F * S * S * S / (48.0 * EI);
  const int steps = 200;  // the pusher moves 2.5 um a substep, less than the barrier's gap
  double box2d = 1e300, exact = 1e300;
  for (int k = 1; k <= steps && !s.blown_up; ++k) {
    solver.set_obstacle_offset(2, {0.0, -(2.0 * g0 + delta) * k / steps});
    quasi_static_substep(solver, s, 0.0);
    track_gaps(solver, s, box2d, exact);
  }
  const double force = s.blown_up || s.contacts.size() < 3 ? kNaN : s.contacts[2].total().y();
  const double d = 0.5 * (height_at(s, a) + height_at(s, L - a)) - height_at(s, 0.5 * L);
  c.model = force / d;
  c.theory = 48.0 * EI / (S * S * S);
  c.detail = "free wire on two frictionless pins " + format_number(S) +
             " m apart, pushed at mid-span by a third to F = " + format_number(force) + " N ; theory 48 E I / S^3";
  return finish(c);
}

std::vector<Check> check_pin_reaction(const Config& base) {
  Check c{"contact: pin under a loaded cantilever, reaction", "N"};
  c.tolerance = 0.01;
  Config cfg = base;
  const double L = cfg.wire.length, r = cfg.wire.radius, R = 0.01 * L, g0 = 3 * cfg.scene.contact_distance;
  const double a = 0.75 * L;
  cfg.scene = SceneDef{};
  cfg.scene.contact_distance = base.scene.contact_distance;
  cfg.scene.contact_stiffness = base.scene.contact_stiffness;
  cfg.scene.pins = {a, -(R + r + g0), R, 0.0};
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.grip_a_stiffness = std::numeric_limits<double>::infinity();  // clamped
  sc.gravity = false;
  const double EI = theory_EI(cfg);
  // the largest moment P (L - a) at most half the first yield, the free tip deflection at most L / 10
  const double P = std::min(0.5 * theory_Me(cfg) / (L - a), 0.1 * L * 3.0 * EI / (L * L * L));
  WireState s;
  double box2d = 1e300, exact = 1e300;
  const int levels = 10;
  for (int k = 1; k <= levels; ++k) {  // the load in steps; the state carries over
    sc.tip_load = {0.0, -P * k / levels};
    WireSolver solver(WireModel::build(cfg, sc));
    if (k == 1) s = solver.state_at(straight(solver.model()));
    for (int i = 0; i < 3 && quasi_static_substep(solver, s, 0.0); ++i) track_gaps(solver, s, box2d, exact);
    if (s.blown_up) break;
  }
  const double w_a = -height_at(s, a);  // deflection at the pin, down positive
  c.model = s.blown_up || s.contacts.empty() ? kNaN : -s.contacts[0].total().y();
  // superposition on the cantilever: deflection at a from P at L, less the one from R at a
  c.theory = 3.0 * EI / (a * a * a) * (P * a * a * (3 * L - a) / (6 * EI) - w_a);
  c.detail = "clamped, tip load " + format_number(P) + " N, pin at " + format_number(a / L) +
             " L; theory 3 E I / a^3 (P a^2 (3 L - a) / (6 E I) - w_a), w_a the deflection at the pin (" +
             format_number(w_a) + " m)";
  Check p{"contact: no penetration, pin under a cantilever", "m"};
  p.model = std::min(box2d, exact);
  p.theory = -0.01 * r;
  p.detail = "smallest gap over every substep, Box2D's b2Distance " + format_number(box2d) + " m and exact " +
             format_number(exact) + " m; bound -1 % of the wire's radius";
  return {finish(c), finish_bound(p)};
}

Check check_capstan(const Config& base) {
  Check c{"contact: capstan, wire pulled over a pin", "-"};
  c.tolerance = 0.05;
  // a thin elastic wire (the thin-wire limit): 0.1 mm across, yield far above the bending stress
  Config cfg = base;
  cfg.wire.radius = 5e-5;
  cfg.wire.length = 0.05;
  cfg.wire.segments_per_metre = 4000;
  cfg.material.yield_stress = 1e10;
  cfg.material.hardening = "perfect";
  const double mu = 0.3, R = 0.01, T_in = 2.0, r = cfg.wire.radius;
  const double g0 = 3 * cfg.scene.contact_distance, rho = R + r + g0;
  cfg.scene = SceneDef{};
  cfg.scene.contact_distance = base.scene.contact_distance;
  cfg.scene.contact_stiffness = base.scene.contact_stiffness;
  cfg.scene.friction_speed = 1e-6;  // 1 um of smoothing at 1 s substeps, against 0.2 mm of slip
  cfg.scene.pins = {0.0, 0.0, R, mu};
  WireScene sc;
  sc.end_mode = EndMode::Kinematic;  // node n pulled along +x at the height of the pin's top
  sc.grip_b_stiffness = 0.0;         // a free hinge
  sc.hold_start = false;             // node 0 hangs from the pin under the load T_in
  sc.start_load = {0.0, -T_in};
  sc.gravity = false;
  // the pin 5 cm below the grips' line, clear of the straight wire that the scene is checked on
  const double yc = -0.05;
  cfg.scene.pins = {0.0, yc, R, mu};
  const WireModel m = WireModel::build(cfg, sc);
  WireSolver solver(m);
  // the wire wrapped a quarter turn: up the pin's left side, over its top, then to the right
  const double Lv = 0.015, arc = 0.5 * kPiT * rho;
  Eigen::VectorXd x(m.num_dofs());
  for (int i = 0; i <= m.n; ++i) {
    const double u = i * m.l;
    double px, py;
    if (u < Lv) {
      px = -rho, py = yc - (Lv - u);
    } else if (u < Lv + arc) {
      const double th = kPiT - (u - Lv) / rho;
      px = rho * std::cos(th), py = yc + rho * std::sin(th);
    } else {
      px = u - Lv - arc, py = yc + rho;
    }
    x[2 * i] = px;
    x[2 * i + 1] = py;
  }
  WireState s = solver.state_at(x);
  const double x_grip = x[2 * m.n];
  const int settle_steps = 5, pull_steps = 50;
  const double pull = 2e-4;  // m per substep
  double sum = 0;
  int count = 0;
  for (int k = 0; k < settle_steps + pull_steps && !s.blown_up; ++k) {
    quasi_static_substep(solver, s, x_grip + pull * std::max(0, k - settle_steps + 1));
    if (k >= settle_steps + pull_steps / 2) {
      sum += solver.grip_load(s).force.norm();
      ++count;
    }
  }
  const double lambda = std::sqrt(theory_EI(cfg) / T_in);
  c.model = s.blown_up || count == 0 ? kNaN : sum / count / T_in;
  c.theory = std::exp(mu * 0.5 * kPiT);
  c.detail = "wrap pi/2, mu " + format_number(mu) +
             ", pulled 10 mm at 0.2 mm a substep, T_out / T_in averaged over "
             "the last 5 mm; theory exp(mu phi), no bending correction: to first order in lambda / R = " +
             format_number(lambda / R) +
             " (lambda = sqrt(E I / T)) the end forces' friction and the shorter contact "
             "arc cancel";
  return finish(c);
}

Check check_tunnelling(const Config& base) {
  Check c{"contact: no tunnelling through a thin pin", "m"};
  Config cfg = base;
  const double L = cfg.wire.length, r = cfg.wire.radius, R = 1e-4, drop = 0.02 * L;
  const double xp = 0.9 * L, yp = -(R + r + drop);
  cfg.scene = SceneDef{};
  cfg.scene.contact_distance = base.scene.contact_distance;
  cfg.scene.contact_stiffness = base.scene.contact_stiffness;
  cfg.scene.pins = {xp, yp, R, 0.0};
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.grip_a_stiffness = std::numeric_limits<double>::infinity();
  sc.gravity = false;
  const double EI = theory_EI(cfg);
  // a tip load whose static deflection at the pin is 5 times the drop onto it
  const double P = 5.0 * drop * 6.0 * EI / (xp * xp * (3 * L - xp));
  sc.tip_load = {0.0, -P};
  WireSolver solver(WireModel::build(cfg, sc));
  WireState s = solver.state_at(straight(solver.model()));
  double box2d = 1e300, exact = 1e300, lowest_side = 1e300;
  for (int k = 0; k < 25 && !s.blown_up; ++k) {
    solver.step(s, 0.0);  // sim.dt steps with the wire's inertia: one step swings it onto the pin
    track_gaps(solver, s, box2d, exact);
    lowest_side = std::min(lowest_side, height_at(s, xp) - yp);
  }
  c.model = s.blown_up ? kNaN : std::min(box2d, exact);
  if (lowest_side < 0) c.model = lowest_side;  // the wire is on the far side of the pin: a tunnel
  c.theory = -0.01 * r;
  c.detail = "clamped, a tip load at once whose static deflection at the pin is 5 x the " + format_number(drop) +
             " m drop onto a " + format_number(2 * R) + " m pin, " + format_number(cfg.sim.dt) +
             " s steps; smallest gap (Box2D " + format_number(box2d) + " m), bound -1 % of r";
  return finish_bound(c);
}

// the relative displacement of the tips of a U (two straight legs of length b joined by a
// half circle of radius R) under a pair of forces P pinching them, by Castigliano's theorem: the
// moment at a point is P times its distance from the tips along the legs, M = P x, so
// delta / P = (1 / EI) [2 b^3 / 3 + R (pi b^2 + 4 b R + pi R^2 / 2)]
double hairpin_compliance(double EI, double b, double R) {
  return (2 * b * b * b / 3 + R * (kPiT * b * b + 4 * b * R + kPiT * R * R / 2)) / EI;
}

Check check_self_contact(const Config& base) {
  Check c{"self-contact: a hairpin pressed shut, contact force", "N"};
  c.tolerance = 0.02;
  // an elastic wire formed into a hairpin: a leg clamped at the origin along +x, a half circle of
  // radius R = 3 r, and a leg back above the first, its tip over the clamp; a tip load presses the
  // legs together, twice the load that closes them, frictionless. Once the tips touch, the wire
  // carries what closing them takes, P_close = delta / c (the hairpin's compliance c, delta the
  // tip's measured travel), and the contact the rest: C = P - delta / c
  Config cfg = base;
  const double r = cfg.wire.radius, R = 3 * r, b = 100 * r, L = 2 * b + kPiT * R;
  cfg.material.yield_stress = 1e10;  // elastic: the theory is the linear beam's
  cfg.material.hardening = "perfect";
  cfg.wire.length = L;
  cfg.wire.segments_per_metre = 24 / (kPiT * R);  // 24 segments on the half circle
  cfg.scene = SceneDef{};
  cfg.scene.contact_distance = base.scene.contact_distance;
  cfg.scene.contact_stiffness = base.scene.contact_stiffness;
  cfg.scene.self_contact = true;
  cfg.scene.self_friction = 0.0;
  // the rest curvature: 1 / R on the half circle, 0 on the legs, averaged over each point's cell
  // (the linear interpolation between the points then turns by exactly pi)
  const int N = 1000;
  const double h = L / (N - 1);
  cfg.wire.rest_curvature.assign(N, 0.0);
  for (int i = 0; i < N; ++i) {
    const double lo = std::max(i * h - h / 2, b), hi = std::min(i * h + h / 2, b + kPiT * R);
    if (hi > lo) cfg.wire.rest_curvature[i] = (hi - lo) / h / R;
  }
  const double EI = theory_EI(cfg), comp = hairpin_compliance(EI, b, R);
  const double P = 2 * (2 * R - 2 * r) / comp;  // twice the load that closes the legs to touching
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.grip_a_stiffness = std::numeric_limits<double>::infinity();  // clamped
  sc.gravity = false;
  WireState s;
  double y0 = kNaN;
  const int levels = 20;
  try {
    for (int k = 0; k <= levels; ++k) {  // the load in steps; the state carries over
      sc.tip_load = {0.0, -P * k / levels};
      WireSolver solver(WireModel::build(cfg, sc));
      if (k == 0) s = solver.initial_state();
      for (int i = 0; i < 4 && quasi_static_substep(solver, s, 0.0); ++i) {
      }
      if (s.blown_up) break;
      if (k == 0) y0 = s.x[s.x.size() - 1];
    }
  } catch (const std::exception&) {
    s.blown_up = true;
  }
  const bool ok = !s.blown_up && s.x.size() > 0 && std::isfinite(y0);
  const double delta = ok ? y0 - s.x[s.x.size() - 1] : kNaN;  // the tip's travel towards the clamped leg
  c.model = ok ? s.self_contact.force : kNaN;
  c.theory = P - delta / comp;
  c.detail = "an elastic hairpin (legs " + format_number(b) + " m, half circle of radius " + format_number(R) +
             " m) clamped by one leg, tip load " + format_number(P) + " N on the other, frictionless; theory P - delta / c, c = " +
             format_number(comp) + " m/N by Castigliano, delta the tip's travel (" + format_number(delta) + " m)";
  return finish(c);
}

std::vector<Check> contact_checks(const Config& cfg) {
  std::vector<Check> out = {check_three_point_bending(cfg), check_self_contact(cfg)};
  for (Check& c : check_pin_reaction(cfg)) out.push_back(c);
  out.push_back(check_capstan(cfg));
  out.push_back(check_tunnelling(cfg));
  return out;
}

}  // namespace ductile
