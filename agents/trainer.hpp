// ductile — the training loop: exploration, replay, updates, deterministic evaluation, progress,
// checkpoints and exact resume.
#pragma once

#include <csignal>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agents/registry.hpp"
#include "core/util/config.hpp"
#include "core/task/env.hpp"

namespace ductile {

struct TrainConfig {
  int steps = 100000;               ///< environment steps to train for
  int eval_interval = 10000;        ///< environment steps between evaluations
  int eval_episodes = 0;            ///< evaluation episodes; 0: 1 if the environment is deterministic, else 10
  int checkpoint_interval = 10000;  ///< environment steps between resumable checkpoints
  int replay_capacity = 1000000;    ///< transitions kept in the replay buffer
  /// hindsight experience replay (agents/her.hpp): relabelled goals stored per transition, the
  /// `future` strategy; 0: off (the goal-conditioned wire only)
  int her_k = 0;
  /// observation normalisation (agents/normalizer.hpp): running mean and variance of the
  /// collected observations, applied to every observation the agent sees, frozen at evaluation
  bool normalize_obs = false;
  /// demonstrations (the goal-conditioned wire, linear action): this many training episodes
  /// played by the goal's own recipe (the sine that made it, then still), in a buffer of their
  /// own that every minibatch samples half of (RLPD's symmetric sampling); 0: none
  int demo_episodes = 0;
};

/// The seed of demonstration episode i of a run: a training episode of its family in a range of
/// its own, [2^39 + run_seed 2^20, + 2^20): below 2^40, so never a goal set's (goal_set_seed), and
/// above the evaluation seeds and every training episode of a run whose seed is below
/// kMaxDemoRunSeed (seed * 1000003 + episode < 2^39). Runs with demonstrations need such a seed.
inline constexpr uint64_t kMaxDemoRunSeed = 1ULL << 18;
inline uint64_t demo_seed(uint64_t run_seed, int i) {
  return (1ULL << 39) + (run_seed << 20) + static_cast<uint64_t>(i);
}
void bind(Settings& s, TrainConfig& c);

/// Everything a run is made of: the environment's and the agents' configuration, resolved.
struct RunSpec {
  std::string algo = "sac";
  std::string env = "wire";  ///< "wire" or "pendulum"
  uint64_t seed = 0;
  Config wire;  ///< the wire environment's configuration
  AgentConfigs agents;
  TrainConfig train;
  std::vector<double> goal;  ///< goal curvature for the wire (empty: straight)
  std::string goal_path;     ///< where the goal came from (recorded only)
};

/// Binds every key of a run (wire, train, ddpg, td3, sac) into one table.
void bind(Settings& s, RunSpec& r);

/// Every key of a run, [run] included, in one table: what `ductile config` prints and what the
/// training commands take. Apply files and overrides to table(), then commit() writes the [run]
/// keys (kept as text in the table, so that the file stays plain TOML) back into the RunSpec.
class RunSettings {
public:
  explicit RunSettings(RunSpec& r);
  RunSettings(const RunSettings&) = delete;
  RunSettings& operator=(const RunSettings&) = delete;
  Settings& table() { return table_; }
  /// Checks run.seed and stores algo, env, seed and goal path in the RunSpec; throws ConfigError
  /// naming `source`.
  void commit(const std::string& source);

private:
  RunSpec& spec_;
  std::string algo_, env_, seed_, goal_;
  Settings table_;
};

/// The sections an override may name: the wire's, all but [run] (the run's identity comes from a
/// checkpoint), or all.
enum class ConfigKeys { wire, all_but_run, all };

/// Whether `key` (section.key) is one of the wire's keys, not a learning one.
bool is_wire_key(const std::string& key);

/// Applies configuration files and documents (TOML text, named) that may hold any of the sections
/// `ductile config` prints, a run's config.toml with its [goal] too, and then `key=value`
/// overrides, over `spec`, and validates the wire. Unless `keys` is ConfigKeys::all, the files'
/// [run] and [goal] are checked but not used; an override outside `keys` is refused. Throws
/// ConfigError.
void apply_configuration(RunSpec& spec, const std::vector<std::string>& files,
                         const std::vector<std::pair<std::string, std::string>>& documents,
                         const std::vector<std::string>& overrides, ConfigKeys keys);
/// The wire's configuration so (ConfigKeys::wire): what every command but the training ones takes.
Config resolve_wire_config(const std::vector<std::string>& files, const std::vector<std::string>& overrides,
                           const std::vector<std::pair<std::string, std::string>>& documents = {});

/// Applies a run document over `r`: any of `ductile config`'s sections and, optionally, the [goal]
/// table a run's config.toml ends with (run_toml()). Throws ConfigError naming `source`.
void apply_run_toml(RunSpec& r, const std::string& text, const std::string& source);
/// The run's configuration as TOML (with `algo`, `env`, `seed` and `goal` in [run]).
std::string run_toml(const RunSpec& r);
/// Reads a run's config.toml back (RUN_DIR/config.toml). Throws ConfigError/InputError.
RunSpec read_run_toml(const std::string& path);
/// The same from text (`source` names it in messages).
RunSpec parse_run_toml(const std::string& text, const std::string& source);

/// Fills `demos` with the run's demonstration episodes (train.demo_episodes, demo_seed()), with
/// hindsight relabelling if train.her_k. Throws ConfigError unless the run is the goal-conditioned
/// wire with the linear action.
class ReplayBuffer;
void make_demonstrations(const RunSpec& spec, ReplayBuffer& demos);

/// Builds the agent of a run: its algorithm, wrapped in observation normalisation when
/// train.normalize_obs says so. Throws ConfigError for an unknown algorithm.
std::unique_ptr<Agent> make_run_agent(const RunSpec& spec, int obs_dim, int act_dim, uint64_t seed);

/// Builds the environment of a run. Throws ConfigError for an unknown name.
std::unique_ptr<Env> make_env(const RunSpec& r);

/// Result of evaluating a policy.
struct EvalResult {
  std::vector<double> returns;
  double mean = 0, stdev = 0;
  double final_distance = NAN;  ///< wire: L at the end of the first episode
  bool success = false;         ///< wire: L below the threshold from some step to the end (first episode)
  int success_step = -1;        ///< wire: first step of that final stretch (first episode)
  // wire, every episode
  std::vector<double> final_distances;  ///< L at the end
  std::vector<int> success_steps;       ///< first step of the final stretch below the threshold, -1: none
  std::vector<char> blowups;            ///< the episode ended in a blow-up
  double success_rate = NAN;            ///< share of episodes with a success
  double final_distance_mean = NAN;
};

/// Called for every step of an evaluation episode (for frame dumps): env, step index, eval index.
using EvalObserver = std::function<void(const Env& env, int episode, int step, double action)>;

/// Runs `episodes` deterministic-policy episodes; episode e is reset with seed seed_base + e and,
/// if `goals` is given and not empty (the wire only), goal (*goals)[e % goals->size()]: an episode
/// instance (Goal::on_instance) exactly as its file records it, else its curvature with the start
/// and randomisation the seed draws.
EvalResult evaluate(Agent& agent, Env& env, int episodes, uint64_t seed_base, const EvalObserver& obs = {},
                    const std::vector<Goal>* goals = nullptr);

/// The seeds evaluation episodes start from during training (validation goals of the
/// goal-conditioned task: below 2^40, so never a goal set's, see goal_set_seed()).
inline constexpr uint64_t kEvalSeedBase = 1000000000ULL;

struct TrainOptions {
  std::string out_dir;
  bool resume = false;
  bool force = false;         ///< start over in a directory that holds a run (its files are removed)
  bool quiet = false;         ///< no progress lines (benchmarks)
  bool progress_bar = false;  ///< a terminal: redraw one line; else print a line per evaluation
  EvalObserver on_eval_step;  ///< optional
  /// optional: when it holds a nonzero value (the number of the signal that asked the run to stop),
  /// the run saves latest.safetensors at the next step boundary and returns kTrainStopped
  const volatile std::sig_atomic_t* stop = nullptr;
};

/// train's status when `TrainOptions::stop` ended the run early: latest.safetensors holds the run
/// and `--resume` continues it exactly (EX_TEMPFAIL of sysexits.h: try again)
constexpr int kTrainStopped = 75;

/// Trains, writing RUN_DIR/config.toml, progress.csv, latest.safetensors (resumable),
/// best.safetensors and final.safetensors, holding RUN_DIR/.lock for the whole run (a second
/// writer is refused). A directory that already holds a run is refused unless `resume` (continue
/// it) or `force` (start over). Returns 0, 1 if training stopped on a non-finite
/// value (the last good checkpoint is kept), or kTrainStopped if `stop` was raised. Throws InputError for a bad resume directory.
int train(RunSpec spec, const TrainOptions& opt);

/// Loads a policy checkpoint written by train() and the run spec it records.
/// Throws InputError (corrupted, truncated, or sizes that do not match `expect_obs`/`expect_act`
/// when those are >= 0, with both sizes named).
std::unique_ptr<Agent> load_policy(const std::string& path, RunSpec* spec_out, int expect_obs = -1,
                                   int expect_act = -1);

}  // namespace ductile
