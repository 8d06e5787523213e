// ductile — discrete curvature of a polyline, equations (1) to (3) of the seed paper.
//
//   T_ij    = q_j - q_i                                   (2) tangents between consecutive points
//   theta_a = angle between T_ij and T_jk                 (3) computed as atan2(|T x T|, T . T)
//   kappa_a = (2 / l) tan(theta_a / 2)                    (1)
//
// For points on a circle of radius R spaced by the chord l = 2 R sin(pi / n) this is exactly
// 1 / (R cos(pi / n)), the curvature of the circle through the polygon's edge midpoints' tangents.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace ductile {

/// Options of the curvature measure.
struct CurvatureOptions {
  bool is_signed = false;  ///< planar only: sign of the z component of T_ij x T_jk
  double l = 0;            ///< m, segment length of eq. (1); 0: mean length of the two tangents
};

/// Curvature at each inner point of `points` (n_points x 2 or n_points x 3, n_points >= 3).
/// Returns n_points - 2 values (1 / length unit of the points). Throws std::invalid_argument for
/// fewer than 3 points, a column count other than 2 or 3, repeated points, or non-finite input.
std::vector<double> discrete_curvature(const Eigen::Ref<const Eigen::MatrixXd>& points,
                                       const CurvatureOptions& opt = {});

}  // namespace ductile
