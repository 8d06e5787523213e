#include "core/util/stats.hpp"

#include <gtest/gtest.h>

#include <stdexcept>

using namespace ductile;

// hand-computed: 12 scores, floor(0.25 * 12) = 3 cut at each end, the mean of the middle 6
TEST(Stats, MeanAndIqmOfAHandComputedMatrix) {
  const ScoreMatrix s = {{1, 0, 1, 1}, {0, 0, 1, 1}, {1, 1, 1, 0}};
  EXPECT_DOUBLE_EQ(aggregate_mean(s), 8.0 / 12);
  EXPECT_DOUBLE_EQ(aggregate_iqm(s), 5.0 / 6);  // sorted: 0 0 0 [0 1 1 1 1 1] 1 1 1
  const ScoreMatrix t = {{0.1, 0.9, 0.5}, {0.3, 100.0, -50.0}};  // 6 values: 1 cut each end
  EXPECT_DOUBLE_EQ(aggregate_iqm(t), (0.1 + 0.3 + 0.5 + 0.9) / 4);
  EXPECT_THROW(aggregate_iqm({}), std::invalid_argument);
}

TEST(Stats, PercentileInterpolatesLikeNumpy) {
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 50), 2.5);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 2.5), 1.075);  // h = 3 * 0.025 = 0.075
  EXPECT_DOUBLE_EQ(percentile({5}, 97.5), 5);
}

// a hand-computed bootstrap: one task, two runs with scores 0 and 1; a resample of the mean is
// 0, 0.5 or 1 with probabilities 1/4, 1/2, 1/4, so the 2.5 and 97.5 percentiles are 0 and 1
TEST(Stats, BootstrapOfAHandComputedCase) {
  const ScoreMatrix s = {{0}, {1}};
  const Interval i = stratified_bootstrap(s, aggregate_mean, 4000, 1, false);
  EXPECT_DOUBLE_EQ(i.point, 0.5);
  EXPECT_EQ(i.lo, 0.0);
  EXPECT_EQ(i.hi, 1.0);
  // runs are resampled within each task: a task on which every run scores 1 stays 1
  const ScoreMatrix u = {{1, 0}, {1, 1}};
  const Interval w = stratified_bootstrap(u, aggregate_mean, 4000, 2, false);
  EXPECT_DOUBLE_EQ(w.lo, 0.5);  // column 0 is always 1: the mean is at least 2/4
  EXPECT_DOUBLE_EQ(w.hi, 1.0);
  // with the tasks resampled too, a resample can draw column 1 twice and a run of 0 in both
  const Interval x = stratified_bootstrap(u, aggregate_mean, 4000, 3, true);
  EXPECT_LT(x.lo, w.lo);
  // cells are resampled one by one, not whole runs: each run of this matrix scores 0.5 on average,
  // so resampling runs would give [0.5, 0.5]; cell by cell, all four cells can be 0 (p = 1/16)
  const ScoreMatrix v = {{1, 0}, {0, 1}};
  const Interval z = stratified_bootstrap(v, aggregate_mean, 4000, 4, false);
  EXPECT_EQ(z.lo, 0.0);
  EXPECT_EQ(z.hi, 1.0);
  // same seed, same interval
  const Interval y = stratified_bootstrap(u, aggregate_mean, 4000, 3, true);
  EXPECT_EQ(x.lo, y.lo);
  EXPECT_EQ(x.hi, y.hi);
  EXPECT_THROW(stratified_bootstrap({{1, 2}, {3}}, aggregate_mean, 10, 1, false), std::invalid_argument);
}
