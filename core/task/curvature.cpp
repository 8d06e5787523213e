#include "core/task/curvature.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/util/io.hpp"

namespace ductile {

std::vector<double> discrete_curvature(const Eigen::Ref<const Eigen::MatrixXd>& q, const CurvatureOptions& opt) {
  const Eigen::Index n = q.rows();
  if (n < 3) throw std::invalid_argument("curvature needs at least 3 points, got " + std::to_string(n));
  if (q.cols() != 2 && q.cols() != 3)
    throw std::invalid_argument("points must have 2 or 3 coordinates, got " + std::to_string(q.cols()));
  if (!q.allFinite()) throw std::invalid_argument("points contain a non-finite coordinate");
  if (opt.is_signed && q.cols() == 3 && q.col(2).cwiseAbs().maxCoeff() > 0)
    throw std::invalid_argument("the signed curvature is defined for planar (x, y) points only");
  std::vector<double> kappa(static_cast<size_t>(n - 2));
  for (Eigen::Index a = 0; a + 2 < n; ++a) {
    double k = NAN;
    bool is_negative = false;
    // first in the points' own units; if a tangent overflows or underflows (coordinates near the
    // double range, points 1e-200 apart), again in units of the three points' largest coordinate
    // and then of the longer tangent
    for (const bool rescaled : {false, true}) {
      const double s = rescaled ? q.middleRows(a, 3).cwiseAbs().maxCoeff() : 1.0;
      Eigen::Vector3d t1 = Eigen::Vector3d::Zero(), t2 = Eigen::Vector3d::Zero();
      t1.head(q.cols()) = (q.row(a + 1) / s - q.row(a) / s).transpose();  // eq. (2)
      t2.head(q.cols()) = (q.row(a + 2) / s - q.row(a + 1) / s).transpose();
      if (t1.cwiseAbs().maxCoeff() == 0 || t2.cwiseAbs().maxCoeff() == 0) {
        const Eigen::Index i = t1.cwiseAbs().maxCoeff() == 0 ? a : a + 1;
        throw std::invalid_argument("points " + std::to_string(i + 1) + " and " + std::to_string(i + 2) +
                                    (rescaled ? " are too close together to tell apart beside point coordinates of " +
                                                    num(q.middleRows(a, 3).cwiseAbs().maxCoeff())
                                              : std::string(" coincide")));
      }
      const double m = rescaled ? std::max(t1.cwiseAbs().maxCoeff(), t2.cwiseAbs().maxCoeff()) : 1.0;
      t1 /= m;
      t2 /= m;
      const double n1 = t1.norm(), n2 = t2.norm();
      const Eigen::Vector3d cr = t1.cross(t2);
      const double theta = std::atan2(cr.norm(), t1.dot(t2));       // eq. (3), accurate near 0 and pi
      const double l = opt.l > 0 ? opt.l : 0.5 * (n1 + n2);         // in units of m s unless given
      k = opt.l > 0 || !rescaled ? 2.0 / l * std::tan(0.5 * theta)  // eq. (1)
                                 : 2.0 / l * std::tan(0.5 * theta) / m / s;
      is_negative = cr.z() < 0;
      if (n1 > 0 && n2 > 0 && std::isfinite(n1) && std::isfinite(n2) && std::isfinite(k)) break;
      k = NAN;
    }
    if (!std::isfinite(k))
      throw std::invalid_argument("the curvature at point " + std::to_string(a + 2) +
                                  " is beyond the double range (points too close together)");
    if (opt.is_signed && is_negative) k = -k;
    kappa[static_cast<size_t>(a)] = k;
  }
  return kappa;
}

}  // namespace ductile
