// ductile — the wire environment with Gymnasium's semantics (see gym_env.hpp).
#include "python/src/gym_env.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "agents/trainer.hpp"
#include "core/task/goal.hpp"
#include "core/util/io.hpp"
#include "core/util/rng.hpp"
#include "render/font.hpp"
#include "render/offscreen.hpp"
#include "render/scene.hpp"

namespace ductile {

// [SECTION] one environment

GymWire::GymWire(const GymSpec& spec) : spec_(spec) {
  std::vector<std::pair<std::string, std::string>> docs;
  if (!spec.config_text.empty()) docs.emplace_back("config_text", spec.config_text);
  const Config cfg = resolve_wire_config(spec.config_files, spec.overrides, docs);
  std::vector<double> goal;
  if (!spec.goal_curvature.empty()) {
    if (cfg.task.mode != "paper") throw std::invalid_argument("goal: the goal-conditioned task draws its goals");
    goal = spec.goal_curvature;  // WireEnv checks its size
  } else if (cfg.task.mode == "paper") {
    // the paper task's one goal, as `ductile train` and `ductile eval` resolve it
    const Goal g =
        spec.goal_path.empty() ? make_sine_goal(cfg, parse_sine(kDefaultSine)) : load_goal(spec.goal_path, cfg);
    goal = g.curvature;
    paper_goal_wire_ = g.wire;
  } else if (!spec.goal_path.empty()) {
    throw std::invalid_argument(
        "goal: the goal-conditioned task draws its goals (give task.mode = \"paper\", or "
        "reset(options={\"goal\": ...}))");
  }
  paper_goal_ = goal;
  env_ = std::make_unique<WireEnv>(cfg, goal);
  if (!spec.font_path.empty()) {
    if (spec.width < 1 || spec.height < 1 || spec.width > max_offscreen_size() || spec.height > max_offscreen_size())
      throw std::invalid_argument("width, height: " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                                  " is not a frame size (1 .. " + std::to_string(max_offscreen_size()) + " px)");
    try {
      font_ = std::make_unique<Font>(Font::load(spec.font_path));
    } catch (const std::runtime_error& e) {
      throw InputError(e.what());
    }
  }
}

GymWire::~GymWire() = default;

uint64_t GymWire::reset(std::optional<uint64_t> seed, const std::vector<double>* goal, double* obs) {
  if (seed) {
    stream_ = *seed;
    seeded_ = true;
  } else if (!seeded_) {
    std::random_device rd;
    stream_ = (static_cast<uint64_t>(rd()) << 32) ^ rd();
    seeded_ = true;
  }
  // the given seed is the first episode's; the stream continues from it
  const uint64_t episode = seed ? *seed : splitmix64(stream_);
  // a goal given to reset() is that episode's: the paper task's next plain reset has its own again
  if (!goal && !env_->goal_conditioned()) env_->set_goal(paper_goal_);
  custom_goal_ = goal != nullptr;
  const Eigen::VectorXd o = goal ? env_->reset(episode, *goal) : env_->reset(episode);
  std::copy(o.data(), o.data() + o.size(), obs);
  started_ = true;
  needs_reset_ = false;
  history_.clear();
  has_last_ = false;
  last_action_ = 0;
  return episode;
}

void GymWire::check_action(const double* action) const {
  for (int i = 0; i < action_size(); ++i) {
    if (!std::isfinite(action[i])) throw std::invalid_argument("action[" + std::to_string(i) + "] is not finite");
    if (action[i] < -1.0 || action[i] > 1.0) {
      std::ostringstream os;
      os.precision(17);
      os << "action[" << i << "] = " << action[i]
         << " is outside the action space [-1, 1] (wrap the environment in ClipAction to clip)";
      throw std::invalid_argument(os.str());
    }
  }
}

GymStep GymWire::step(const double* action, double* obs) {
  if (!started_) throw std::logic_error("step() before reset(): call reset() first");
  if (needs_reset_) throw std::logic_error("step() after the episode ended: call reset() first");
  check_action(action);
  StepResult r = env_->step(Eigen::Map<const Eigen::VectorXd>(action, action_size()));
  std::copy(r.observation.data(), r.observation.data() + r.observation.size(), obs);
  GymStep g;
  g.reward = r.reward;
  g.terminated = r.terminated;
  g.truncated = r.truncated;
  g.info = r.info;
  g.success = !r.info.blowup && r.info.distance < config().task.threshold;
  needs_reset_ = r.terminated || r.truncated;
  if (font_) {
    history_.push_back(r.info.distance);
    last_ = std::move(r);
    has_last_ = true;
    last_action_ = action[0];
  }
  return g;
}

const std::vector<uint8_t>& GymWire::render() {
  if (!font_) throw std::logic_error("render(): the environment was made without render_mode=\"rgb_array\"");
  if (!started_) throw std::logic_error("render() before reset(): call reset() first");
  if (!renderer_) renderer_ = std::make_unique<OffscreenRenderer>(spec_.width, spec_.height, *font_);
  static const Eigen::MatrixXd none;
  const Eigen::MatrixXd& goal_wire = custom_goal_               ? none  // only its curvature is known
                                     : env_->goal_conditioned() ? env_->episode().goal.wire
                                                                : paper_goal_wire_;
  FrameContent f = frame_from_env(*env_, goal_wire, history_, has_last_ ? &last_ : nullptr, last_action_);
  DrawList dl(spec_.width, spec_.height, font_.get());
  build_frame(dl, f);
  const Image& img = renderer_->render(dl);
  rgb_.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t p = 0, n = static_cast<size_t>(img.width) * img.height; p < n; ++p)
    for (int c = 0; c < 3; ++c) rgb_[3 * p + c] = img.rgba[4 * p + c];
  return rgb_;
}

void GymWire::close_renderer() { renderer_.reset(); }

GymWire::Saved GymWire::save() const {
  Saved s;
  s.env = env_->save_state();
  s.stream = stream_;
  s.seeded = seeded_;
  s.started = started_;
  s.needs_reset = needs_reset_;
  s.custom_goal = custom_goal_;
  return s;
}

void GymWire::load(const Saved& s) {
  if (s.started) env_->load_state(s.env);  // before anything changes: it throws for another wire
  stream_ = s.stream;
  seeded_ = s.seeded;
  started_ = s.started;
  needs_reset_ = s.needs_reset;
  // the goal-conditioned episode's goal shape is not part of the state: frames draw no ghost
  custom_goal_ = s.custom_goal || env_->goal_conditioned();
  history_.clear();
  has_last_ = false;
  last_action_ = 0;
}

// [SECTION] the vector of environments

GymVector::GymVector(const GymSpec& spec, int num_envs, int threads, const std::function<void()>& between)
    : owner_(::getpid()) {
  if (num_envs < 1) throw std::invalid_argument("num_envs: " + std::to_string(num_envs) + " is not at least 1");
  if (num_envs > kMaxEnvs)
    throw std::invalid_argument("num_envs: " + std::to_string(num_envs) + " is more than the maximum, " +
                                std::to_string(kMaxEnvs));
  if (threads < 0) throw std::invalid_argument("num_threads: " + std::to_string(threads) + " is negative");
  for (int i = 0; i < num_envs; ++i) {
    envs_.push_back(std::make_unique<GymWire>(spec));
    if (between) between();
  }
  const int cores = std::max(1u, std::thread::hardware_concurrency());
  threads_ = std::min(num_envs, threads > 0 ? threads : cores);
  errors_.resize(num_envs);
  try {
    for (int k = 1; k < threads_; ++k) workers_.emplace_back([this, k] { worker(k); });
  } catch (...) {  // a thread that could not start: stop the others before giving up
    stop_workers();
    throw;
  }
}

GymVector::~GymVector() { stop_workers(); }

void GymVector::check_process() const {
  if (::getpid() != owner_)
    throw std::runtime_error("this vector environment was made in process " + std::to_string(owner_) +
                             " and inherited through fork(): its worker threads are there, not here; make a new "
                             "one in this process");
}

void GymVector::stop_workers() {
  if (::getpid() != owner_) {
    // inherited through fork(): the workers are the parent's threads, not this process's, and
    // cannot be woken or joined; their handles are left alone (a joinable std::thread that is
    // destroyed would end the process)
    new std::vector<std::thread>(std::move(workers_));
    workers_.clear();
    // and the mutex and condition variables they wait on stay too: destroying a condition
    // variable that has waiters (the parent's workers, as fork() copied it) blocks for ever
    (void)mu_.release();
    (void)wake_.release();
    (void)done_.release();
    return;
  }
  {
    std::lock_guard<std::mutex> lock(*mu_);
    stop_ = true;
  }
  wake_->notify_all();
  for (auto& w : workers_) w.join();
  workers_.clear();
}

namespace {
// spins up to about `us` microseconds for `ready`; true if it became ready
template <class F>
bool spin_for(F ready, int us) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
  for (int k = 0;; ++k) {
    if (ready()) return true;
    if ((k & 63) == 63 && std::chrono::steady_clock::now() > until) return false;
  }
}
constexpr int kSpinMicroseconds = 50;
}  // namespace

void GymVector::worker(int t) {
  uint64_t seen = 0;
  const int stride = threads();
  for (;;) {
    const std::function<void(int)>* job;
    if (!spin_for([&] { return generation_.load(std::memory_order_acquire) != seen; }, kSpinMicroseconds)) {
      std::unique_lock<std::mutex> lock(*mu_);
      wake_->wait(lock, [&] { return stop_ || generation_.load() != seen; });
      if (stop_) return;
    }
    {
      std::lock_guard<std::mutex> lock(*mu_);
      if (stop_) return;
      seen = generation_.load();
      job = job_;
    }
    for (int i = t; i < size(); i += stride) {
      try {
        (*job)(i);
      } catch (...) {
        errors_[i] = std::current_exception();
      }
    }
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
      std::lock_guard<std::mutex> lock(*mu_);
      done_->notify_one();
    }
  }
}

void GymVector::run(const std::function<void(int)>& job) {
  check_process();
  std::fill(errors_.begin(), errors_.end(), nullptr);
  {
    std::lock_guard<std::mutex> lock(*mu_);
    job_ = &job;
    pending_.store(static_cast<int>(workers_.size()));
    generation_.fetch_add(1, std::memory_order_release);
  }
  wake_->notify_all();
  const int stride = threads();
  for (int i = 0; i < size(); i += stride) {
    try {
      job(i);
    } catch (...) {
      errors_[i] = std::current_exception();
    }
  }
  if (!spin_for([&] { return pending_.load(std::memory_order_acquire) == 0; }, kSpinMicroseconds)) {
    std::unique_lock<std::mutex> lock(*mu_);
    done_->wait(lock, [&] { return pending_.load() == 0; });
  }
  {
    std::lock_guard<std::mutex> lock(*mu_);
    job_ = nullptr;
  }
  for (const auto& e : errors_)
    if (e) std::rethrow_exception(e);
}

void GymVector::reset(const std::vector<std::optional<uint64_t>>& seeds, const std::vector<double>* goal,
                      const Outputs& out, const std::vector<uint8_t>& mask) {
  if (!seeds.empty() && static_cast<int>(seeds.size()) != size())
    throw std::invalid_argument("seed: " + std::to_string(seeds.size()) + " seeds for " + std::to_string(size()) +
                                " environments");
  if (!mask.empty() && static_cast<int>(mask.size()) != size())
    throw std::invalid_argument("options[\"reset_mask\"]: " + std::to_string(mask.size()) + " entries for " +
                                std::to_string(size()) + " environments");
  const int n_obs = envs_[0]->observation_size();
  const std::function<void(int)> job = [&](int i) {
    if (!mask.empty() && !mask[i]) {
      out.autoreset[i] = 0;
      return;
    }
    (*out.seeds)[i] = envs_[i]->reset(seeds.empty() ? std::nullopt : seeds[i], goal, out.obs + i * n_obs);
    out.reward[i] = 0;
    out.terminated[i] = out.truncated[i] = out.ended[i] = 0;
    out.autoreset[i] = 1;
    (*out.steps)[i] = GymStep{};
  };
  run(job);
}

void GymVector::step(const double* actions, const Outputs& out) {
  const int n_obs = envs_[0]->observation_size(), n_act = envs_[0]->action_size();
  for (int i = 0; i < size(); ++i) {
    if (envs_[i]->needs_reset()) continue;  // its action is ignored
    try {
      envs_[i]->check_action(actions + i * n_act);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("environment " + std::to_string(i) + ": " + e.what());
    }
  }
  const std::function<void(int)> job = [&](int i) {
    GymWire& e = *envs_[i];
    double* obs = out.obs + i * n_obs;
    if (e.needs_reset()) {  // next-step autoreset: this step starts the next episode
      (*out.seeds)[i] = e.reset(std::nullopt, nullptr, obs);
      out.reward[i] = 0;
      out.terminated[i] = out.truncated[i] = out.ended[i] = 0;
      out.autoreset[i] = 1;
      (*out.steps)[i] = GymStep{};
      return;
    }
    const GymStep s = e.step(actions + i * n_act, obs);
    out.reward[i] = s.reward;
    out.terminated[i] = s.terminated;
    out.truncated[i] = s.truncated;
    out.ended[i] = s.terminated || s.truncated;
    out.autoreset[i] = 0;
    (*out.steps)[i] = s;
  };
  run(job);
}

}  // namespace ductile
