#include "agents/nn.hpp"

#include <chrono>
#include <cmath>

namespace ductile::nn {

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

void activate(Mat& y, Activation a) {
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
}  // namespace

MLP::MLP(int in, const std::vector<int>& hidden, int out, Activation hidden_act, Activation out_act, Rng& rng)
    : in_(in), out_(out), hidden_act_(hidden_act), out_act_(out_act) {
  int prev = in;
  for (int h : hidden) {
    layers_.emplace_back(prev, h, rng);
    prev = h;
  }
  layers_.emplace_back(prev, out, rng);
  outputs_.resize(layers_.size());
  grad_in_.resize(layers_.size());
}

const Mat& MLP::forward(const Eigen::Ref<const Mat>& x) {
  input_ = x;  // the same shape as last time: no allocation
  for (size_t l = 0; l < layers_.size(); ++l) {
    Mat& y = outputs_[l];
    product([&] { y.noalias() = layers_[l].W * (l == 0 ? input_ : outputs_[l - 1]); });
    y.colwise() += layers_[l].b;
    activate(y, l + 1 == layers_.size() ? out_act_ : hidden_act_);
  }
  return outputs_.back();
}

Mat MLP::predict(const Eigen::Ref<const Mat>& x) const {
  Mat h = x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    Mat y = layers_[l].W * h;
    y.colwise() += layers_[l].b;
    activate(y, l + 1 == layers_.size() ? out_act_ : hidden_act_);
    h.swap(y);
  }
  return h;
}

const Mat& MLP::backward(const Eigen::Ref<const Mat>& dL_dy, bool param_grads) {
  grad_out_ = dL_dy;
  for (size_t k = layers_.size(); k-- > 0;) {
    Mat& g = k + 1 == layers_.size() ? grad_out_ : grad_in_[k + 1];  // dL/d(output of layer k)
    activate_backward(g, outputs_[k], k + 1 == layers_.size() ? out_act_ : hidden_act_);
    const Mat& in = k == 0 ? input_ : outputs_[k - 1];
    if (param_grads) {
      product([&] { layers_[k].dL_dW.noalias() += g * in.transpose(); });
      layers_[k].dL_db += g.rowwise().sum();
    }
    product([&] { grad_in_[k].noalias() = layers_[k].W.transpose() * g; });
  }
  return grad_in_[0];
}

void MLP::zero_grad() {
  for (auto& l : layers_) {
    l.dL_dW.setZero();
    l.dL_db.setZero();
  }
}

void MLP::soft_update_from(const MLP& src, float tau) {
  for (size_t l = 0; l < layers_.size(); ++l) {
    layers_[l].W = tau * src.layers_[l].W + (1.0f - tau) * layers_[l].W;
    layers_[l].b = tau * src.layers_[l].b + (1.0f - tau) * layers_[l].b;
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

void Adam::step() {
  t += 1.0f;
  const float c1 = 1.0f - std::pow(b1_, t), c2 = 1.0f - std::pow(b2_, t);
  for (size_t i = 0; i < params_.size(); ++i) {
    Eigen::Map<Vec> w(params_[i].value, params_[i].size), g(params_[i].grad, params_[i].size);
    m_[i] = b1_ * m_[i] + (1.0f - b1_) * g;
    v_[i] = b2_ * v_[i] + (1.0f - b2_) * g.cwiseAbs2();
    // PyTorch: p -= lr * m_hat / (sqrt(v_hat) + eps)
    w.array() -= lr * (m_[i].array() / c1) / ((v_[i].array() / c2).sqrt() + eps_);
  }
}

void Adam::zero_grad() {
  for (auto& p : params_) Eigen::Map<Vec>(p.grad, p.size).setZero();
}

}  // namespace ductile::nn
