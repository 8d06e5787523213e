// ductile — shared pieces of the command line.
#pragma once

#include <csignal>
#include <CLI/CLI.hpp>
#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "agents/trainer.hpp"
#include "core/util/config.hpp"

namespace ductile::cli {

using Keys = ConfigKeys;

/// ductile::apply_configuration with at most one file (empty: none).
void apply_configuration(RunSpec& spec, const std::string& file, const std::vector<std::string>& overrides,
                         Keys keys);

/// --config FILE and --set key=value options shared by the subcommands that build a wire.
struct ConfigOptions {
  std::string file;
  std::vector<std::string> overrides;
  void add_to(CLI::App* app);
  /// The wire's configuration. The file may hold every section `ductile config` prints (a run's
  /// config.toml too); the learning sections are checked and not used. A --set of a learning key
  /// ([run], [train], [ddpg], [td3], [sac]) is refused: these commands do not use it.
  Config resolve() const;
};

/// Adds the repeatable --set section.key=value option.
void add_set_option(CLI::App* app, std::vector<std::string>& overrides,
                    const std::string& help = "override one key: section.key=value (repeatable)");

/// A number option that must be finite and in [lo, hi] (CLI::PositiveNumber lets NaN through).
CLI::Validator finite_in(double lo, double hi);

/// A progress line on stderr for work that may run for minutes: at most one line every
/// `interval_s` seconds, none for work that ends sooner.
class ProgressLine {
public:
  explicit ProgressLine(std::string what, double interval_s = 5.0);
  /// `done` of `total` units (episodes, steps) finished.
  void update(long long done, long long total, const char* unit);

private:
  std::string what_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
};

/// Runs a subcommand body, mapping errors to exit codes: ConfigError, InputError and
/// std::invalid_argument to 2 (one line on stderr), anything else to 1.
int guarded(const std::function<int()>& body);

/// Registers a subcommand whose callback's exit code is stored in `exit_code`.
CLI::App* subcommand(CLI::App& app, const std::string& name, const std::string& help);

/// Exit code of the subcommand that ran.
int& exit_code();

/// From now on SIGINT, SIGTERM and SIGUSR1 ask a long command to stop at its next step boundary:
/// the returned flag holds the signal's number once one came (0 before). The SIGINT handler is
/// reset when it fires, so a second Ctrl-C ends the program at once; TERM and USR1 stay caught.
const volatile std::sig_atomic_t* catch_stop_signals();

}  // namespace ductile::cli

namespace ductile {
void register_sim_commands(CLI::App& app);
void register_goal_commands(CLI::App& app);  ///< goal, goals, baseline (called by register_sim_commands)
void register_bench_commands(CLI::App& app);
void register_render_commands(CLI::App& app);  ///< after register_bench_commands
void register_agent_commands(CLI::App& app);   ///< after register_bench_commands
void register_benchmark_commands(CLI::App& app);  ///< leaderboard
void register_gui_commands(CLI::App& app);
}  // namespace ductile
