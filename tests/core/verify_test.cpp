#include "core/verify.hpp"

#include <gtest/gtest.h>

#include "core/material.hpp"

using namespace ductile;

TEST(Verify, BucklingLoadLimits) {
  const double EI = 2.0, L = 1.5;
  EXPECT_NEAR(buckling_load(EI, L, 0.0), kPi * kPi * EI / (L * L), 1e-12);     // pinned-pinned
  EXPECT_NEAR(buckling_load(EI, L, 1e9), 4 * kPi * kPi * EI / (L * L), 1e-4);  // clamped-clamped
  const double mid = buckling_load(EI, L, 2.0);
  EXPECT_GT(mid, kPi * kPi * EI / (L * L));
  EXPECT_LT(mid, 4 * kPi * kPi * EI / (L * L));
}

TEST(Verify, AllChecksPassAtTheDefaults) {
  for (const Check& c : run_checks(Config{})) {
    EXPECT_TRUE(c.pass) << c.name << ": model " << c.model << " theory " << c.theory;
    EXPECT_LE(c.relative_error, c.tolerance) << c.name;
  }
}

TEST(Verify, ChecksHoldForAnotherMaterialAndRadius) {
  Config c;
  apply_override(c, "wire.radius=0.6e-3");
  apply_override(c, "material.youngs_modulus=110e9");  // copper
  apply_override(c, "material.yield_stress=70e6");
  apply_override(c, "material.density=8960");
  for (const Check& k : run_checks(c)) EXPECT_TRUE(k.pass) << k.name << ": " << k.relative_error;
}

TEST(Verify, CantileverDeflectionFollowsTheModulus) {
  // the check measures the model: a wire twice as stiff deflects half as much
  Config c;
  const Check right = check_cantilever_elastic(c);
  Config stiff = c;
  stiff.material.youngs_modulus *= 2;
  const Check other = check_cantilever_elastic(stiff);
  EXPECT_NEAR(other.model / right.model, 0.5, 1e-3);
}
