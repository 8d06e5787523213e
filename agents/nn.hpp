// ductile — a small float32 neural-network core on Eigen: dense layers, layer normalisation, ReLU
// and tanh, Adam.
//
// Activations are (features x batch) matrices, one column per sample. Backward passes are written
// by hand and checked against finite differences in tests/agents/nn_test.cpp.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <string>
#include <vector>

#include "core/util/rng.hpp"

namespace ductile::nn {

using Mat = Eigen::MatrixXf;
using Vec = Eigen::VectorXf;

enum class Activation { Identity, ReLU, Tanh };

/// A parameter tensor and its gradient, for optimisers and checkpoints.
/// Time in the matrix products of forward and backward passes (the three GEMMs of a layer),
/// summed over threads, while `on` (benchmarks: `ductile bench agents`; off by default, when it
/// costs one relaxed load per product).
struct ProductClock {
  static std::atomic<bool> on;
  static std::atomic<long long> nanoseconds;
};

struct ParamRef {
  std::string name;
  float* value;
  float* grad;
  Eigen::Index size;
  std::vector<int64_t> shape;
};

/// Dense layer y = W x + b.
struct Linear {
  Mat W, dL_dW;  ///< (out x in)
  Vec b, dL_db;  ///< (out)
  /// PyTorch's default initialisation: W and b uniform in +/- 1 / sqrt(in).
  Linear(int in, int out, Rng& rng);
};

/// Layer normalisation (Ba et al. 2016) over a layer's features, one sample (column) at a time:
/// y = gain * (z - mean(z)) / sqrt(var(z) + eps) + bias, as PyTorch's nn.LayerNorm (eps 1e-5, the
/// biased variance, gain 1 and bias 0 at the start).
struct LayerNorm {
  Vec gain, dL_dgain, bias, dL_dbias;  ///< (features)
  static constexpr float kEps = 1e-5f;
  explicit LayerNorm(int features)
      : gain(Vec::Ones(features)),
        dL_dgain(Vec::Zero(features)),
        bias(Vec::Zero(features)),
        dL_dbias(Vec::Zero(features)) {}
};

/// What a forward pass keeps for a backward pass: its input and each layer's output.
struct Tape {
  Mat input;                 ///< layer l > 0 reads outputs[l - 1]
  std::vector<Mat> outputs;  ///< post-activation output of each layer
  /// with layer normalisation, each hidden layer's normalised features and 1 / std per sample
  std::vector<Mat> normed;
  std::vector<Eigen::RowVectorXf> inv_std;
};

/// Multi-layer perceptron: Linear, activation, ..., Linear, output activation; with `layer_norm`,
/// Linear, LayerNorm, activation in every hidden layer (the critics of RLPD and DroQ).
class MLP {
public:
  MLP(int in, const std::vector<int>& hidden, int out, Activation hidden_act, Activation out_act, Rng& rng,
      bool layer_norm = false);
  bool layer_norm() const { return !norms_.empty(); }
  int in_size() const { return in_; }
  int out_size() const { return out_; }

  /// Forward pass; keeps what backward needs. x: (in x batch). Returns (out x batch).
  const Mat& forward(const Eigen::Ref<const Mat>& x) { return forward(x, tape_); }
  /// Forward pass into another tape, which backward() does not read (two passes of one network
  /// at once, on two threads).
  const Mat& forward(const Eigen::Ref<const Mat>& x, Tape& tape) const;
  /// Forward pass without keeping anything (evaluation).
  Mat predict(const Eigen::Ref<const Mat>& x) const;
  /// Backward pass of the last forward: adds dL/dparams into the gradients (unless
  /// `param_grads` is false, when only the input gradient is wanted) and returns dL/dx (valid
  /// until the next backward; not computed, and stale, when `input_grad` is false). After the
  /// first pass of a batch size, nothing is allocated.
  const Mat& backward(const Eigen::Ref<const Mat>& dL_dy, bool param_grads = true, bool input_grad = true);
  void zero_grad();
  /// Large products of this network run on two cores (`run_halves`: the batch's columns cut in
  /// two, or a layer's weight gradient beside its input gradient). Each core writes its own part
  /// of the result with the same sums, so the result does not depend on the number of cores.
  void set_parallel(bool on) { parallel_ = on; }
  bool parallel() const { return parallel_; }

  /// theta_target <- tau theta + (1 - tau) theta_target (Polyak averaging).
  void soft_update_from(const MLP& src, float tau);
  std::vector<ParamRef> params(const std::string& prefix);
  std::vector<Linear>& layers() { return layers_; }
  const std::vector<Linear>& layers() const { return layers_; }

private:
  int in_, out_;
  Activation hidden_act_, out_act_;
  bool parallel_ = false;
  std::vector<Linear> layers_;
  std::vector<LayerNorm> norms_;         ///< one per hidden layer, or none
  Tape tape_;                            ///< the last forward()'s, for backward()
  Mat grad_out_;                         ///< backward: dL/dy of the last layer, then of its pre-activation
  std::vector<Mat> grad_in_;             ///< backward: dL/d(input) of each layer
  Eigen::RowVectorXf mean_g_, mean_gz_;  ///< backward through a LayerNorm: per-sample means
};

/// Adam with PyTorch's defaults (beta1 0.9, beta2 0.999, eps 1e-8) and bias correction.
class Adam {
public:
  Adam(std::vector<ParamRef> params, float lr, float beta1 = 0.9f, float beta2 = 0.999f, float eps = 1e-8f);
  void step();
  void zero_grad();
  /// Large tensors are updated on two cores (`run_halves`), each element as on one.
  void set_parallel(bool on) { parallel_ = on; }
  /// The squared L2 norm of the gradients (summed in two halves when parallel).
  double grad_squared_norm();
  float lr;
  float t = 0;       ///< steps taken (a float so that checkpoints store it as a tensor; exact to 2^24)
  float t_grad = 0;  ///< unused gradient slot of `t` for ParamRef
  std::vector<ParamRef>& params() { return params_; }
  std::vector<Vec>& m() { return m_; }
  std::vector<Vec>& v() { return v_; }

private:
  std::vector<ParamRef> params_;
  std::vector<Vec> m_, v_;
  float b1_, b2_, eps_;
  bool parallel_ = false;
  Eigen::Index cut(Eigen::Index n) const;
  /// f(part, tensor, begin, end) over every tensor's elements: part 0 then part 1 (the second
  /// halves of the large tensors), at once on two cores when parallel
  template <class F>
  void for_each_part(F&& f);
};

}  // namespace ductile::nn
