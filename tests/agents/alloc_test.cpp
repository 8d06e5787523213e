// After warm-up, an update of every algorithm allocates nothing: neither Eigen (counted through
// EIGEN_RUNTIME_NO_MALLOC, tests/agents/alloc_check.hpp) nor anything through operator new.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "agents/registry.hpp"
#include "agents/replay.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<long> news{0};
}  // namespace

void* operator new(std::size_t n) {
  if (counting.load()) news.fetch_add(1);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace ductile;

class NoAllocation : public ::testing::TestWithParam<std::tuple<const char*, int>> {};

TEST_P(NoAllocation, AnUpdateAfterWarmUpAllocatesNothing) {
  const auto [algo, hidden] = GetParam();
  AgentConfigs c;  // hidden 0: the default sizes, where Eigen's packing buffers exceed its 128 KiB
  if (hidden > 0) {
    c.ddpg.hidden1 = c.ddpg.hidden2 = c.td3.hidden1 = c.td3.hidden2 = c.sac.hidden1 = c.sac.hidden2 = hidden;
    c.ddpg.batch_size = c.td3.batch_size = c.sac.batch_size = 64;
  }
  auto agent = make_agent(algo, c, 5, 2, 1);
  ASSERT_EQ(large_networks(c.sac), hidden == 128 || hidden == 0);
  ReplayBuffer rb(5, 2, 600);
  Rng rng(3);
  for (int i = 0; i < 600; ++i)
    rb.add(Eigen::VectorXf::Random(5), Eigen::VectorXf::Random(2), static_cast<float>(rng.normal()),
           Eigen::VectorXf::Random(5), i % 37 == 0, false);
  Batch batch;
  for (int i = 0; i < 3; ++i) {  // warm-up: buffers take their sizes (and TD3's delayed actor runs)
    rb.sample(agent->batch_size(), rng, batch);
    agent->update(batch, rng);
  }
  rb.sample(agent->batch_size(), rng, batch);
  long eigen_before = ductile_test::eigen_forbidden_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  news = 0;
  counting = true;
  for (int i = 0; i < 4; ++i) agent->update(batch, rng);  // includes a delayed actor update of TD3
  counting = false;
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_EQ(ductile_test::eigen_forbidden_allocations.load() - eigen_before, 0) << "Eigen allocations in " << algo;
  EXPECT_EQ(news.load(), 0) << "operator new calls in " << algo;
  // and the check sees inside an update: a batch of another size makes the buffers grow
  rb.sample(agent->batch_size() + 7, rng, batch);
  eigen_before = ductile_test::eigen_forbidden_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  agent->update(batch, rng);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_GT(ductile_test::eigen_forbidden_allocations.load() - eigen_before, 0) << algo;
}

// 128 x 128 x batch 64 is large enough (kParallelCriticWork) for the two-core path; 0 is the
// default sizes (EIGEN_STACK_ALLOCATION_LIMIT in CMakeLists.txt keeps their products off the heap)
INSTANTIATE_TEST_SUITE_P(Algorithms, NoAllocation,
                         ::testing::Combine(::testing::Values("ddpg", "td3", "sac"),
                                            ::testing::Values(16, 64, 128, 0)));

TEST(NoAllocationCheck, CountsAnAllocation) {
  // the counter works: a dynamic matrix made while allocation is forbidden is counted
  const long before = ductile_test::eigen_forbidden_allocations.load();
  Eigen::internal::set_is_malloc_allowed(false);
  Eigen::MatrixXf m(40, 40);
  Eigen::internal::set_is_malloc_allowed(true);
  m.setZero();
  EXPECT_EQ(ductile_test::eigen_forbidden_allocations.load() - before, 1);
}
