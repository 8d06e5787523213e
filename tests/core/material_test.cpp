#include "core/material.hpp"

#include <gtest/gtest.h>

using namespace ductile;

namespace {
JointLaw law(double kh = 0.0) { return {2.0, 0.5, kh, 0.0}; }
}  // namespace

TEST(Material, SectionFormulas) {
  const Section s = round_section(1e-3);
  EXPECT_NEAR(s.area, kPi * 1e-6, 1e-18);
  EXPECT_NEAR(s.second_moment, kPi * 1e-12 / 4, 1e-24);
  EXPECT_NEAR(s.plastic_modulus, 4e-9 / 3, 1e-21);
}

TEST(Material, ElasticBelowYield) {
  const JointResponse r = evaluate_joint(law(), {}, 0.2);
  EXPECT_DOUBLE_EQ(r.moment, 0.4);
  EXPECT_DOUBLE_EQ(r.tangent, 2.0);
  EXPECT_DOUBLE_EQ(r.dgamma, 0.0);
}

TEST(Material, PerfectPlasticityCapsTheMoment) {
  const JointResponse r = evaluate_joint(law(), {}, 1.0);
  EXPECT_NEAR(r.moment, 0.5, 1e-15);
  EXPECT_NEAR(r.tangent, 0.0, 1e-15);
  EXPECT_NEAR(r.dgamma, 1.0 - 0.25, 1e-15);
  const JointResponse n = evaluate_joint(law(), {}, -1.0);
  EXPECT_NEAR(n.moment, -0.5, 1e-15);
}

TEST(Material, MomentAndTangentAreDerivativesOfThePotential) {
  const double eps = 1e-6;
  for (double kh : {0.0, 0.7})
    for (double th : {-1.3, -0.26, -0.1, 0.05, 0.2, 0.4, 2.0}) {
      const JointPlastic st{0.1, 0.2};
      const JointLaw L = law(kh);
      const JointResponse r = evaluate_joint(L, st, th);
      const double dE = (evaluate_joint(L, st, th + eps).energy - evaluate_joint(L, st, th - eps).energy) / (2 * eps);
      const double dM = (evaluate_joint(L, st, th + eps).moment - evaluate_joint(L, st, th - eps).moment) / (2 * eps);
      EXPECT_NEAR(r.moment, dE, 1e-7) << th;
      EXPECT_NEAR(r.tangent, dM, 1e-6) << th;
    }
}

TEST(Material, CommitMovesTheRestAngleAndUnloadingIsElastic) {
  JointPlastic st;
  commit_joint(law(), st, 1.0);
  EXPECT_NEAR(st.rest, 0.75, 1e-15);
  // unloading to zero moment leaves the permanent bend
  const JointResponse r = evaluate_joint(law(), st, 0.75);
  EXPECT_NEAR(r.moment, 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(r.tangent, 2.0);
}

TEST(Material, HardeningRaisesTheMomentNeededForFurtherFlow) {
  JointPlastic st;
  const JointLaw L = law(1.0);
  commit_joint(L, st, 1.0);
  const double limit_after = L.m_y + L.k_h * st.alpha;
  EXPECT_GT(limit_after, L.m_y);
  // a moment between the initial and the raised yield moment no longer causes flow
  const double theta = st.rest + 0.5 * (L.m_y + limit_after) / L.k;
  EXPECT_DOUBLE_EQ(evaluate_joint(L, st, theta).dgamma, 0.0);
  EXPECT_GT(evaluate_joint(law(0.0), JointPlastic{st.rest, st.alpha}, theta).dgamma, 0.0);
}
