// ductile — analytic checks of the wire as configured (`ductile verify`).
#pragma once

#include <string>
#include <vector>

#include "core/config.hpp"

namespace ductile {

/// One model-vs-theory comparison.
struct Check {
  std::string name;
  std::string unit;
  double model = 0;
  double theory = 0;
  double relative_error = 0;
  double tolerance = 0;
  bool pass = false;
  std::string detail;  ///< how the value was measured
};

/// Buckling load of a column of length L and bending stiffness EI between two hinges of
/// rotational stiffness k (symmetric mode: tan(u/2) = -u EI / (k L), P = u^2 EI / L^2).
double buckling_load(double EI, double L, double k);

/// Elastic cantilever: tip deflection under a small tip load vs P L^3 / (3 E I).
Check check_cantilever_elastic(const Config& cfg);
/// Compression between the grips: peak axial force vs the buckling load of the grips' end
/// conditions.
Check check_buckling(const Config& cfg);
/// Cantilever past yield: the tip load at which a plastic hinge forms vs M_y / L.
Check check_limit_load(const Config& cfg);
/// Curvature of points on a circle vs the polygon value 1 / (R cos(pi / n)).
Check check_circle_curvature(const Config& cfg);

/// All checks above.
std::vector<Check> run_checks(const Config& cfg);

}  // namespace ductile
