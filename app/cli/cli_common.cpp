#include "app/cli/cli_common.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <exception>
#include <new>

#include "agents/trainer.hpp"
#include "core/util/io.hpp"

namespace ductile::cli {

Config ConfigOptions::resolve() const {
  return resolve_wire_config(file.empty() ? std::vector<std::string>{} : std::vector<std::string>{file}, overrides);
}

void apply_configuration(RunSpec& spec, const std::string& file, const std::vector<std::string>& overrides,
                         Keys keys) {
  ductile::apply_configuration(spec, file.empty() ? std::vector<std::string>{} : std::vector<std::string>{file}, {},
                               overrides, keys);
}

void ConfigOptions::add_to(CLI::App* app) {
  app->add_option("--config", file, "TOML configuration file (see `ductile config`)");
  add_set_option(app, overrides);
}

void add_set_option(CLI::App* app, std::vector<std::string>& overrides, const std::string& help) {
  app->add_option("--set", overrides, help)
      ->expected(1)
      ->type_size(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

CLI::Validator finite_in(double lo, double hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) {
        double v = 0;
        const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
        if (r.ec != std::errc() || r.ptr != text.data() + text.size() || !std::isfinite(v) || v < lo || v > hi)
          return "'" + printable(text, 40) + "' is not a finite number in [" + num(lo) + ", " + num(hi) + "]";
        return std::string();
      },
      "FINITE in [" + num(lo) + ", " + num(hi) + "]");
}

ProgressLine::ProgressLine(std::string what, double interval_s)
    : what_(std::move(what)), interval_s_(interval_s), start_(std::chrono::steady_clock::now()), last_(start_) {}

void ProgressLine::update(long long done, long long total, const char* unit) {
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < interval_s_) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double left = done > 0 ? elapsed * static_cast<double>(total - done) / static_cast<double>(done) : 0;
  std::fprintf(stderr, "%s: %lld of %lld %s, %.0f s, about %.0f s left (Ctrl-C stops, nothing half-written)\n",
               what_.c_str(), done, total, unit, elapsed, left);
}

int& exit_code() {
  static int code = 0;
  return code;
}

namespace {
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int sig) { g_stop_signal = sig; }
}  // namespace

const volatile std::sig_atomic_t* catch_stop_signals() {
  for (int sig : {SIGINT, SIGTERM, SIGUSR1}) {
    struct sigaction sa = {};
    sa.sa_handler = on_stop_signal;
    // a second Ctrl-C ends the program at once; a batch system's TERM or USR1 repeated only asks
    // again (it must not kill a run that is saving). No SA_RESTART: a blocking call returns.
    sa.sa_flags = sig == SIGINT ? SA_RESETHAND : 0;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, nullptr);
  }
  return &g_stop_signal;
}

namespace {
constexpr size_t kMessageChars = 2000;  // one line on a terminal, whatever a file held
}  // namespace

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "ductile: configuration error: %s\n", printable(e.what(), kMessageChars).c_str());
    return 2;
  } catch (const InputError& e) {
    std::fprintf(stderr, "ductile: %s\n", printable(e.what(), kMessageChars).c_str());
    return 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "ductile: %s\n", printable(e.what(), kMessageChars).c_str());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr,
                 "ductile: error: out of memory (a size in the configuration, such as "
                 "train.replay_capacity, needs more memory than this machine has)\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ductile: error: %s\n", printable(e.what(), kMessageChars).c_str());
    return 1;
  }
}

CLI::App* subcommand(CLI::App& app, const std::string& name, const std::string& help) {
  return app.add_subcommand(name, help);
}

}  // namespace ductile::cli
