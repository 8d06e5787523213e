#include "agents/pair_runner.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>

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
