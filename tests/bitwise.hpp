// Bit-for-bit comparison of vectors, for the tests of determinism (replays, restores).
#pragma once

#include <Eigen/Core>
#include <cstring>

namespace ductile::test {

inline bool bitwise_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

}  // namespace ductile::test
