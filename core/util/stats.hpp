// ductile — aggregate scores the way RL benchmark papers are judged (Agarwal et al. 2021, "Deep
// Reinforcement Learning at the Edge of the Statistical Precipice", and their rliable package):
// the mean and the interquartile mean (IQM) over a runs x tasks matrix of scores, with 95 %
// percentile intervals of the stratified bootstrap. Here runs are seeds and tasks are goals.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

namespace ductile {

/// Scores of runs (rows: seeds) on tasks (columns: goals); every row has the same length.
using ScoreMatrix = std::vector<std::vector<double>>;

/// Mean of all entries.
double aggregate_mean(const ScoreMatrix& s);
/// Interquartile mean of all entries: scipy.stats.trim_mean(s, 0.25, axis=None), which drops
/// floor(0.25 n) entries at each end of the sorted values and averages the rest.
double aggregate_iqm(const ScoreMatrix& s);

/// q-th percentile (0..100) of values, linearly interpolated between order statistics (numpy's
/// default).
double percentile(std::vector<double> values, double q);

struct Interval {
  double point = 0, lo = 0, hi = 0;
};
/// The stratified bootstrap of rliable's StratifiedBootstrap: a resample keeps the matrix's shape;
/// entry (i, j) is s[r][j] with r drawn uniformly from the runs, independently for every entry
/// (runs resampled within each task). With `resample_tasks`, every column j is first replaced by a
/// task drawn uniformly (rliable's task_bootstrap: the goals resampled as well, so the interval also
/// covers the choice of goals). The interval is the 2.5 and 97.5 percentiles of `stat` over `reps`
/// resamples; `point` is `stat` of `s`. Throws std::invalid_argument for an empty or ragged matrix.
Interval stratified_bootstrap(const ScoreMatrix& s, const std::function<double(const ScoreMatrix&)>& stat, int reps,
                              uint64_t seed, bool resample_tasks);

}  // namespace ductile
