#include "agents/nn.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "agents/pair_runner.hpp"

namespace ductile::nn {

// Eigen chooses the blocking of its matrix products from the cache sizes it reads off the CPU, so
// one build would sum in another order, and train to other numbers, on a CPU with other caches
// (the README's TD3 example ends at L = 0.1073 instead of 0.1267 with 4 KiB, 16 KiB and 64 KiB).
// Fixed sizes, those of the development machine (AMD EPYC, Zen 3: 32 KiB L1d and 512 KiB L2 per
// core, 32 MiB L3; Eigen reads the first two, and 256 MiB of L3 from the virtual machine, which
// trains the README's TD3 example and the Pendulum sweep of docs/results/cluster to the same
// bytes), so that the cache sizes of a CPU no longer change results.
namespace {
const bool kFixedCacheSizes = [] {
  Eigen::setCpuCacheSizes(std::ptrdiff_t{32} << 10, std::ptrdiff_t{512} << 10, std::ptrdiff_t{32} << 20);
  return true;
}();
}  // namespace

std::atomic<bool> ProductClock::on{false};
std::atomic<long long> ProductClock::nanoseconds{0};

Linear::Linear(int in, int out, Rng& rng) : W(out, in), dL_dW(Mat::Zero(out, in)), b(out), dL_db(Vec::Zero(out)) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(in));
  for (Eigen::Index i = 0; i < W.size(); ++i) W.data()[i] = static_cast<float>(rng.uniform(-bound, bound));
  for (Eigen::Index i = 0; i < b.size(); ++i) b[i] = static_cast<float>(rng.uniform(-bound, bound));
}

namespace {
// runs one product, timed while the clock is on
template <class F>
inline void product(F&& f) {
  if (!ProductClock::on.load(std::memory_order_relaxed)) {
    f();
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  f();
  ProductClock::nanoseconds.fetch_add(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count(),
      std::memory_order_relaxed);
}

template <class M>
void activate(M&& y, Activation a) {
  if (a == Activation::ReLU)
    y = y.cwiseMax(0.0f);
  else if (a == Activation::Tanh)
    y = y.array().tanh().matrix();
}
// dL/d(pre-activation) from dL/d(post-activation) and the post-activation value
void activate_backward(Mat& g, const Mat& y, Activation a) {
  if (a == Activation::ReLU)
    g = (y.array() > 0.0f).select(g, 0.0f);
  else if (a == Activation::Tanh)
    g = (g.array() * (1.0f - y.array().square())).matrix();
}

// a product of a parallel network worth handing half of to the other core (out x in x batch)
bool worth_splitting(bool parallel, const Linear& L, Eigen::Index batch) {
  return parallel && L.W.rows() * L.W.cols() * batch >= kSplitProductWork;
}
// where a batch is cut in two: a multiple of 4 columns, the width of Eigen's GEMM kernel here,
// so that each column's sums are those of the whole product
Eigen::Index half_batch(Eigen::Index batch) { return (batch / 2) & ~Eigen::Index{3}; }
}  // namespace

namespace {
// layer normalisation of columns [c0, c0 + n) of z, in place: z <- gain * zhat + bias, zhat and
// 1 / std kept in `normed` and `inv_std` when they are given
template <class M>
void normalise(M&& z, const LayerNorm& ln, Mat* normed, Eigen::RowVectorXf* inv_std, Eigen::Index c0) {
  const float f = static_cast<float>(z.rows());
  for (Eigen::Index j = 0; j < z.cols(); ++j) {
    auto col = z.col(j);
    const float mean = col.sum() / f;
    col.array() -= mean;
    const float inv = 1.0f / std::sqrt(col.squaredNorm() / f + LayerNorm::kEps);
    col *= inv;
    if (normed) normed->col(c0 + j) = col;
    if (inv_std) (*inv_std)[c0 + j] = inv;
    col = col.cwiseProduct(ln.gain) + ln.bias;
  }
}
}  // namespace

MLP::MLP(int in, const std::vector<int>& hidden, int out, Activation hidden_act, Activation out_act, Rng& rng,
         bool layer_norm)
    : in_(in), out_(out), hidden_act_(hidden_act), out_act_(out_act) {
  int prev = in;
  for (int h : hidden) {
    layers_.emplace_back(prev, h, rng);
    if (layer_norm) norms_.emplace_back(h);
    prev = h;
  }
  layers_.emplace_back(prev, out, rng);
  grad_in_.resize(layers_.size());
}

const Mat& MLP::forward(const Eigen::Ref<const Mat>& x, Tape& tape) const {
  tape.input = x;  // the same shape as last time: no allocation
  tape.outputs.resize(layers_.size());
  tape.normed.resize(norms_.size());
  tape.inv_std.resize(norms_.size());
  const Eigen::Index batch = x.cols();
  for (size_t l = 0; l < layers_.size(); ++l) {
    const Linear& L = layers_[l];
    const Mat& in = l == 0 ? tape.input : tape.outputs[l - 1];
    Mat& y = tape.outputs[l];
    y.resize(L.W.rows(), batch);
    const bool norm = l < norms_.size();
    if (norm) {
      tape.normed[l].resize(L.W.rows(), batch);
      tape.inv_std[l].resize(batch);
    }
    const Activation act = l + 1 == layers_.size() ? out_act_ : hidden_act_;
    // columns [c0, c0 + n) of the layer's output: product, bias, normalisation, activation
    const auto columns = [&](Eigen::Index c0, Eigen::Index n) {
      auto yc = y.middleCols(c0, n);
      product([&] { yc.noalias() = L.W * in.middleCols(c0, n); });
      yc.colwise() += L.b;
      if (norm) normalise(yc, norms_[l], &tape.normed[l], &tape.inv_std[l], c0);
      activate(yc, act);
    };
    if (worth_splitting(parallel_, L, batch)) {
      const Eigen::Index h = half_batch(batch);
      run_halves([&] { columns(0, h); }, [&] { columns(h, batch - h); });
    } else {
      columns(0, batch);
    }
  }
  return tape.outputs.back();
}

Mat MLP::predict(const Eigen::Ref<const Mat>& x) const {
  Mat h = x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Mat y = layers_[l].W * h;
    y.colwise() += layers_[l].b;
    if (l < norms_.size()) normalise(y, norms_[l], nullptr, nullptr, 0);
    activate(y, l + 1 == layers_.size() ? out_act_ : hidden_act_);
    h.swap(y);
  }
  return h;
}

const Mat& MLP::backward(const Eigen::Ref<const Mat>& dL_dy, bool param_grads, bool input_grad) {
  if (tape_.outputs.size() != layers_.size() || dL_dy.rows() != out_ || dL_dy.cols() != tape_.input.cols())
    throw std::logic_error("MLP::backward: no forward(x) of this batch to go back through");
  grad_out_ = dL_dy;
  for (size_t k = layers_.size(); k-- > 0;) {
    Mat& g = k + 1 == layers_.size() ? grad_out_ : grad_in_[k + 1];  // dL/d(output of layer k)
    activate_backward(g, tape_.outputs[k], k + 1 == layers_.size() ? out_act_ : hidden_act_);
    if (k < norms_.size()) {
      // through the normalisation: g = dL/du of u = gain * zhat + bias becomes dL/dz,
      // (1 / std) (gh - mean(gh) - zhat mean(gh zhat)) per sample, with gh = gain * g
      LayerNorm& ln = norms_[k];
      const Mat& zhat = tape_.normed[k];
      if (param_grads) {
        ln.dL_dgain += g.cwiseProduct(zhat).rowwise().sum();
        ln.dL_dbias += g.rowwise().sum();
      }
      g = g.array().colwise() * ln.gain.array();
      const float f = static_cast<float>(g.rows());
      mean_g_.resize(g.cols());  // the same size as last time: no allocation
      mean_gz_.resize(g.cols());
      mean_g_.noalias() = g.colwise().sum() / f;
      mean_gz_.noalias() = g.cwiseProduct(zhat).colwise().sum() / f;
      for (Eigen::Index j = 0; j < g.cols(); ++j)
        g.col(j) = (g.col(j).array() - mean_g_[j] - zhat.col(j).array() * mean_gz_[j]) * tape_.inv_std[k][j];
    }
    const Mat& in = k == 0 ? tape_.input : tape_.outputs[k - 1];
    Linear& L = layers_[k];
    Mat& dx = grad_in_[k];
    dx.resize(L.W.cols(), g.cols());
    const auto weights = [&] {
      product([&] { L.dL_dW.noalias() += g * in.transpose(); });
      L.dL_db += g.rowwise().sum();
    };
    const auto inputs = [&](Eigen::Index c0, Eigen::Index n) {
      product([&] { dx.middleCols(c0, n).noalias() = L.W.transpose() * g.middleCols(c0, n); });
    };
    // on two cores: the weight gradient beside the input gradient (the same work each), or
    // without the former, the input gradient cut in two by columns
    const bool split = worth_splitting(parallel_, L, g.cols());
    if (k == 0 && !input_grad) {
      if (param_grads) weights();
    } else if (param_grads && split) {
      run_halves(weights, [&] { inputs(0, g.cols()); });
    } else if (split) {
      const Eigen::Index h = half_batch(g.cols());
      run_halves([&] { inputs(0, h); }, [&] { inputs(h, g.cols() - h); });
    } else {
      if (param_grads) weights();
      inputs(0, g.cols());
    }
  }
  return grad_in_[0];
}

void MLP::zero_grad() {
  for (auto& l : layers_) {
    l.dL_dW.setZero();
    l.dL_db.setZero();
  }
  for (auto& n : norms_) {
    n.dL_dgain.setZero();
    n.dL_dbias.setZero();
  }
}

void MLP::soft_update_from(const MLP& src, float tau) {
  for (size_t l = 0; l < layers_.size(); ++l) {
    layers_[l].W = tau * src.layers_[l].W + (1.0f - tau) * layers_[l].W;
    layers_[l].b = tau * src.layers_[l].b + (1.0f - tau) * layers_[l].b;
  }
  for (size_t l = 0; l < norms_.size(); ++l) {
    norms_[l].gain = tau * src.norms_[l].gain + (1.0f - tau) * norms_[l].gain;
    norms_[l].bias = tau * src.norms_[l].bias + (1.0f - tau) * norms_[l].bias;
  }
}

std::vector<ParamRef> MLP::params(const std::string& prefix) {
  std::vector<ParamRef> p;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Linear& L = layers_[l];
    const std::string base = prefix + "." + std::to_string(l);
    // Eigen is column-major; the tensors are stored as (in x out) row-major == (out x in) column-major
    p.push_back({base + ".weight", L.W.data(), L.dL_dW.data(), L.W.size(), {L.W.cols(), L.W.rows()}});
    p.push_back({base + ".bias", L.b.data(), L.dL_db.data(), L.b.size(), {L.b.size()}});
    if (l < norms_.size()) {
      LayerNorm& n = norms_[l];
      p.push_back({base + ".norm.weight", n.gain.data(), n.dL_dgain.data(), n.gain.size(), {n.gain.size()}});
      p.push_back({base + ".norm.bias", n.bias.data(), n.dL_dbias.data(), n.bias.size(), {n.bias.size()}});
    }
  }
  return p;
}

Adam::Adam(std::vector<ParamRef> params, float lr_, float beta1, float beta2, float eps)
    : lr(lr_), params_(std::move(params)), b1_(beta1), b2_(beta2), eps_(eps) {
  for (const auto& p : params_) {
    m_.push_back(Vec::Zero(p.size));
    v_.push_back(Vec::Zero(p.size));
  }
}

// where a parallel optimiser cuts a tensor of n elements: a multiple of 16 (64 bytes from the
// tensor's aligned start), so that both parts keep the vector lanes of the whole; small tensors
// stay whole in the first part
Eigen::Index Adam::cut(Eigen::Index n) const {
  return parallel_ && n >= kSplitTensorSize ? (n / 2) & ~Eigen::Index{15} : n;
}

template <class F>
void Adam::for_each_part(F&& f) {
  const auto first = [&] {
    for (size_t i = 0; i < params_.size(); ++i) f(0, i, 0, cut(params_[i].size));
  };
  const auto second = [&] {
    for (size_t i = 0; i < params_.size(); ++i) {
      const Eigen::Index h = cut(params_[i].size);
      if (h < params_[i].size) f(1, i, h, params_[i].size);
    }
  };
  if (parallel_)
    run_halves(first, second);
  else
    first();
}

void Adam::step() {
  t += 1.0f;
  const float c1 = 1.0f - std::pow(b1_, t), c2 = 1.0f - std::pow(b2_, t);
  // elements [begin, end) of tensor i, in blocks of 1024 (multiples of 16 from the tensor's
  // aligned start) that stay in the L1 cache through the three statements
  for_each_part([&](int, size_t i, Eigen::Index begin, Eigen::Index end) {
    for (Eigen::Index b = begin; b < end; b += 1024) {
      const Eigen::Index n = std::min<Eigen::Index>(1024, end - b);
      auto w = Eigen::Map<Vec>(params_[i].value + b, n), g = Eigen::Map<Vec>(params_[i].grad + b, n);
      auto m = m_[i].segment(b, n), v = v_[i].segment(b, n);
      m = b1_ * m + (1.0f - b1_) * g;
      v = b2_ * v + (1.0f - b2_) * g.cwiseAbs2();
      // PyTorch: p -= lr * m_hat / (sqrt(v_hat) + eps)
      w.array() -= lr * (m.array() / c1) / ((v.array() / c2).sqrt() + eps_);
    }
  });
}

double Adam::grad_squared_norm() {
  double s[2] = {0, 0};
  for_each_part([&](int part, size_t i, Eigen::Index begin, Eigen::Index end) {
    s[part] += Eigen::Map<const Vec>(params_[i].grad + begin, end - begin).squaredNorm();
  });
  return s[0] + s[1];
}

void Adam::zero_grad() {
  for_each_part([&](int, size_t i, Eigen::Index begin, Eigen::Index end) {
    Eigen::Map<Vec>(params_[i].grad + begin, end - begin).setZero();
  });
}

}  // namespace ductile::nn
