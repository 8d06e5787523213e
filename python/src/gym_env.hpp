// ductile — the wire environment with Gymnasium's semantics, for the Python module: seeding,
// strict action checks, rgb_array frames, and a vector of environments stepped on a thread pool
// with next-step autoreset. Nothing here knows Python: module.cpp binds it.
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <unistd.h>
#include <vector>

#include "core/util/config.hpp"
#include "core/task/env.hpp"

namespace ductile {

class OffscreenRenderer;
struct Font;

/// What make() is given: the preset file, then `--set`-style overrides, the goal of the paper task.
struct GymSpec {
  std::vector<std::string> config_files;  ///< TOML files applied in order over the defaults
  std::string config_text;                ///< a TOML document applied after the files (a checkpoint's)
  std::vector<std::string> overrides;     ///< "section.key=value", applied last
  std::string goal_path;                  ///< paper task: a goal file (empty: the sine goal 0.03,8,3.5)
  std::vector<double> goal_curvature;     ///< paper task: the goal itself (in place of goal_path)
  std::string font_path;                  ///< for rgb_array frames (empty: no rendering)
  int width = 640, height = 480;          ///< px, rgb_array frames
};

/// One step's outcome as Gymnasium reports it.
struct GymStep {
  double reward = 0;
  bool terminated = false, truncated = false;
  StepInfo info;
  bool success = false;  ///< L below task.threshold (and no blow-up)
};

/// The wire with Gymnasium's reset/step contract.
///
/// Seeding: reset(seed) starts episode `seed` exactly as WireEnv::reset(seed) (so `ductile eval`
/// seeds and goal-set seeds carry over); reset() without a seed starts the next episode of a
/// SplitMix64 stream begun at the last given seed, or at an entropy-drawn seed if none was given.
class GymWire {
public:
  /// Throws ConfigError, InputError or std::invalid_argument (bad configuration or goal).
  explicit GymWire(const GymSpec& spec);
  ~GymWire();
  GymWire(const GymWire&) = delete;
  GymWire& operator=(const GymWire&) = delete;

  int observation_size() const { return env_->observation_size(); }
  int action_size() const { return env_->action_size(); }
  const Config& config() const { return env_->config(); }
  WireEnv& env() { return *env_; }
  const WireEnv& env() const { return *env_; }

  /// Starts an episode; `goal` (may be null) replaces the drawn or configured goal. Writes the
  /// observation to `obs` (observation_size() values). Returns the episode's seed.
  uint64_t reset(std::optional<uint64_t> seed, const std::vector<double>* goal, double* obs);
  /// Checks `action` (action_size() values, finite, within [-1, 1]: std::invalid_argument naming
  /// the entry otherwise), steps, writes the observation to `obs`.
  GymStep step(const double* action, double* obs);
  /// Throws std::invalid_argument unless `action` is a valid action (as step() does).
  void check_action(const double* action) const;
  bool needs_reset() const { return needs_reset_; }
  /// One caller at a time: set by callers that let others run meanwhile (the Python module).
  std::atomic<bool> busy{false};

  /// The current frame (RGB, rows top to bottom, height x width x 3). Throws std::logic_error if
  /// the environment was made without a font.
  const std::vector<uint8_t>& render();
  int width() const { return spec_.width; }
  int height() const { return spec_.height; }
  /// Frees the offscreen context (render() makes a new one if called again).
  void close_renderer();

  /// Everything a copy needs to continue as this environment (pickling, deepcopy): the wire's
  /// saved state, the seed stream and where the episode is. Frames restart their history.
  struct Saved {
    std::vector<double> env;  ///< WireEnv::save_state()
    uint64_t stream = 0;
    bool seeded = false, started = false, needs_reset = true, custom_goal = false;
  };
  Saved save() const;
  /// Restores save()'s output of an environment made from the same spec. Throws
  /// std::invalid_argument for a state of another wire.
  void load(const Saved& s);

private:
  GymSpec spec_;
  std::unique_ptr<WireEnv> env_;
  std::vector<double> paper_goal_;   ///< the paper task's configured goal (a reset's option is for that episode)
  Eigen::MatrixXd paper_goal_wire_;  ///< its nodes (for frames)
  bool custom_goal_ = false;         ///< this episode's goal came from reset()
  uint64_t stream_ = 0;              ///< SplitMix64 state of the episode seeds
  bool seeded_ = false, started_ = false, needs_reset_ = true;
  // frames
  std::unique_ptr<Font> font_;
  std::unique_ptr<OffscreenRenderer> renderer_;
  std::vector<double> history_;
  StepResult last_;
  bool has_last_ = false;
  double last_action_ = 0;
  std::vector<uint8_t> rgb_;
};

/// N environments stepped together: env i on thread i % threads (the calling thread takes its
/// share), with next-step autoreset: the step after an episode ends resets that environment
/// (its action ignored, reward 0, not terminated, not truncated).
class GymVector {
public:
  /// At most this many environments (each is a wire model of its own: about 40 ms and 0.8 MB
  /// to build at the defaults).
  static constexpr int kMaxEnvs = 256;
  /// `threads` = 0: min(N, cores). `between`, if given, runs after each environment is built (it
  /// may throw to abandon the construction: a Python interrupt). Throws as GymWire does.
  GymVector(const GymSpec& spec, int num_envs, int threads, const std::function<void()>& between = {});
  ~GymVector();
  GymVector(const GymVector&) = delete;
  GymVector& operator=(const GymVector&) = delete;

  int size() const { return static_cast<int>(envs_.size()); }
  int threads() const { return threads_; }
  GymWire& env(int i) { return *envs_[i]; }

  /// Per-environment outputs of the last call (rows of `obs` are observation_size() long).
  struct Outputs {
    double* obs = nullptr;
    double* reward = nullptr;
    uint8_t* terminated = nullptr;
    uint8_t* truncated = nullptr;
    uint8_t* autoreset = nullptr;  ///< this step was a reset
    uint8_t* ended = nullptr;      ///< this step ended an episode (terminated or truncated)
    std::vector<GymStep>* steps = nullptr;
    std::vector<uint64_t>* seeds = nullptr;  ///< episode seeds of the resets
  };
  /// Resets every environment, or those whose `mask` entry is set (`mask` empty: all); seeds[i]
  /// if given (`seeds` empty: each continues its stream). The others' outputs are left as they are.
  void reset(const std::vector<std::optional<uint64_t>>& seeds, const std::vector<double>* goal, const Outputs& out,
             const std::vector<uint8_t>& mask = {});
  /// Steps every environment with its row of `actions` (size() x action_size()); the actions of
  /// the environments that step (not those that autoreset) are checked before any moves.
  void step(const double* actions, const Outputs& out);

private:
  void run(const std::function<void(int)>& job);  ///< job(i) for every environment, in parallel
  void worker(int t);

  void stop_workers();

  /// Throws if this object was inherited through fork(): its worker threads are in the parent.
  void check_process() const;

  std::vector<std::unique_ptr<GymWire>> envs_;
  pid_t owner_ = 0;  ///< the process that made it (and its workers)
  int threads_ = 1;  ///< fixed before any worker starts (workers read it)
  std::vector<std::thread> workers_;
  // a job is handed over by bumping generation_; both sides spin briefly before sleeping, since a
  // step takes a few hundred microseconds and a futex wake-up costs tens
  // (on the heap, so that a process that inherited them through fork() can leave them alone)
  std::unique_ptr<std::mutex> mu_ = std::make_unique<std::mutex>();
  std::unique_ptr<std::condition_variable> wake_ = std::make_unique<std::condition_variable>();
  std::unique_ptr<std::condition_variable> done_ = std::make_unique<std::condition_variable>();
  const std::function<void(int)>* job_ = nullptr;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> pending_{0};
  bool stop_ = false;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace ductile
