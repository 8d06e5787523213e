// Force-included (-include) into every source of agents_alloc_tests, before Eigen: Eigen then
// reports each heap allocation it makes while allocation is forbidden, by counting it here
// instead of asserting (an Eigen assertion would abort; the counter lets the test name the
// count). Release builds define NDEBUG, which would silence eigen_assert, hence our own.
#pragma once

#include <atomic>

namespace ductile_test {
inline std::atomic<long> eigen_forbidden_allocations{0};
inline void count_eigen_assert() { eigen_forbidden_allocations.fetch_add(1); }
}  // namespace ductile_test

#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x) ((x) ? (void)0 : ductile_test::count_eigen_assert())
