// Numeric CSV (`--actions`, `curvature POINTS`): an optional header, rows of finite numbers.
#include "tests/fuzz/fuzz.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace ductile;
  return fuzz::refuse_or_accept([&] {
    const Eigen::MatrixXd m = parse_numeric_csv(fuzz::text(data, size), "fuzz.csv", 1, 3);
    if (m.rows() == 0 || !m.allFinite()) std::abort();  // accepted means rows of finite numbers
  });
}
