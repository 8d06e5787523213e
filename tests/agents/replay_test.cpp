#include "agents/replay.hpp"

#include <gtest/gtest.h>

#include <set>

using namespace ductile;

TEST(Replay, WrapsAroundAndKeepsTheNewest) {
  ReplayBuffer rb(2, 1, 5);
  for (int i = 0; i < 8; ++i) {
    Eigen::VectorXf o = Eigen::VectorXf::Constant(2, static_cast<float>(i));
    rb.add(o, Eigen::VectorXf::Constant(1, 0.1f * i), static_cast<float>(i), o, i == 6, i == 7);
  }
  EXPECT_EQ(rb.size(), 5);
  EXPECT_EQ(rb.position(), 3);
  // slots 0..2 hold transitions 5..7, slots 3..4 hold 3..4
  EXPECT_EQ(rb.reward_at(0), 5.0f);
  EXPECT_EQ(rb.reward_at(2), 7.0f);
  EXPECT_EQ(rb.reward_at(3), 3.0f);
  EXPECT_TRUE(rb.terminated_at(1));
  EXPECT_FALSE(rb.truncated_at(1));
  EXPECT_TRUE(rb.truncated_at(2));
  EXPECT_FALSE(rb.terminated_at(2)) << "truncation is not termination";
}

TEST(Replay, SamplesOnlyStoredTransitionsUniformly) {
  ReplayBuffer rb(1, 1, 100);
  for (int i = 0; i < 10; ++i)
    rb.add(Eigen::VectorXf::Constant(1, i), Eigen::VectorXf::Constant(1, i), static_cast<float>(i),
           Eigen::VectorXf::Constant(1, i + 1), false, false);
  Rng rng(2);
  Batch b;
  std::vector<int> counts(10, 0);
  for (int k = 0; k < 200; ++k) {
    rb.sample(50, rng, b);
    for (int i = 0; i < 50; ++i) {
      const int r = static_cast<int>(b.reward[i]);
      ASSERT_GE(r, 0);
      ASSERT_LT(r, 10);
      EXPECT_EQ(b.obs(0, i), static_cast<float>(r));  // columns stay together
      EXPECT_EQ(b.next_obs(0, i), static_cast<float>(r + 1));
      ++counts[r];
    }
  }
  for (int c : counts) EXPECT_NEAR(c, 1000, 150);
}
