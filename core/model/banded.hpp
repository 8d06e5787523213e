// ductile — symmetric banded matrix with an in-place Cholesky factorisation.
//
// The wire's Hessian couples each node with its two neighbours on either side, so in 2-D node
// coordinates it is a band of half-width 5. Cholesky on the band costs O(N w^2) and fails cleanly
// (returns false) when the matrix is not positive definite, which the solver uses to regularise.
#pragma once

#include <cmath>
#include <vector>

namespace ductile {

/// Symmetric band matrix; stores the upper band, row i holding columns i .. i + w.
class BandMatrix {
public:
  BandMatrix() = default;
  BandMatrix(int n, int w) { resize(n, w); }

  void resize(int n, int w) {
    n_ = n;
    w_ = w;
    a_.assign(static_cast<size_t>(n) * (w + 1), 0.0);
  }
  void set_zero() { std::fill(a_.begin(), a_.end(), 0.0); }
  int size() const { return n_; }
  int bandwidth() const { return w_; }

  /// Element (i, j) with i <= j <= i + w.
  double& at(int i, int j) { return a_[static_cast<size_t>(i) * (w_ + 1) + (j - i)]; }
  double at(int i, int j) const { return a_[static_cast<size_t>(i) * (w_ + 1) + (j - i)]; }

  /// Adds a dense symmetric block `blk` (m x m, row-major) at rows/cols start .. start + m - 1.
  void add_block(int start, int m, const double* blk) {
    for (int r = 0; r < m; ++r)
      for (int c = r; c < m; ++c) at(start + r, start + c) += blk[r * m + c];
  }

  /// Makes row and column i those of the identity (for fixed degrees of freedom).
  void pin(int i) {
    for (int j = i; j <= std::min(n_ - 1, i + w_); ++j) at(i, j) = 0.0;
    for (int k = std::max(0, i - w_); k < i; ++k) at(k, i) = 0.0;
    at(i, i) = 1.0;
  }

  /// In-place Cholesky A = U^T U. Returns false if a pivot is not positive.
  bool factorize() {
    for (int i = 0; i < n_; ++i) {
      const int jmax = std::min(n_ - 1, i + w_);
      for (int j = i; j <= jmax; ++j) {
        double s = at(i, j);
        for (int k = std::max(0, j - w_); k < i; ++k) s -= at(k, i) * at(k, j);
        if (j == i) {
          if (!(s > 0.0)) return false;
          at(i, i) = std::sqrt(s);
        } else {
          at(i, j) = s / at(i, i);
        }
      }
    }
    return true;
  }

  /// Solves (U^T U) x = b in place after factorize().
  void solve(double* b) const {
    for (int i = 0; i < n_; ++i) {
      double s = b[i];
      for (int k = std::max(0, i - w_); k < i; ++k) s -= at(k, i) * b[k];
      b[i] = s / at(i, i);
    }
    for (int i = n_ - 1; i >= 0; --i) {
      double s = b[i];
      for (int j = i + 1; j <= std::min(n_ - 1, i + w_); ++j) s -= at(i, j) * b[j];
      b[i] = s / at(i, i);
    }
  }

private:
  int n_ = 0, w_ = 0;
  std::vector<double> a_;
};

}  // namespace ductile
