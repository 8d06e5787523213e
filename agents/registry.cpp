#include "agents/registry.hpp"

#include <limits>

namespace ductile {

void bind(Settings& s, AgentConfigs& c) {
  const double big = 1e9;
  auto common = [&](const std::string& p, double& discount, int& batch, int& min_steps, int& ups, double& tau,
                    double& actor_lr, double& critic_lr, int& h1, int& h2, bool& critic_layer_norm) {
    const auto key = [&](const char* k) { return p + "." + k; };  // Settings copies the key
    s.add(key("discount").c_str(), discount, 0.0, 1.0, "-", "discount gamma");
    s.add(key("batch_size").c_str(), batch, 1, 100000, "-", "transitions per update");
    s.add(key("min_steps_learn").c_str(), min_steps, 0, big, "-", "environment steps before the first update");
    s.add(key("updates_per_step").c_str(), ups, 1, 1000, "-", "gradient updates per environment step");
    s.add(key("tau").c_str(), tau, 0.0, 1.0, "-", "target averaging rate");
    s.add(key("actor_lr").c_str(), actor_lr, 0.0, 1.0, "-", "Adam learning rate of the actor");
    s.add(key("critic_lr").c_str(), critic_lr, 0.0, 1.0, "-", "Adam learning rate of the critics");
    s.add(key("hidden1").c_str(), h1, 1, 100000, "-", "first hidden layer size");
    s.add(key("hidden2").c_str(), h2, 1, 100000, "-", "second hidden layer size");
    s.add(key("critic_layer_norm").c_str(), critic_layer_norm, 0, 1, "-",
          "LayerNorm after each hidden layer of the critics");
  };
  DdpgConfig& d = c.ddpg;
  common("ddpg", d.discount, d.batch_size, d.min_steps_learn, d.updates_per_step, d.tau, d.actor_lr, d.critic_lr,
         d.hidden1, d.hidden2, d.critic_layer_norm);
  s.add("ddpg.policy_delay", d.policy_delay, 1, 1000, "-", "actor and target update interval");
  s.add("ddpg.action_std", d.action_std, 0.0, 10.0, "-", "exploration noise std");
  Td3Config& t = c.td3;
  common("td3", t.discount, t.batch_size, t.min_steps_learn, t.updates_per_step, t.tau, t.actor_lr, t.critic_lr,
         t.hidden1, t.hidden2, t.critic_layer_norm);
  s.add("td3.policy_delay", t.policy_delay, 1, 1000, "-", "actor and target update interval");
  s.add("td3.action_std", t.action_std, 0.0, 10.0, "-", "exploration noise std");
  s.add("td3.pretrain_std", t.pretrain_std, 0.0, 10.0, "-", "exploration noise std before learning starts");
  s.add("td3.target_noise_std", t.target_noise_std, 0.0, 10.0, "-", "target policy smoothing noise std");
  s.add("td3.target_noise_clip", t.target_noise_clip, 0.0, 10.0, "-", "target policy smoothing noise clip");
  SacConfig& a = c.sac;
  common("sac", a.discount, a.batch_size, a.min_steps_learn, a.updates_per_step, a.tau, a.actor_lr, a.critic_lr,
         a.hidden1, a.hidden2, a.critic_layer_norm);
  s.add("sac.initial_alpha", a.initial_alpha, 1e-8, 1e8, "-", "starting temperature");
  s.add("sac.pretrain_std", a.pretrain_std, 0.0, 10.0, "-", "exploration std before learning starts");
  s.add("sac.reward_scale", a.reward_scale, 0.0, 1e6, "-", "rewards are multiplied by this in the critics' targets");
}

const std::vector<std::string>& algorithm_names() {
  static const std::vector<std::string> names = {"ddpg", "td3", "sac"};
  return names;
}

std::unique_ptr<Agent> make_agent(const std::string& algo, const AgentConfigs& c, int obs_dim, int act_dim,
                                  uint64_t seed) {
  if (algo == "ddpg") return std::make_unique<Ddpg>(c.ddpg, obs_dim, act_dim, seed);
  if (algo == "td3") return std::make_unique<Td3>(c.td3, obs_dim, act_dim, seed);
  if (algo == "sac") return std::make_unique<Sac>(c.sac, obs_dim, act_dim, seed);
  throw ConfigError("unknown algorithm '" + algo + "' (ddpg, td3 or sac)");
}

CriticFit fit_critic(nn::MLP& q, nn::Adam& opt, const nn::Mat& x, const Eigen::RowVectorXf& y, CriticScratch& s) {
  critic_forward(q, x, s);
  return fit_critic(q, opt, y, s);
}

void critic_forward(nn::MLP& q, const nn::Mat& x, CriticScratch& s) { s.qv = q.forward(x).row(0); }

CriticFit fit_critic(nn::MLP& q, nn::Adam& opt, const Eigen::RowVectorXf& y, CriticScratch& s) {
  const float B = static_cast<float>(y.size());
  opt.zero_grad();
  s.err = s.qv - y;
  s.dy = 2.0f / B * s.err;
  q.backward(s.dy, true, false);  // no input gradient
  CriticFit f;
  f.grad_norm = grad_norm(opt);
  opt.step();
  f.loss = s.err.squaredNorm() / B;
  f.q_mean = s.qv.mean();
  return f;
}

float grad_norm(nn::Adam& opt) { return static_cast<float>(std::sqrt(opt.grad_squared_norm())); }

void append_adam(std::vector<nn::ParamRef>& out, nn::Adam& opt, const std::string& name) {
  for (size_t i = 0; i < opt.params().size(); ++i) {
    const auto& p = opt.params()[i];
    out.push_back({name + ".m." + p.name, opt.m()[i].data(), nullptr, p.size, p.shape});
    out.push_back({name + ".v." + p.name, opt.v()[i].data(), nullptr, p.size, p.shape});
  }
  out.push_back({name + ".step", &opt.t, &opt.t_grad, 1, {1}});
}

}  // namespace ductile
