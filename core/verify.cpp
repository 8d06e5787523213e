#include "core/verify.hpp"

#include <cmath>
#include <limits>

#include "core/curvature.hpp"
#include "core/material.hpp"
#include "core/wire.hpp"

namespace ductile {
namespace {

Check finish(Check c) {
  c.relative_error = std::abs(c.model - c.theory) / std::abs(c.theory);
  c.pass = std::isfinite(c.relative_error) && c.relative_error <= c.tolerance;
  return c;
}

double bending_stiffness(const Config& cfg) {
  return cfg.material.youngs_modulus * round_section(cfg.wire.radius).second_moment;
}

// static equilibrium under the current load: long substeps make inertia negligible
bool settle(WireSolver& solver, WireState& s, double command, int substeps = 4) {
  for (int k = 0; k < substeps; ++k) {
    solver.substep(s, 1.0, command);
    if (s.blown_up) return false;
  }
  return true;
}

WireScene cantilever(const Config&) {
  WireScene sc;
  sc.end_mode = EndMode::Free;
  sc.grip_a_stiffness = std::numeric_limits<double>::infinity();  // clamped
  sc.gravity = false;
  return sc;
}

}  // namespace

double buckling_load(double EI, double L, double k) {
  if (k <= 0) return kPi * kPi * EI / (L * L);
  const double beta = k * L / EI;
  // f(u) = tan(u/2) + u / beta has one root in (pi, 2 pi)
  double lo = kPi + 1e-12, hi = 2 * kPi - 1e-12;
  auto f = [&](double u) { return std::sin(u / 2) / std::cos(u / 2) + u / beta; };
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (f(mid) > 0 ? hi : lo) = mid;
  }
  const double u = 0.5 * (lo + hi);
  return u * u * EI / (L * L);
}

Check check_cantilever_elastic(const Config& cfg) {
  Check c{"elastic cantilever tip deflection", "m"};
  c.tolerance = 0.10;
  const double L = cfg.wire.length, EI = bending_stiffness(cfg);
  const double my = cfg.material.yield_stress * round_section(cfg.wire.radius).plastic_modulus;
  const double P = 0.02 * my / L;  // 2 % of the load that yields the root
  WireScene sc = cantilever(cfg);
  sc.tip_load = {0.0, -P};
  WireSolver solver(WireModel::build(cfg, sc));
  WireState s = solver.initial_state();
  settle(solver, s, 0.0);
  const int n = solver.model().n;
  c.model = s.blown_up ? std::numeric_limits<double>::quiet_NaN() : -s.x[2 * n + 1];
  c.theory = P * L * L * L / (3 * EI);
  c.detail = "clamped-free, tip load P = " + std::to_string(P) + " N, no gravity; theory P L^3 / (3 E I)";
  return finish(c);
}

Check check_buckling(const Config& cfg) {
  Check c{"buckling load between the grips", "N"};
  c.tolerance = 0.15;
  const double L = cfg.wire.length, EI = bending_stiffness(cfg);
  c.theory = buckling_load(EI, L, cfg.grip.stiffness);
  WireScene sc;
  sc.end_mode = EndMode::Kinematic;
  WireSolver solver(WireModel::build(cfg, sc));
  WireState s = solver.initial_state();
  const double EA = cfg.material.youngs_modulus * round_section(cfg.wire.radius).area;
  // push far enough to compress the straight wire to 4 x P_cr and to buckle it
  const double push = 4.0 * c.theory * L / EA + 1e-4 * L;
  const int steps = 400;
  double peak = 0;
  for (int k = 1; k <= steps && !s.blown_up; ++k) {
    const double target = L - push * k / steps;
    solver.substep(s, cfg.sim.dt / cfg.sim.substeps, target);
    if (s.blown_up) break;
    peak = std::max(peak, solver.grip_load(s).force.x());
  }
  c.model = s.blown_up ? std::numeric_limits<double>::quiet_NaN() : peak;
  c.detail = "grip pushed in by " + std::to_string(push * 1e3) +
             " mm; peak axial force vs buckling load for grip stiffness " + std::to_string(cfg.grip.stiffness) +
             " N m/rad";
  return finish(c);
}

Check check_limit_load(const Config& cfg) {
  Check c{"plastic limit load of a cantilever", "N"};
  c.tolerance = 0.10;
  Config pc = cfg;
  pc.material.hardening_modulus = 0;  // the theory assumes perfect plasticity
  const double L = pc.wire.length, EI = bending_stiffness(pc);
  const double my = pc.material.yield_stress * round_section(pc.wire.radius).plastic_modulus;
  c.theory = my / L;
  WireScene sc = cantilever(pc);
  WireModel model = WireModel::build(pc, sc);
  WireState s;
  c.model = std::numeric_limits<double>::quiet_NaN();
  // ramp the load; a plastic hinge has formed when the tip's incremental compliance exceeds ten
  // times the elastic one, L^3 / (3 E I)
  const double df = 0.0025, compliance = L * L * L / (3 * EI);
  double prev_tip = 0, prev_P = 0;
  for (double f = 0.5; f <= 2.0; f += df) {
    const double P = f * c.theory;
    model.scene.tip_load = {0.0, -P};
    WireSolver solver(model);
    if (s.x.size() == 0) s = solver.initial_state();
    if (!settle(solver, s, 0.0, 2)) break;
    const double tip = -s.x[2 * model.n + 1];
    if (prev_P > 0 && (tip - prev_tip) / (P - prev_P) > 10 * compliance) {
      c.model = P;
      break;
    }
    prev_tip = tip;
    prev_P = P;
  }
  c.detail =
      "clamped-free, tip load ramped in 0.25 % steps of M_y / L until the tip compliance jumps "
      "tenfold; no gravity, no hardening";
  return finish(c);
}

Check check_circle_curvature(const Config& cfg) {
  Check c{"curvature of points on a circle", "1/m"};
  c.tolerance = 1e-9;
  const int N = cfg.task.tracked_points;
  const int sides = 2 * (N - 1);  // the points span half a circle
  const double R = cfg.wire.length / kPi;
  Eigen::MatrixXd q(N, 2);
  for (int i = 0; i < N; ++i) {
    const double a = 2 * kPi * i / sides;
    q(i, 0) = R * std::cos(a);
    q(i, 1) = R * std::sin(a);
  }
  const auto k = discrete_curvature(q);
  double worst = k.front();
  c.theory = 1.0 / (R * std::cos(kPi / sides));
  for (double v : k)
    if (std::abs(v - c.theory) >= std::abs(worst - c.theory)) worst = v;
  c.model = worst;
  c.detail = std::to_string(N) + " vertices of a regular " + std::to_string(sides) + "-gon of radius " +
             std::to_string(R) + " m; worst point";
  return finish(c);
}

std::vector<Check> run_checks(const Config& cfg) {
  return {check_cantilever_elastic(cfg), check_buckling(cfg), check_limit_load(cfg), check_circle_curvature(cfg)};
}

}  // namespace ductile
