#include "agents/pair_runner.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>
#include <vector>

#include "agents/registry.hpp"

using namespace ductile;

TEST(PairRunner, RunsBothJobsAndPassesOnExceptions) {
  for (int rep = 0; rep < 1000; ++rep) {
    int a = 0, b = 0;
    run_pair(
        true, [&] { a = rep; }, [&] { b = 2 * rep; });
    ASSERT_EQ(a, rep);
    ASSERT_EQ(b, 2 * rep);
  }
  EXPECT_THROW(run_pair(
                   true, [] {}, [] { throw std::runtime_error("second"); }),
               std::runtime_error);
  int after = 0;
  run_pair(
      true, [&] { after += 1; }, [&] { after += 2; });  // still usable
  EXPECT_EQ(after, 3);
}

TEST(PairRunner, AForkedChildDoesNotWaitForTheParentsHelper) {
  int x = 0, y = 0;
  run_pair(
      true, [&] { x = 1; }, [&] { y = 1; });  // the helper thread exists now
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::alarm(20);  // a hang kills the child, and the parent sees the signal
    int c = 0, d = 0;
    run_pair(
        true, [&] { c = 1; }, [&] { d = 1; });
    ::_exit(c == 1 && d == 1 ? 0 : 3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child status " << status;
}

// every tensor (networks, targets, optimiser moments) after a few updates at the default sizes,
// where the twin networks' passes run on two cores
std::vector<float> after_updates(const std::string& algo, bool two_cores) {
  g_pairs_parallel = two_cores;
  auto agent = make_agent(algo, AgentConfigs{}, 15, 1, 5);
  ReplayBuffer rb(15, 1, 2000);
  Rng rng(3);
  for (int i = 0; i < 600; ++i) {
    Eigen::VectorXf o(15), o2(15), a(1);
    for (int k = 0; k < 15; ++k)
      o[k] = static_cast<float>(rng.uniform(-1, 1)), o2[k] = static_cast<float>(rng.normal());
    a[0] = static_cast<float>(rng.uniform(-1, 1));
    rb.add(o, a, static_cast<float>(rng.normal()), o2, i % 50 == 49, false);
  }
  Batch b;
  for (int i = 0; i < 4; ++i) {  // TD3 and DDPG update their actors every second time
    rb.sample(agent->batch_size(), rng, b);
    agent->update(b, rng);
  }
  g_pairs_parallel = true;
  std::vector<float> out;
  for (const auto& t : agent->tensors()) out.insert(out.end(), t.value, t.value + t.size);
  return out;
}

TEST(PairRunner, TwoCoresGiveTheOneCoreResultBitForBit) {
  for (const char* algo : {"ddpg", "td3", "sac"}) {
    const std::vector<float> one = after_updates(algo, false), two = after_updates(algo, true);
    ASSERT_EQ(one.size(), two.size()) << algo;
    size_t differ = 0;
    for (size_t i = 0; i < one.size(); ++i) differ += std::memcmp(&one[i], &two[i], sizeof(float)) != 0;
    EXPECT_EQ(differ, 0u) << algo << ": " << differ << " of " << one.size() << " values differ";
  }
}
