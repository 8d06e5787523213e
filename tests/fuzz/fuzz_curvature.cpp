// Discrete curvature (eqs. 1-3) of any points: from a CSV, or the input's bytes read as raw
// doubles (every bit pattern: huge, tiny, subnormal, NaN). Accepted points give finite values.
#include <cstring>

#include "core/task/curvature.hpp"
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  if (size == 0) return 0;
  const bool csv = data[0] & 1, is_signed = data[0] & 2;
  return fuzz::refuse_or_accept([&] {
    Eigen::MatrixXd p;
    if (csv) {
      p = parse_numeric_csv(fuzz::text(data + 1, size - 1), "points.csv", 2, 3);
    } else {
      const int cols = data[0] & 4 ? 3 : 2;
      const size_t n = (size - 1) / (8 * cols);
      p.resize(static_cast<Eigen::Index>(n), cols);
      for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < cols; ++c) std::memcpy(&p(i, c), data + 1 + 8 * (i * cols + c), 8);
    }
    CurvatureOptions opt;
    opt.is_signed = is_signed;
    for (double k : discrete_curvature(p, opt))
      if (!std::isfinite(k)) std::abort();
  });
}
