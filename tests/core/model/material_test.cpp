#include "core/model/material.hpp"

#include <gtest/gtest.h>

#include <random>

#include "core/verify/verify.hpp"

using namespace ductile;

namespace {

MaterialDef material(const char* hardening, double H = 0.0) {
  MaterialDef m;
  m.hardening = hardening;
  m.hardening_modulus = H;
  return m;
}

// the tensile curve of the table, interpolated linearly in total strain (written apart from the model)
double table_stress(const MaterialDef& m, double eps) {
  const double E = m.youngs_modulus, sy = m.yield_stress;
  if (eps <= sy / E) return E * eps;
  const auto& ep = m.curve_plastic_strain;
  const auto& q = m.curve_stress_ratio;
  for (size_t i = 0; i + 1 < ep.size(); ++i) {
    const double e0 = q[i] * sy / E + ep[i], e1 = q[i + 1] * sy / E + ep[i + 1];
    if (eps <= e1) return sy * (q[i] + (q[i + 1] - q[i]) * (eps - e0) / (e1 - e0));
  }
  return q.back() * sy;  // perfectly plastic after the last point
}

// a random committed state of one fibre: a few random strain excursions
std::vector<double> random_fibre_state(const FibreLaw& law, std::mt19937& rng, double amplitude) {
  std::vector<double> ep(law.layers(), 0.0);
  std::uniform_real_distribution<double> u(-amplitude, amplitude);
  for (int i = 0; i < 5; ++i) fibre_commit(law, ep.data(), u(rng));
  return ep;
}

}  // namespace

TEST(Material, SectionFormulas) {
  const Section s = round_section(1e-3);
  EXPECT_NEAR(s.area, kPi * 1e-6, 1e-18);
  EXPECT_NEAR(s.second_moment, kPi * 1e-12 / 4, 1e-24);
  EXPECT_NEAR(s.plastic_modulus, 4e-9 / 3, 1e-21);
  EXPECT_NEAR(s.elastic_modulus, kPi * 1e-9 / 4, 1e-21);
}

TEST(Material, PerfectFibreCapsTheStress) {
  const MaterialDef m = material("perfect");
  const FibreLaw law = FibreLaw::from_material(m);
  ASSERT_EQ(law.layers(), 1);
  std::vector<double> ep(1, 0.0);
  const double ey = m.yield_stress / m.youngs_modulus;
  EXPECT_DOUBLE_EQ(fibre_stress(law, ep.data(), 0.5 * ey), 0.5 * m.yield_stress);
  double t;
  EXPECT_DOUBLE_EQ(fibre_stress(law, ep.data(), 10 * ey, &t), m.yield_stress);
  EXPECT_EQ(t, 0.0);
  EXPECT_DOUBLE_EQ(fibre_stress(law, ep.data(), -10 * ey), -m.yield_stress);
}

TEST(Material, LinearHardeningSlopeIsEHOverEPlusH) {
  const MaterialDef m = material("linear", 2e9);
  const FibreLaw law = FibreLaw::from_material(m);
  std::vector<double> ep(law.layers(), 0.0);
  const double ey = m.yield_stress / m.youngs_modulus, E = m.youngs_modulus, H = m.hardening_modulus;
  double t;
  const double s1 = fibre_stress(law, ep.data(), 3 * ey, &t);
  EXPECT_NEAR(t, E * H / (E + H), 1e-6 * E);
  // plastic strain at 3 ey is (sigma - sigma_y) / H, the definition of H
  EXPECT_NEAR((s1 - m.yield_stress) / H, 3 * ey - s1 / E, 1e-12);
}

TEST(Material, TableFibreFollowsTheTensileCurve) {
  const MaterialDef m;  // the default annealed aluminium table
  const FibreLaw law = FibreLaw::from_material(m);
  std::vector<double> ep(law.layers(), 0.0);
  for (double eps = 1e-5; eps < 0.4; eps *= 1.07) {
    const double model = fibre_stress(law, ep.data(), eps);
    EXPECT_NEAR(model, table_stress(m, eps), 1e-9 * m.yield_stress) << eps;
    // a monotone loading path gives the same curve as a fresh evaluation
    fibre_commit(law, ep.data(), eps);
    EXPECT_NEAR(fibre_stress(law, ep.data(), eps), model, 1e-9 * m.yield_stress) << eps;
  }
}

TEST(Material, FibreStressAndTangentAreDerivatives) {
  std::mt19937 rng(7);
  for (const char* h : {"perfect", "linear", "table"}) {
    const MaterialDef m = material(h, 3e9);
    const FibreLaw law = FibreLaw::from_material(m);
    const double ey = m.yield_stress / m.youngs_modulus;
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> ep = random_fibre_state(law, rng, 8 * ey);
      const double eps = std::uniform_real_distribution<double>(-8 * ey, 8 * ey)(rng), d = 1e-9;
      double t;
      const double s = fibre_stress(law, ep.data(), eps, &t);
      const double dW = (fibre_energy(law, ep.data(), eps + d) - fibre_energy(law, ep.data(), eps - d)) / (2 * d);
      EXPECT_NEAR(s, dW, 1e-5 * m.yield_stress) << h;
      const double ds = (fibre_stress(law, ep.data(), eps + d) - fibre_stress(law, ep.data(), eps - d)) / (2 * d);
      // away from a kink the tangent is the derivative of the stress
      if (std::abs(ds - t) > 1e-3 * m.youngs_modulus) {
        const double dl = (s - fibre_stress(law, ep.data(), eps - d)) / d,
                     dr = (fibre_stress(law, ep.data(), eps + d) - s) / d;
        EXPECT_TRUE(std::abs(dl - t) < 1e-3 * m.youngs_modulus || std::abs(dr - t) < 1e-3 * m.youngs_modulus) << h;
      }
    }
  }
}

TEST(Material, FibreMasingLoopIsClosedStableAndTwiceTheTensileCurve) {
  // cycling between +/- ea: every reversal branch is the tensile curve scaled by two (Masing),
  // sigma = sigma_r - 2 f((eps_r - eps) / 2), and the second and third cycles coincide
  const MaterialDef m;
  const FibreLaw law = FibreLaw::from_material(m);
  std::vector<double> ep(law.layers(), 0.0);
  const double ea = 0.02;
  const int n = 400;
  for (int i = 1; i <= n; ++i) fibre_commit(law, ep.data(), ea * i / n);
  std::vector<double> cycle[3];
  for (int c = 0; c < 3; ++c) {
    for (int i = 1; i <= 2 * n; ++i) {  // down to -ea
      const double eps = ea - ea * i / n;
      const double s = fibre_stress(law, ep.data(), eps);
      fibre_commit(law, ep.data(), eps);
      cycle[c].push_back(s);
      if (c == 0) {
        const double sr = table_stress(m, ea);
        EXPECT_NEAR(s, sr - 2 * table_stress(m, 0.5 * (ea - eps)), 1e-6 * m.yield_stress) << eps;
      }
    }
    for (int i = 1; i <= 2 * n; ++i) {  // back up to +ea
      const double eps = -ea + ea * i / n;
      cycle[c].push_back(fibre_stress(law, ep.data(), eps));
      fibre_commit(law, ep.data(), eps);
    }
  }
  for (size_t i = 0; i < cycle[1].size(); ++i) EXPECT_NEAR(cycle[1][i], cycle[2][i], 1e-9 * m.yield_stress);
  // the loop closes: the stress at +ea after each cycle is the first loading's
  EXPECT_NEAR(cycle[2].back(), table_stress(m, ea), 1e-6 * m.yield_stress);
}

TEST(Material, BackStressCentresTheElasticRange) {
  const MaterialDef m = material("linear", 5e9);
  const FibreLaw law = FibreLaw::from_material(m);
  std::vector<double> ep(law.layers(), 0.0);
  EXPECT_EQ(fibre_back_stress(law, ep.data()), 0.0);
  fibre_commit(law, ep.data(), 0.01);
  const double s = fibre_stress(law, ep.data(), 0.01), a = fibre_back_stress(law, ep.data());
  // the elastic range is 2 sigma_y wide in stress; the loaded point is on its upper edge
  EXPECT_NEAR(s - a, m.yield_stress, 1e-6 * m.yield_stress);
}

TEST(Material, SectionStripsHaveTheCircleAreaAndStiffness) {
  const MaterialDef m;
  const double r = 0.35e-3;
  const SectionLaw sec = SectionLaw::build(m, r, m.fibres);
  double A = 0, Q = 0;
  for (int f = 0; f < sec.fibres(); ++f) A += sec.area[f], Q += sec.area[f] * sec.y[f];
  EXPECT_NEAR(A, kPi * r * r, 1e-12 * A);
  EXPECT_NEAR(Q, 0.0, 1e-12 * A * r);
  EXPECT_NEAR(sec.EI, m.youngs_modulus * kPi * r * r * r * r / 4, 1e-12 * sec.EI);
}

TEST(Material, SectionMomentAndTangentAreDerivativesInRandomStates) {
  std::mt19937 rng(11);
  for (const char* h : {"perfect", "linear", "table"}) {
    const MaterialDef m = material(h, 3e9);
    const double r = 0.35e-3, ke = m.yield_stress / (m.youngs_modulus * r);
    const SectionLaw sec = SectionLaw::build(m, r, 16);
    std::uniform_real_distribution<double> u(-6 * ke, 6 * ke);
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<double> ep(sec.state_size(), 0.0);
      SectionCache c = sec.cache(ep.data());
      for (int i = 0; i < 4; ++i) c = sec.commit(ep.data(), u(rng));
      const double k = u(rng), d = 1e-7 * ke;
      const SectionResponse s = sec.evaluate(ep.data(), c, k);
      const double dW = (sec.evaluate(ep.data(), c, k + d).energy - sec.evaluate(ep.data(), c, k - d).energy) / (2 * d);
      EXPECT_NEAR(s.moment, dW, 1e-6 * sec.EI * ke) << h;
      // the fast (cached, linear) path agrees with the full fibre sum
      SectionCache none = c;
      none.lo = 1, none.hi = -1;
      const SectionResponse f = sec.evaluate(ep.data(), none, k);
      EXPECT_NEAR(f.moment, s.moment, 1e-9 * sec.EI * ke) << h;
      EXPECT_NEAR(f.energy, s.energy, 1e-9 * sec.EI * ke * ke) << h;
      EXPECT_NEAR(f.tangent, s.tangent, 1e-9 * sec.EI) << h;
    }
  }
}

TEST(Material, SectionCacheIsTheElasticRange) {
  const MaterialDef m;
  const double r = 0.35e-3, ke = m.yield_stress / (m.youngs_modulus * r);
  const SectionLaw sec = SectionLaw::build(m, r, m.fibres);
  std::vector<double> ep(sec.state_size(), 0.0);
  SectionCache c = sec.cache(ep.data());
  c = sec.commit(ep.data(), 4 * ke);
  ASSERT_LT(c.lo, c.hi);
  EXPECT_NEAR(c.hi, 4 * ke, 1e-9 * ke);  // the loading point is on the edge
  SectionCache none = c;
  none.lo = 1, none.hi = -1;
  // inside: the full sum has the elastic tangent; just outside on either side it is softer
  EXPECT_NEAR(sec.evaluate(ep.data(), none, 0.5 * (c.lo + c.hi)).tangent, sec.EI, 1e-9 * sec.EI);
  EXPECT_LT(sec.evaluate(ep.data(), none, c.hi + 1e-3 * ke).tangent, sec.EI * (1 - 1e-6));
  EXPECT_LT(sec.evaluate(ep.data(), none, c.lo - 1e-3 * ke).tangent, sec.EI * (1 - 1e-6));
}

TEST(Material, SectionMasingLoopMatchesTheClosedForm) {
  // perfect plasticity: each reversal branch is M_r - 2 M_epp((kappa_r - kappa) / 2) with the
  // closed-form moment of an elastic-perfectly-plastic circle (within 1 % of M_p: the strips'
  // discretisation); later cycles repeat the second (Masing's law: no cyclic hardening)
  MaterialDef m = material("perfect");
  m.cyclic_saturation = 0;
  const double r = 0.35e-3, E = m.youngs_modulus, sy = m.yield_stress, ke = sy / (E * r);
  const SectionLaw sec = SectionLaw::build(m, r, m.fibres);
  std::vector<double> ep(sec.state_size(), 0.0);
  SectionCache c = sec.cache(ep.data());
  const double ka = 6 * ke;
  const int n = 300;
  for (int i = 1; i <= n; ++i) c = sec.commit(ep.data(), ka * i / n);
  std::vector<double> loops[3];
  for (int cyc = 0; cyc < 3; ++cyc)
    for (int dir : {-1, 1}) {
      const double kr = -dir * ka, Mr = sec.evaluate(ep.data(), c, kr).moment;
      for (int i = 1; i <= 2 * n; ++i) {
        const double k = kr + dir * ka * i / n;
        const double M = sec.evaluate(ep.data(), c, k).moment;
        c = sec.commit(ep.data(), k);
        loops[cyc].push_back(M);
        const double theory = Mr + dir * 2 * epp_circle_moment(E, sy, r, 0.5 * std::abs(k - kr));
        EXPECT_NEAR(M, theory, 0.01 * 4 * sy * r * r * r / 3) << cyc << " " << k / ke;
      }
    }
  for (size_t i = 0; i < loops[1].size(); ++i) EXPECT_NEAR(loops[1][i], loops[2][i], 1e-12);
}

// [SECTION] cyclic hardening

namespace {
MaterialDef cyclic_material(double Q = 0.3, double b = 5) {
  MaterialDef m;
  m.cyclic_saturation = Q;
  m.cyclic_rate = b;
  return m;
}
// moment amplitude of each of `cycles` curvature cycles +/- ka, committed at the turning points
std::vector<double> cycle_amplitudes(const SectionLaw& sec, std::vector<double>& ep, double ka, int cycles) {
  std::vector<double> out;
  SectionCache c = sec.commit(ep.data(), ka);
  for (int i = 0; i < cycles; ++i) {
    const double up = sec.evaluate(ep.data(), c, ka).moment;
    c = sec.commit(ep.data(), -ka);
    const double down = sec.evaluate(ep.data(), c, -ka).moment;
    c = sec.commit(ep.data(), ka);
    out.push_back(0.5 * (up - down));
  }
  return out;
}
}  // namespace

TEST(Material, CyclicHardeningLeavesMonotoneLoadingAlone) {
  // monotone bending re-traverses no plastic strain: the moment is Masing's law's, bit for bit,
  // also from a stress-free rest curvature
  const double r = 0.35e-3;
  const SectionLaw plain = SectionLaw::build(MaterialDef{}, r, 40), cyc = SectionLaw::build(cyclic_material(), r, 40);
  const double ke = 35e6 / (69e9 * r);
  for (double k0 : {0.0, 3 * ke}) {
    std::vector<double> a(plain.state_size(), 0.0), b(cyc.state_size(), 0.0);
    plain.add_rest_curvature(a.data(), k0);
    cyc.add_rest_curvature(b.data(), k0);
    SectionCache ca = plain.cache(a.data()), cb = cyc.cache(b.data());
    for (int i = 1; i <= 50; ++i) {
      const double k = -20 * ke * i / 50;  // against the rest curvature, through zero moment
      EXPECT_EQ(plain.evaluate(a.data(), ca, k).moment, cyc.evaluate(b.data(), cb, k).moment) << i;
      ca = plain.commit(a.data(), k);
      cb = cyc.commit(b.data(), k);
    }
    for (int f = 0; f < cyc.fibres(); ++f) EXPECT_EQ(b[cyc.iso_row() + f], 0.0) << f;
  }
}

TEST(Material, CyclicHardeningGrowsToASaturation) {
  const double r = 0.35e-3, ke = 35e6 / (69e9 * r);
  const SectionLaw cyc = SectionLaw::build(cyclic_material(), r, 40), plain = SectionLaw::build(MaterialDef{}, r, 40);
  std::vector<double> a(cyc.state_size(), 0.0), b(plain.state_size(), 0.0);
  const auto grow = cycle_amplitudes(cyc, a, 5 * ke, 300), flat = cycle_amplitudes(plain, b, 5 * ke, 300);
  for (int i = 1; i < 300; ++i) EXPECT_GE(grow[i], grow[i - 1] * (1 - 1e-12)) << i;  // never softens
  EXPECT_GT(grow[9], grow[0] * 1.02);
  EXPECT_NEAR(grow[299], grow[298], 1e-4 * grow[299]);  // saturating (the fibres near the elastic core slowly)
  EXPECT_NEAR(flat[299], flat[1], 1e-9 * flat[1]);      // Masing: the second loop repeats
  // iso stays within [0, Q] and reaches Q where the fibres flow
  double most = 0;
  for (int f = 0; f < cyc.fibres(); ++f) {
    EXPECT_GE(a[cyc.iso_row() + f], 0.0);
    EXPECT_LE(a[cyc.iso_row() + f], 0.3);
    most = std::max(most, a[cyc.iso_row() + f]);
  }
  EXPECT_NEAR(most, 0.3, 1e-4);
}

TEST(Material, CyclicSectionDerivativesMatchFiniteDifferences) {
  // after a few cycles iso differs from fibre to fibre: M = dpsi/dkappa, tangent = dM/dkappa
  const double r = 0.35e-3, ke = 35e6 / (69e9 * r);
  const SectionLaw sec = SectionLaw::build(cyclic_material(), r, 40);
  std::vector<double> ep(sec.state_size(), 0.0);
  cycle_amplitudes(sec, ep, 4 * ke, 3);
  const SectionCache c = sec.commit(ep.data(), -1.5 * ke);
  for (double k : {-9.0, -3.3, -0.7, 0.4, 2.9, 7.5}) {
    const double kappa = k * ke, d = 1e-6 * ke;
    const SectionResponse s = sec.evaluate(ep.data(), c, kappa);
    const double dW = (sec.evaluate(ep.data(), c, kappa + d).energy - sec.evaluate(ep.data(), c, kappa - d).energy) / (2 * d);
    const double dM = (sec.evaluate(ep.data(), c, kappa + d).moment - sec.evaluate(ep.data(), c, kappa - d).moment) / (2 * d);
    EXPECT_NEAR(s.moment, dW, 1e-6 * std::abs(s.moment) + 1e-12) << k;
    EXPECT_NEAR(s.tangent, dM, 1e-4 * sec.EI) << k;
  }
}

// [SECTION] axial coupling

namespace {
MaterialDef coupled_material() {
  MaterialDef m;
  m.axial_coupling = true;
  return m;
}
}  // namespace

TEST(Material, AxialCouplingAtZeroForceIsBendingAlone) {
  // a section bent and bent back carries no axial force at eps = 0 (antisymmetric fibres): the
  // coupled law gives bending alone's moments
  const double r = 0.35e-3, ke = 35e6 / (69e9 * r);
  const SectionLaw plain = SectionLaw::build(MaterialDef{}, r, 40), cpl = SectionLaw::build(coupled_material(), r, 40);
  std::vector<double> a(plain.state_size(), 0.0), b(cpl.state_size(), 0.0);
  SectionCache ca = plain.cache(a.data()), cb = cpl.cache(b.data(), 0.0);
  for (double k : {3.0, 8.0, -4.0, 12.0, -12.0, 0.5}) {
    for (double t : {-15.0, -2.5, 0.3, 6.0, 14.0}) {
      const SectionResponse p = plain.evaluate(a.data(), ca, t * ke), q = cpl.evaluate(b.data(), cb, t * ke);
      EXPECT_NEAR(p.moment, q.moment, 1e-9 * std::abs(p.moment) + 1e-15) << k << " " << t;
      EXPECT_NEAR(p.tangent, q.tangent, 1e-6 * plain.EI) << k << " " << t;
      EXPECT_NEAR(cpl.axial_strain(b.data(), cb, t * ke), 0.0, 1e-9 * ke * r);
    }
    ca = plain.commit(a.data(), k * ke);
    cb = cpl.commit(b.data(), k * ke, 0.0);
  }
}

TEST(Material, AxialSectionIsInEquilibriumAndItsDerivativesMatch) {
  // under a tension of 0.3 sigma_y A: the fibres' stresses add up to it, M = dpsi_N/dkappa,
  // tangent = dM/dkappa (the Schur complement), after a history of bending both ways
  const MaterialDef m = coupled_material();
  const double r = 0.35e-3, ke = m.yield_stress / (m.youngs_modulus * r);
  const SectionLaw sec = SectionLaw::build(m, r, 40);
  const double N = 0.3 * m.yield_stress * kPi * r * r;
  std::vector<double> ep(sec.state_size(), 0.0);
  sec.commit(ep.data(), 6 * ke, N);
  sec.commit(ep.data(), -3 * ke, -N);
  const SectionCache c = sec.cache(ep.data(), N);
  for (double t : {-12.0, -4.0, -1.2, 0.0, 0.8, 2.5, 9.0}) {
    const double kappa = t * ke, d = 1e-6 * ke;
    const double eps = sec.axial_strain(ep.data(), c, kappa);
    double force = 0;
    for (int f = 0; f < sec.fibres(); ++f)
      force += sec.area[f] * fibre_stress(sec.fibre, ep.data() + f, eps - sec.y[f] * kappa, nullptr, sec.fibres());
    EXPECT_NEAR(force, N, 1e-9 * N) << t;
    const SectionResponse s = sec.evaluate(ep.data(), c, kappa);
    const double dW = (sec.evaluate(ep.data(), c, kappa + d).energy - sec.evaluate(ep.data(), c, kappa - d).energy) / (2 * d);
    const double dM = (sec.evaluate(ep.data(), c, kappa + d).moment - sec.evaluate(ep.data(), c, kappa - d).moment) / (2 * d);
    EXPECT_NEAR(s.moment, dW, 1e-6 * std::abs(s.moment) + 1e-12) << t;
    EXPECT_NEAR(s.tangent, dM, 1e-4 * sec.EI) << t;
  }
  // the elastic range's closed form and the fibre sums agree at its edges
  const SectionResponse in = sec.evaluate(ep.data(), c, c.hi), out = sec.evaluate(ep.data(), c, c.hi * (1 + 1e-12));
  EXPECT_NEAR(in.energy, out.energy, 1e-9 * std::abs(in.energy) + 1e-15);
  EXPECT_NEAR(in.moment, out.moment, 1e-9 * std::abs(in.moment));
}

TEST(Material, GripJointIsTheSeriesPairAndItsDerivativesMatch) {
  const MaterialDef m;
  const double r = 0.35e-3, l = 5e-4, kg = 0.01;
  const SectionLaw sec = SectionLaw::build(m, r, m.fibres);
  const JointLaw grip{l, kg, 0.0, 0.0};
  std::vector<double> ep(sec.state_size(), 0.0);
  SectionCache c = sec.cache(ep.data());
  // elastic: the series stiffness
  const double kw = sec.EI / l;
  EXPECT_NEAR(evaluate_joint(sec, grip, ep.data(), c, 1e-4).tangent, kg * kw / (kg + kw), 1e-9 * kg);
  // plastic, after some history: moment = dpsi/dtheta, tangent = dM/dtheta
  const double ke = m.yield_stress / (m.youngs_modulus * r);
  c = sec.commit(ep.data(), 5 * ke);
  c = sec.commit(ep.data(), -2 * ke);
  for (double th : {-0.3, -0.05, 0.0, 0.02, 0.1, 0.4}) {
    const double d = 1e-8;
    double phi;
    const SectionResponse s = evaluate_joint(sec, grip, ep.data(), c, th, &phi);
    const double dW = (evaluate_joint(sec, grip, ep.data(), c, th + d).energy -
                       evaluate_joint(sec, grip, ep.data(), c, th - d).energy) /
                      (2 * d);
    EXPECT_NEAR(s.moment, dW, 1e-7 * std::max(1.0, std::abs(s.moment)) * 1e-3) << th;
    // the wire's share carries the same moment as the grip spring
    EXPECT_NEAR(sec.evaluate(ep.data(), c, phi / l).moment, kg * (th - phi), 1e-12) << th;
  }
}

TEST(Material, SaturatedGripSpringLimitsTheMomentAndItsDerivativesMatch) {
  // the rotation motor's torque limit: the spring's moment saturates, also against a perfectly
  // plastic wire whose plastic moment is above or below the limit (both flat)
  for (const char* hardening : {"table", "perfect"}) {
    const MaterialDef m = material(hardening);
    const double r = 0.35e-3, l = 5e-4, kg = 0.01;
    const SectionLaw sec = SectionLaw::build(m, r, m.fibres);
    const double Mp = 4.0 / 3.0 * m.yield_stress * r * r * r;
    for (double cap : {0.3 * Mp, 0.999 * Mp, 2.0 * Mp}) {
      JointLaw grip{l, kg, 0.0, 0.0};
      grip.grip_limit = cap;
      std::vector<double> ep(sec.state_size(), 0.0);
      const SectionCache c = sec.cache(ep.data());
      for (double th : {-1.0, -0.2, -0.01, 0.0, 0.005, 0.05, 0.3, 1.5}) {
        double phi;
        const SectionResponse s = evaluate_joint(sec, grip, ep.data(), c, th, &phi);
        EXPECT_LE(std::abs(s.moment), cap * (1 + 1e-12)) << hardening << " " << th;
        // equilibrium of the pair: the wire carries the spring's moment (or its own limit)
        const double Mw = sec.evaluate(ep.data(), c, phi / l).moment;
        EXPECT_NEAR(Mw, s.moment, 1e-6 * Mp) << hardening << " cap " << cap / Mp << " theta " << th;
        const double d = 1e-7;
        const double dW = (evaluate_joint(sec, grip, ep.data(), c, th + d).energy -
                           evaluate_joint(sec, grip, ep.data(), c, th - d).energy) /
                          (2 * d);
        EXPECT_NEAR(s.moment, dW, 1e-5 * Mp) << hardening << " cap " << cap / Mp << " theta " << th;
        if (std::abs(th) >= 0.3 && cap < Mp) { EXPECT_NEAR(std::abs(s.moment), cap, 1e-9 * Mp); }
      }
    }
  }
}

TEST(Material, BadCurvesAreRefusedNamingTheKey) {
  auto error_of = [](MaterialDef m) {
    try {
      FibreLaw::from_material(m);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  MaterialDef m;
  m.curve_stress_ratio[3] = m.curve_stress_ratio[2];  // not increasing
  EXPECT_NE(error_of(m).find("material.curve_stress_ratio"), std::string::npos);
  m = MaterialDef();
  m.curve_plastic_strain[4] = m.curve_plastic_strain[3];
  EXPECT_NE(error_of(m).find("material.curve_plastic_strain"), std::string::npos);
  m = MaterialDef();
  m.curve_stress_ratio.back() = 10.0;  // steeper at the end: not concave
  EXPECT_NE(error_of(m).find("concave"), std::string::npos);
  m = MaterialDef();
  m.curve_stress_ratio.pop_back();
  EXPECT_NE(error_of(m).find("material.curve_stress_ratio"), std::string::npos);
  m = MaterialDef();
  m.curve_stress_ratio[0] = 1.1;
  EXPECT_NE(error_of(m).find("material.curve_plastic_strain"), std::string::npos);
}

TEST(Material, FibreAtYieldAfterLoadingNotAfterUnloading) {
  const MaterialDef m;
  const FibreLaw law = FibreLaw::from_material(m);
  std::vector<double> ep(law.layers(), 0.0);
  const double ey = m.yield_stress / m.youngs_modulus;
  EXPECT_FALSE(fibre_at_yield(law, ep.data(), 0.5 * ey));
  fibre_commit(law, ep.data(), 3 * ey);
  EXPECT_TRUE(fibre_at_yield(law, ep.data(), 3 * ey));
  EXPECT_FALSE(fibre_at_yield(law, ep.data(), 2 * ey));  // unloaded into the elastic range
}
