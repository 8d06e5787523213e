#include "agents/nn.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "agents/pair_runner.hpp"

using namespace ductile;
using namespace ductile::nn;

namespace {

// central differences of a scalar loss with respect to every entry of `x` (double accumulation)
Mat numeric_gradient(const std::function<double()>& loss, float* x, Eigen::Index n, float eps = 1e-2f) {
  Mat g(n, 1);
  for (Eigen::Index i = 0; i < n; ++i) {
    const float keep = x[i];
    x[i] = keep + eps;
    const double lp = loss();
    x[i] = keep - eps;
    const double lm = loss();
    x[i] = keep;
    g(i) = static_cast<float>((lp - lm) / (2.0 * eps));
  }
  return g;
}

// a smooth scalar loss of the network output: sum of w .* y
double weighted_sum(const Mat& y, const Mat& w) { return (y.cast<double>().array() * w.cast<double>().array()).sum(); }

}  // namespace

TEST(NN, PyTorchDefaultInitialisationBounds) {
  Rng rng(1);
  Linear l(64, 10, rng);
  const float bound = 1.0f / 8.0f;
  EXPECT_LE(l.W.cwiseAbs().maxCoeff(), bound);
  EXPECT_LE(l.b.cwiseAbs().maxCoeff(), bound);
  EXPECT_GT(l.W.cwiseAbs().maxCoeff(), 0.9f * bound);  // spread over the whole interval
}

class GradientCheck : public ::testing::TestWithParam<std::tuple<Activation, Activation>> {};

TEST_P(GradientCheck, EveryParameterAndTheInputMatchFiniteDifferences) {
  const auto [hidden, out] = GetParam();
  Rng rng(3);
  MLP net(4, {7, 5}, 3, hidden, out, rng);
  Mat x = Mat::Random(4, 6), w = Mat::Random(3, 6);
  // keep ReLU inputs away from the kink
  auto loss = [&] { return weighted_sum(net.predict(x), w); };
  net.zero_grad();
  net.forward(x);
  const Mat dx = net.backward(w);
  const Mat ndx = numeric_gradient(loss, x.data(), x.size(), 1e-3f);
  EXPECT_LT((Eigen::Map<const Mat>(dx.data(), dx.size(), 1) - ndx).cwiseAbs().maxCoeff(), 2e-3f);
  for (auto& p : net.params("net")) {
    const Mat num = numeric_gradient(loss, p.value, p.size, 1e-3f);
    const Mat ana = Eigen::Map<const Mat>(p.grad, p.size, 1);
    EXPECT_LT((ana - num).cwiseAbs().maxCoeff(), 2e-3f) << p.name;
  }
}

// sum(w .* y) of a network with layer normalisation, computed in double from parameters given by
// name (the tensors of MLP::params, cast), independently of the network's own passes: finite
// differences of it are exact enough to step over no ReLU kink
double reference_loss(const std::map<std::string, Eigen::VectorXd>& p, int layers, const Eigen::MatrixXd& x,
                      const Eigen::MatrixXd& w, Activation hidden) {
  Eigen::MatrixXd h = x;
  for (int l = 0; l < layers; ++l) {
    const std::string base = "net." + std::to_string(l);
    const Eigen::VectorXd& b = p.at(base + ".bias");
    // stored (in x out) row-major, which is (out x in) column-major
    const Eigen::Map<const Eigen::MatrixXd> W(p.at(base + ".weight").data(), b.size(), h.rows());
    Eigen::MatrixXd z = W * h;
    z.colwise() += b;
    if (l + 1 < layers) {
      for (Eigen::Index j = 0; j < z.cols(); ++j) {
        const double mean = z.col(j).mean();
        const double var = (z.col(j).array() - mean).square().mean();
        z.col(j) = ((z.col(j).array() - mean) / std::sqrt(var + 1e-5)).matrix();
        z.col(j) = z.col(j).cwiseProduct(p.at(base + ".norm.weight")) + p.at(base + ".norm.bias");
      }
      z = hidden == Activation::ReLU ? Eigen::MatrixXd(z.cwiseMax(0.0)) : Eigen::MatrixXd(z.array().tanh().matrix());
    }
    h = z;
  }
  return (h.array() * w.array()).sum();
}

TEST(NN, LayerNormGradientsMatchFiniteDifferences) {
  for (const Activation hidden : {Activation::ReLU, Activation::Tanh}) {
    SCOPED_TRACE(hidden == Activation::ReLU ? "ReLU" : "tanh");
    Rng rng(5);
    MLP net(4, {7, 5}, 2, hidden, Activation::Identity, rng, true);
    ASSERT_TRUE(net.layer_norm());
    // gains and biases away from their start, so that their gradients are not special
    for (auto& p : net.params("net"))
      if (p.name.find(".norm.") != std::string::npos)
        for (Eigen::Index i = 0; i < p.size; ++i) p.value[i] += 0.3f * std::sin(1.0f + i + p.size);
    const Mat x = Mat::Random(4, 6), w = Mat::Random(2, 6);
    std::map<std::string, Eigen::VectorXd> ref;
    for (auto& p : net.params("net")) ref[p.name] = Eigen::Map<const Vec>(p.value, p.size).cast<double>();
    const Eigen::MatrixXd xd = x.cast<double>(), wd = w.cast<double>();
    const auto loss = [&] { return reference_loss(ref, 3, xd, wd, hidden); };
    const auto central = [&](double& v) {
      const double keep = v, h = 1e-6;
      v = keep + h;
      const double lp = loss();
      v = keep - h;
      const double lm = loss();
      v = keep;
      return (lp - lm) / (2 * h);
    };
    net.zero_grad();
    const Mat y = net.forward(x);
    EXPECT_LT((y - net.predict(x)).cwiseAbs().maxCoeff(), 1e-6f) << "forward and predict agree";
    EXPECT_NEAR(weighted_sum(y, w), loss(), 1e-4) << "the network computes the reference's function";
    const Mat dx = net.backward(w);
    Eigen::MatrixXd xv = xd;
    const auto input_loss = [&] { return reference_loss(ref, 3, xv, wd, hidden); };
    for (Eigen::Index i = 0; i < xv.size(); ++i) {
      const double keep = xv.data()[i];
      xv.data()[i] = keep + 1e-6;
      const double lp = input_loss();
      xv.data()[i] = keep - 1e-6;
      const double lm = input_loss();
      xv.data()[i] = keep;
      EXPECT_NEAR(dx.data()[i], (lp - lm) / 2e-6, 1e-4) << "input " << i;
    }
    int norms = 0;
    for (auto& p : net.params("net")) {
      norms += p.name.find(".norm.") != std::string::npos;
      Eigen::VectorXd& v = ref[p.name];
      for (Eigen::Index i = 0; i < p.size; ++i) EXPECT_NEAR(p.grad[i], central(v[i]), 1e-4) << p.name << " " << i;
    }
    EXPECT_EQ(norms, 4) << "a gain and a bias per hidden layer";
  }
}

TEST(NN, LayerNormNormalisesEachSampleOverItsFeatures) {
  // independently of the layer: with gain 1 and bias 0, the first hidden layer's pre-activation
  // has mean 0 and variance 1 / (1 + eps / var) over its features, for every sample
  Rng rng(6);
  MLP net(3, {64}, 1, Activation::Identity, Activation::Identity, rng, true);
  const Mat x = 10.0f * Mat::Random(3, 5);
  Tape tape;
  net.forward(x, tape);
  const Linear& L = net.layers()[0];
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    Eigen::VectorXd z = (L.W * x.col(j) + L.b).cast<double>();
    const double mean = z.mean(), var = (z.array() - mean).square().mean();
    const Eigen::VectorXd want = (z.array() - mean) / std::sqrt(var + 1e-5);
    EXPECT_LT((tape.outputs[0].col(j).cast<double>() - want).cwiseAbs().maxCoeff(), 1e-5) << j;
    EXPECT_NEAR(tape.outputs[0].col(j).cast<double>().mean(), 0.0, 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(Activations, GradientCheck,
                         ::testing::Values(std::tuple{Activation::ReLU, Activation::Identity},
                                           std::tuple{Activation::ReLU, Activation::Tanh},
                                           std::tuple{Activation::Tanh, Activation::Identity},
                                           std::tuple{Activation::Tanh, Activation::Tanh}));

TEST(NN, BackwardWithoutParameterGradientsLeavesThemAlone) {
  Rng rng(4);
  MLP net(3, {4}, 2, Activation::ReLU, Activation::Identity, rng);
  net.zero_grad();
  const Mat x = Mat::Random(3, 5);
  net.forward(x);
  const Mat a = net.backward(Mat::Ones(2, 5), false);
  for (auto& p : net.params("n")) EXPECT_EQ(Eigen::Map<const Mat>(p.grad, p.size, 1).cwiseAbs().maxCoeff(), 0.0f);
  net.forward(x);
  EXPECT_TRUE(a.isApprox(net.backward(Mat::Ones(2, 5))));
}

TEST(NN, AdamStepMatchesHandComputedValues) {
  float w[2] = {1.0f, -2.0f}, g[2] = {0.5f, -0.25f};
  Adam opt({{"w", w, g, 2, {2}}}, 0.1f);
  opt.step();
  // step 1: m_hat = g, v_hat = g^2, so w -= lr * g / (|g| + eps)
  EXPECT_NEAR(w[0], 1.0f - 0.1f * 0.5f / (0.5f + 1e-8f), 1e-6);
  EXPECT_NEAR(w[1], -2.0f + 0.1f * 0.25f / (0.25f + 1e-8f), 1e-6);
  g[0] = 1.0f;
  g[1] = 0.0f;
  opt.step();
  // step 2 by hand: m = 0.9 * 0.05 + 0.1 * 1 = 0.145 (w0), v = 0.999 * 0.00025 + 0.001 = 0.00124975
  const double m = 0.9 * 0.05 + 0.1 * 1.0, v = 0.999 * 0.00025 + 0.001;
  const double mh = m / (1 - 0.81), vh = v / (1 - 0.999 * 0.999);
  EXPECT_NEAR(w[0], 0.9 - 0.1 * mh / (std::sqrt(vh) + 1e-8), 1e-5);
}

TEST(NN, SoftUpdateIsPolyakAveraging) {
  Rng rng(5);
  MLP a(2, {3}, 1, Activation::ReLU, Activation::Identity, rng),
      b(2, {3}, 1, Activation::ReLU, Activation::Identity, rng);
  const Mat before = b.layers()[0].W;
  b.soft_update_from(a, 0.25f);
  EXPECT_TRUE(b.layers()[0].W.isApprox(0.25f * a.layers()[0].W + 0.75f * before));
  b.soft_update_from(a, 1.0f);
  EXPECT_TRUE(b.layers()[1].b.isApprox(a.layers()[1].b));
}

// The buffered forward and backward against a reference written with plain loops in double
// precision, for every activation, over repeated calls with two batch sizes (buffers reused and
// resized): within 1e-6 relative to the largest value.
TEST(NN, BufferedPassesMatchAPlainLoopReference) {
  for (Activation act : {Activation::ReLU, Activation::Tanh, Activation::Identity}) {
    Rng rng(11);
    MLP net(6, {9, 7}, 3, act, Activation::Tanh, rng);
    for (int batch : {5, 12, 5}) {
      const Mat x = Mat::Random(6, batch), w = Mat::Random(3, batch);
      // reference forward: keep every layer's input, in double
      std::vector<Eigen::MatrixXd> h = {x.cast<double>()};
      for (size_t l = 0; l < net.layers().size(); ++l) {
        const Linear& L = net.layers()[l];
        Eigen::MatrixXd y(L.W.rows(), batch);
        const Activation a = l + 1 == net.layers().size() ? Activation::Tanh : act;
        for (int b = 0; b < batch; ++b)
          for (Eigen::Index o = 0; o < L.W.rows(); ++o) {
            double s = L.b[o];
            for (Eigen::Index i = 0; i < L.W.cols(); ++i) s += double(L.W(o, i)) * h.back()(i, b);
            y(o, b) = a == Activation::ReLU ? std::max(s, 0.0) : a == Activation::Tanh ? std::tanh(s) : s;
          }
        h.push_back(y);
      }
      // reference backward of sum(w .* y)
      std::vector<Eigen::MatrixXd> dW(net.layers().size());
      Eigen::MatrixXd g = w.cast<double>();
      for (size_t k = net.layers().size(); k-- > 0;) {
        const Activation a = k + 1 == net.layers().size() ? Activation::Tanh : act;
        for (Eigen::Index i = 0; i < g.size(); ++i) {
          const double y = h[k + 1].data()[i];
          g.data()[i] *= a == Activation::ReLU ? (y > 0 ? 1.0 : 0.0) : a == Activation::Tanh ? 1 - y * y : 1.0;
        }
        dW[k] = g * h[k].transpose();
        g = net.layers()[k].W.cast<double>().transpose() * g;
      }
      net.zero_grad();
      const Mat y = net.forward(x);
      const Mat dx = net.backward(w);
      auto close = [](const Mat& got, const Eigen::MatrixXd& want) {
        return (got.cast<double>() - want).cwiseAbs().maxCoeff() <= 1e-6 * std::max(1.0, want.cwiseAbs().maxCoeff());
      };
      EXPECT_TRUE(close(y, h.back())) << "forward, batch " << batch;
      EXPECT_TRUE(close(dx, g)) << "input gradient, batch " << batch;
      for (size_t k = 0; k < dW.size(); ++k) EXPECT_TRUE(close(net.layers()[k].dL_dW, dW[k])) << "layer " << k;
    }
  }
}

// A network large enough to share its products between two cores (set_parallel) against the same
// network unshared: forward, both backward modes, without the input gradient, and an Adam step, for
// batch sizes that cut evenly and not (the first layer is shared at batch 100 only). Bit for bit:
// the batch is cut at a multiple of 4 columns, the width of Eigen's GEMM kernel on x86, so each
// column gets the sums of the whole product, and Adam's tensors at multiples of 16 elements. The
// gradient norm, summed in two halves, within 1e-6. And work was handed over.
TEST(NN, TwoCorePassesMatchTheOneCorePasses) {
  for (const bool layer_norm : {false, true}) {
    SCOPED_TRACE(layer_norm ? "with layer normalisation" : "without layer normalisation");
    Rng rng(21);
    MLP one(24, {256, 160}, 2, Activation::ReLU, Activation::Tanh, rng, layer_norm);
    MLP two = one;
    two.set_parallel(true);
    Adam opt_one(one.params("n"), 1e-3f), opt_two(two.params("n"), 1e-3f);
    opt_two.set_parallel(true);
    auto close = [](const Mat& got, const Mat& want) {
      return got.rows() == want.rows() && got.cols() == want.cols() && (got.array() == want.array()).all();
    };
    for (int batch : {100, 70, 37}) {
      const Mat x = Mat::Random(24, batch), w = Mat::Random(2, batch);
      const long long jobs_before = ductile::PairRunner::instance().jobs();
      const Mat y1 = one.forward(x), y2 = two.forward(x);
      EXPECT_TRUE(close(y2, y1)) << "forward, batch " << batch;
      // parameter and input gradients
      opt_one.zero_grad();
      opt_two.zero_grad();
      const Mat dx1 = one.backward(w), dx2 = two.backward(w);
      EXPECT_TRUE(close(dx2, dx1)) << "input gradient, batch " << batch;
      for (size_t k = 0; k < one.layers().size(); ++k) {
        EXPECT_TRUE(close(two.layers()[k].dL_dW, one.layers()[k].dL_dW)) << "layer " << k << ", batch " << batch;
        EXPECT_TRUE(close(two.layers()[k].dL_db, one.layers()[k].dL_db)) << "layer " << k << ", batch " << batch;
      }
      for (size_t k = 0; k < one.params("n").size(); ++k) {
        const ParamRef p1 = one.params("n")[k], p2 = two.params("n")[k];
        EXPECT_TRUE(close(Eigen::Map<const Mat>(p2.grad, p2.size, 1), Eigen::Map<const Mat>(p1.grad, p1.size, 1)))
            << p1.name << ", batch " << batch;
      }
      EXPECT_NEAR(opt_two.grad_squared_norm(), opt_one.grad_squared_norm(), 1e-6 * opt_one.grad_squared_norm());
      // the input gradient alone
      const Mat ix1 = one.backward(w, false), ix2 = two.backward(w, false);
      EXPECT_TRUE(close(ix2, ix1)) << "input gradient only, batch " << batch;
      // the parameter gradients alone: the same as with the input gradient
      std::vector<Mat> keep;
      for (const auto& L : two.layers()) keep.push_back(L.dL_dW);
      opt_two.zero_grad();
      two.backward(w, true, false);
      for (size_t k = 0; k < keep.size(); ++k)
        EXPECT_TRUE(close(two.layers()[k].dL_dW, keep[k])) << "without the input gradient, layer " << k;
      opt_one.step();
      opt_two.step();
      for (size_t k = 0; k < one.layers().size(); ++k)
        EXPECT_TRUE(close(two.layers()[k].W, one.layers()[k].W)) << "Adam, layer " << k << ", batch " << batch;
      if (ductile::g_pairs_parallel) {
        EXPECT_GT(ductile::PairRunner::instance().jobs(), jobs_before) << "nothing ran on the second core";
      }
    }
  }
}

// matrix products are blocked for the same cache sizes on every CPU (agents/nn.cpp), so that a
// machine with other caches does not train to other numbers
TEST(NN, MatrixProductsUseFixedCacheSizes) {
  EXPECT_EQ(Eigen::l1CacheSize(), std::ptrdiff_t{32} << 10);
  EXPECT_EQ(Eigen::l2CacheSize(), std::ptrdiff_t{512} << 10);
  EXPECT_EQ(Eigen::l3CacheSize(), std::ptrdiff_t{32} << 20);  // Eigen reads 256 MiB on the development VM
}
