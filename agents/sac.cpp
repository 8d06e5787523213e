// SAC: soft Q targets with the policy's entropy, a reparameterised squashed Gaussian actor, and a
// temperature alpha learned to keep the entropy near -dim(A).
#include "agents/sac.hpp"

#include <algorithm>
#include <cmath>

namespace ductile {

using nn::Activation;
using nn::Mat;

namespace {
constexpr float kHalfLog2Pi = 0.91893853320467274f;
constexpr float kLog2 = 0.69314718055994531f;
inline float softplus(float x) { return x > 20 ? x : std::log1p(std::exp(x)); }
}  // namespace

SquashedSample squashed_gaussian(const Mat& mean, const Mat& raw, const Mat& eps, double lo, double hi) {
  SquashedSample s;
  squashed_gaussian_into(mean, raw, eps, lo, hi, s);
  return s;
}

void squashed_gaussian_into(const Eigen::Ref<const Mat>& mean, const Eigen::Ref<const Mat>& raw, const Mat& eps,
                            double lo, double hi, SquashedSample& s) {
  s.log_std = raw.cwiseMax(static_cast<float>(lo)).cwiseMin(static_cast<float>(hi));
  s.sigma = s.log_std.array().exp().matrix();
  s.eps = eps;
  s.u = mean + s.sigma.cwiseProduct(eps);
  s.action = s.u.array().tanh().matrix();
  s.log_prob.setZero(mean.cols());
  for (Eigen::Index b = 0; b < mean.cols(); ++b)
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      const float u = s.u(i, b), e = eps(i, b);
      s.log_prob[b] += -0.5f * e * e - s.log_std(i, b) - kHalfLog2Pi - 2.0f * (kLog2 - u - softplus(-2.0f * u));
    }
}

void squashed_gaussian_backward(const SquashedSample& s, const Eigen::Ref<const Mat>& raw, const Mat& dL_da,
                                const Eigen::RowVectorXf& dL_dlogp, double lo, double hi, Mat& dmean, Mat& dls) {
  // d log p / d u = 2 tanh(u) = 2 a; u = mean + sigma eps with eps fixed
  dmean.resize(s.u.rows(), s.u.cols());
  dls.resize(s.u.rows(), s.u.cols());
  for (Eigen::Index b = 0; b < s.u.cols(); ++b)
    for (Eigen::Index i = 0; i < s.u.rows(); ++i) {
      const float a = s.action(i, b), se = s.sigma(i, b) * s.eps(i, b);
      const float du = dL_da(i, b) * (1.0f - a * a) + dL_dlogp[b] * 2.0f * a;
      dmean(i, b) = du;
      const bool inside = raw(i, b) > lo && raw(i, b) < hi;
      dls(i, b) = inside ? du * se - dL_dlogp[b] : 0.0f;
    }
}

Sac::Sac(const SacConfig& c, int obs_dim, int act_dim, uint64_t seed)
    : Agent(obs_dim, act_dim, c),
      c_(c),
      init_rng_(seed),
      actor_(obs_dim, {c.hidden1, c.hidden2}, 2 * act_dim, Activation::ReLU, Activation::Identity, init_rng_),
      q1_(obs_dim + act_dim, {c.hidden1, c.hidden2}, 1, Activation::ReLU, Activation::Identity, init_rng_,
          c.critic_layer_norm),
      q1_t_(q1_),
      q2_(obs_dim + act_dim, {c.hidden1, c.hidden2}, 1, Activation::ReLU, Activation::Identity, init_rng_,
          c.critic_layer_norm),
      q2_t_(q2_),
      actor_opt_(actor_.params("actor"), static_cast<float>(c.actor_lr)),
      q1_opt_(q1_.params("q1"), static_cast<float>(c.critic_lr)),
      q2_opt_(q2_.params("q2"), static_cast<float>(c.critic_lr)),
      log_alpha_(static_cast<float>(std::log(c.initial_alpha))),
      alpha_opt_({{"log_alpha", &log_alpha_, &log_alpha_grad_, 1, {1}}}, static_cast<float>(c.critic_lr)),
      target_entropy_(std::isnan(c.target_entropy) ? -static_cast<float>(act_dim)
                                                   : static_cast<float>(c.target_entropy)) {
  share_two_cores(large_networks(c), {&actor_, &q1_, &q1_t_, &q2_, &q2_t_}, {&actor_opt_, &q1_opt_, &q2_opt_});
}

Eigen::VectorXf Sac::act_deterministic(const Eigen::Ref<const Eigen::VectorXf>& obs) {
  return actor_.predict(obs).topRows(act_dim_).array().tanh().matrix();
}

Eigen::VectorXf Sac::act_explore(const Eigen::Ref<const Eigen::VectorXf>& obs, bool pretrain, Rng& rng) {
  const Mat out = actor_.predict(obs);
  Eigen::VectorXf a(act_dim_);
  for (int i = 0; i < act_dim_; ++i) {
    const double ls = std::clamp<double>(out(act_dim_ + i, 0), c_.log_std_min, c_.log_std_max);
    const double sd = pretrain ? c_.pretrain_std : std::exp(ls);
    a[i] = static_cast<float>(std::tanh(out(i, 0) + sd * rng.normal()));
  }
  return a;
}

void Sac::sample(const Mat& out, Rng& rng, SquashedSample& s, Mat* raw_out) {
  s_.eps.resize(act_dim_, out.cols());
  for (Eigen::Index i = 0; i < s_.eps.size(); ++i) s_.eps.data()[i] = static_cast<float>(rng.normal());
  if (raw_out) *raw_out = out.bottomRows(act_dim_);
  squashed_gaussian_into(out.topRows(act_dim_), out.bottomRows(act_dim_), s_.eps, c_.log_std_min, c_.log_std_max, s);
}

UpdateStats Sac::update(const Batch& b, Rng& rng) {
  UpdateStats st;
  const float B = static_cast<float>(b.reward.size());
  const float alpha = std::exp(log_alpha_);
  // soft target: y = r + gamma (1 - terminated) (min Q'(s', a') - alpha log pi(a' | s'));
  // every intermediate lives in s_, sized by the first batch: an update allocates nothing
  // for large networks, pairs of passes (through different networks, or the actor's at two
  // batches) run on two cores, and the large products of the rest are shared by the cores: each
  // job writes only its own results, so they are those of running the jobs one after the other
  const bool parallel = large_networks(c_);
  // the actor's passes at the next observations (for the targets) and at these (for its update,
  // kept for its backward pass; the critics' fits do not touch the actor)
  const Mat* out[2] = {nullptr, nullptr};
  run_pair(
      parallel, [&] { out[0] = &actor_.forward(b.next_obs, s_.next_tape); }, [&] { out[1] = &actor_.forward(b.obs); });
  sample(*out[0], rng, s_.next, nullptr);
  concat_rows_into(s_.x2, b.next_obs, s_.next.action);
  run_pair(
      parallel, [&] { s_.qt1 = q1_t_.forward(s_.x2).row(0); }, [&] { s_.qt2 = q2_t_.forward(s_.x2).row(0); });
  s_.qmin = s_.qt1.cwiseMin(s_.qt2);
  s_.y = static_cast<float>(c_.reward_scale) * b.reward.transpose().array() +
         static_cast<float>(c_.discount) * (1.0f - b.terminated.transpose().array()) *
             (s_.qmin.array() - alpha * s_.next.log_prob.array());
  concat_rows_into(s_.x, b.obs, b.act);
  // the policy's sample, next in the random stream
  actor_opt_.zero_grad();
  sample(*out[1], rng, s_.cur, &s_.raw);
  const SquashedSample& cur = s_.cur;
  concat_rows_into(s_.xa, b.obs, cur.action);
  s_.ones.setConstant(1, b.obs.cols(), 1.0f);
  // each critic's fit, then its value and its gradient in the action at the policy's sample
  CriticFit fit[2];
  const Mat* dx[2] = {nullptr, nullptr};
  run_pair(
      parallel,
      [&] {
        fit[0] = fit_critic(q1_, q1_opt_, s_.x, s_.y, s_.critic[0]);
        s_.v1 = q1_.forward(s_.xa).row(0);
        dx[0] = &q1_.backward(s_.ones, false);
      },
      [&] {
        fit[1] = fit_critic(q2_, q2_opt_, s_.x, s_.y, s_.critic[1]);
        s_.v2 = q2_.forward(s_.xa).row(0);
        dx[1] = &q2_.backward(s_.ones, false);
      });
  st.critic_loss = fit[0].loss + fit[1].loss;
  st.q_mean = fit[0].q_mean;
  st.critic_grad_norm = fit[0].grad_norm;
  // policy: minimise mean(alpha log pi(a~|s) - min Q(s, a~)), a~ reparameterised
  const Mat& dx1 = *dx[0];
  const Mat& dx2 = *dx[1];
  s_.dL_da.resize(act_dim_, b.obs.cols());
  for (Eigen::Index k = 0; k < b.obs.cols(); ++k)
    s_.dL_da.col(k) = -(s_.v1[k] <= s_.v2[k] ? dx1.col(k) : dx2.col(k)).bottomRows(act_dim_) / B;
  s_.dL_dlogp.setConstant(b.obs.cols(), alpha / B);
  squashed_gaussian_backward(cur, s_.raw, s_.dL_da, s_.dL_dlogp, c_.log_std_min, c_.log_std_max, s_.dmean, s_.dls);
  concat_rows_into(s_.dout, s_.dmean, s_.dls);
  actor_.backward(s_.dout, true, false);
  st.actor_grad_norm = grad_norm(actor_opt_);
  actor_opt_.step();
  st.actor_loss = (alpha * cur.log_prob.array() - s_.v1.cwiseMin(s_.v2).array()).mean();
  st.entropy = -cur.log_prob.mean();
  // temperature: minimise -mean(log_alpha (log pi + target_entropy))
  log_alpha_grad_ = -(cur.log_prob.array() + target_entropy_).mean();
  alpha_opt_.step();
  st.alpha = std::exp(log_alpha_);
  const float tau = static_cast<float>(c_.tau);
  run_pair(
      parallel, [&] { q1_t_.soft_update_from(q1_, tau); }, [&] { q2_t_.soft_update_from(q2_, tau); });
  return st;
}

std::vector<nn::ParamRef> Sac::tensors() {
  std::vector<nn::ParamRef> t;
  const std::pair<nn::MLP*, const char*> nets[] = {
      {&actor_, "actor"}, {&q1_, "q1"}, {&q1_t_, "q1_target"}, {&q2_, "q2"}, {&q2_t_, "q2_target"}};
  for (const auto& [net, name] : nets)
    for (auto& p : net->params(name)) t.push_back(p);
  append_adam(t, actor_opt_, "adam.actor");
  append_adam(t, q1_opt_, "adam.q1");
  append_adam(t, q2_opt_, "adam.q2");
  t.push_back({"log_alpha", &log_alpha_, &log_alpha_grad_, 1, {1}});
  append_adam(t, alpha_opt_, "adam.alpha");
  return t;
}

}  // namespace ductile
