#include "core/task/curvature.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/model/material.hpp"

using namespace ductile;

namespace {
Eigen::MatrixXd polygon(double R, int sides, int count, int dims = 2) {
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(count, dims);
  for (int i = 0; i < count; ++i) {
    q(i, 0) = R * std::cos(2 * kPi * i / sides);
    q(i, 1) = R * std::sin(2 * kPi * i / sides);
  }
  return q;
}
}  // namespace

TEST(Curvature, CircleMatchesPolygonFormulaForSeveralRadii) {
  for (double R : {0.01, 0.05, 1.0, 30.0})
    for (int sides : {6, 12, 100}) {
      const auto k = discrete_curvature(polygon(R, sides, 8));
      ASSERT_EQ(k.size(), 6u);
      for (double v : k) EXPECT_NEAR(v, 1.0 / (R * std::cos(kPi / sides)), 1e-10 / R) << R << " " << sides;
    }
}

TEST(Curvature, StraightLineIsZero) {
  Eigen::MatrixXd q(5, 2);
  q << 0, 0, 1, 2, 2, 4, 3, 6, 4, 8;
  for (double v : discrete_curvature(q)) EXPECT_NEAR(v, 0.0, 1e-12);
}

TEST(Curvature, ThreeDimensionalCircleInATiltedPlane) {
  const int sides = 16;
  Eigen::MatrixXd q2 = polygon(2.0, sides, 6);
  Eigen::MatrixXd q(6, 3);
  // rotate the plane 30 degrees about the x axis
  for (int i = 0; i < 6; ++i) {
    q(i, 0) = q2(i, 0);
    q(i, 1) = q2(i, 1) * std::cos(kPi / 6);
    q(i, 2) = q2(i, 1) * std::sin(kPi / 6);
  }
  for (double v : discrete_curvature(q)) EXPECT_NEAR(v, 1.0 / (2.0 * std::cos(kPi / sides)), 1e-12);
}

TEST(Curvature, SignedVariantFollowsTurningDirection) {
  Eigen::MatrixXd ccw = polygon(1.0, 10, 4);
  Eigen::MatrixXd cw = ccw;
  cw.col(1) *= -1.0;
  CurvatureOptions opt;
  opt.is_signed = true;
  for (double v : discrete_curvature(ccw, opt)) EXPECT_GT(v, 0.0);
  for (double v : discrete_curvature(cw, opt)) EXPECT_LT(v, 0.0);
  // unsigned is the magnitude of the signed one
  const auto u = discrete_curvature(cw);
  const auto s = discrete_curvature(cw, opt);
  for (size_t i = 0; i < u.size(); ++i) EXPECT_DOUBLE_EQ(u[i], -s[i]);
}

TEST(Curvature, EquationOneWithGivenSegmentLength) {
  // a right-angle turn: theta = pi / 2, kappa = (2 / l) tan(pi / 4) = 2 / l
  Eigen::MatrixXd q(3, 2);
  q << 0, 0, 1, 0, 1, 1;
  CurvatureOptions opt;
  opt.l = 0.5;
  EXPECT_NEAR(discrete_curvature(q, opt)[0], 4.0, 1e-12);
}

TEST(Curvature, RejectsBadInput) {
  EXPECT_THROW(discrete_curvature(Eigen::MatrixXd::Zero(2, 2)), std::invalid_argument);
  EXPECT_THROW(discrete_curvature(Eigen::MatrixXd::Zero(4, 4)), std::invalid_argument);
  Eigen::MatrixXd rep(3, 2);
  rep << 0, 0, 0, 0, 1, 0;
  EXPECT_THROW(discrete_curvature(rep), std::invalid_argument);
  Eigen::MatrixXd nan(3, 2);
  nan << 0, 0, NAN, 0, 1, 0;
  EXPECT_THROW(discrete_curvature(nan), std::invalid_argument);
}

TEST(Curvature, PointsNearTheDoubleRangeScaleExactly) {
  // kappa has units 1 / length: scaling the points by s scales kappa by 1 / s, also where the
  // tangents of s q would overflow (s = 1e307) or underflow in their norm (s = 1e-200)
  Eigen::MatrixXd q(4, 2);
  q << 0, 0, 1, 0.2, 2, 0.1, 2.5, -0.7;
  const std::vector<double> ref = discrete_curvature(q);
  for (double s : {1e307, 1e-200, 1e-300}) {
    const std::vector<double> k = discrete_curvature(q * s);
    for (size_t i = 0; i < ref.size(); ++i) EXPECT_NEAR(k[i] * s, ref[i], 1e-12 * std::abs(ref[i])) << s;
  }
  Eigen::MatrixXd same(3, 2);
  same << 1, 1, 1, 1, 2, 2;
  EXPECT_THROW(discrete_curvature(same), std::invalid_argument);
}
