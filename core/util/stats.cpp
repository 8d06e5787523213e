#include "core/util/stats.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "core/util/rng.hpp"

namespace ductile {

namespace {

std::vector<double> flat(const ScoreMatrix& s) {
  std::vector<double> v;
  for (const auto& row : s) v.insert(v.end(), row.begin(), row.end());
  return v;
}

void check_shape(const ScoreMatrix& s) {
  if (s.empty() || s[0].empty()) throw std::invalid_argument("scores: an empty matrix");
  for (const auto& row : s)
    if (row.size() != s[0].size()) throw std::invalid_argument("scores: rows of different lengths");
}

}  // namespace

double aggregate_mean(const ScoreMatrix& s) {
  const std::vector<double> v = flat(s);
  if (v.empty()) throw std::invalid_argument("scores: an empty matrix");
  double sum = 0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

double aggregate_iqm(const ScoreMatrix& s) {
  std::vector<double> v = flat(s);
  if (v.empty()) throw std::invalid_argument("scores: an empty matrix");
  std::sort(v.begin(), v.end());
  const size_t cut = static_cast<size_t>(0.25 * static_cast<double>(v.size()));
  double sum = 0;
  for (size_t i = cut; i < v.size() - cut; ++i) sum += v[i];
  return sum / static_cast<double>(v.size() - 2 * cut);
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) throw std::invalid_argument("percentile of no values");
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * q / 100.0;
  const size_t i = static_cast<size_t>(std::floor(h));
  if (i + 1 >= v.size()) return v.back();
  return v[i] + (h - static_cast<double>(i)) * (v[i + 1] - v[i]);
}

Interval stratified_bootstrap(const ScoreMatrix& s, const std::function<double(const ScoreMatrix&)>& stat, int reps,
                              uint64_t seed, bool resample_tasks) {
  check_shape(s);
  if (reps < 1) throw std::invalid_argument("bootstrap: reps must be at least 1");
  const size_t runs = s.size(), tasks = s[0].size();
  Rng rng(seed);
  ScoreMatrix r(runs, std::vector<double>(tasks));
  std::vector<size_t> column(tasks);
  std::vector<double> values;
  values.reserve(static_cast<size_t>(reps));
  for (int b = 0; b < reps; ++b) {
    for (size_t j = 0; j < tasks; ++j) column[j] = resample_tasks ? rng.below(tasks) : j;
    for (size_t i = 0; i < runs; ++i)
      for (size_t j = 0; j < tasks; ++j) r[i][j] = s[rng.below(runs)][column[j]];
    values.push_back(stat(r));
  }
  return {stat(s), percentile(values, 2.5), percentile(values, 97.5)};
}

}  // namespace ductile
