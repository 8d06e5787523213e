// ductile — learning: `train`, `eval`, `experiment` and `bench agents`.
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "agents/checkpoint.hpp"
#include "agents/nn.hpp"
#include "agents/pair_runner.hpp"
#include "agents/trainer.hpp"
#include "app/cli/cli_common.hpp"
#include "app/cli/process.hpp"
#include "app/cli/slurm.hpp"
#include "app/frames.hpp"
#include "app/script.hpp"
#include "core/task/goal_family.hpp"
#include "core/task/pendulum.hpp"
#include "core/util/io.hpp"
#include "core/util/stats.hpp"
#include "render/font.hpp"
#include "render/plot.hpp"

namespace ductile {
namespace {

namespace fs = std::filesystem;
using clock_type = std::chrono::steady_clock;

// goal of a wire run: a file, or the default sine goal made with the run's configuration
void resolve_goal(RunSpec& spec, const std::string& goal_file) {
  if (spec.env != "wire") return;
  if (goal_file.rfind("sine:", 0) == 0) {
    spec.goal = make_sine_goal(spec.wire, parse_sine(goal_file.substr(5))).curvature;
    spec.goal_path = goal_file;
  } else if (!goal_file.empty()) {
    spec.goal = load_goal(goal_file, spec.wire).curvature;
    spec.goal_path = goal_file;
  } else {
    spec.goal = make_sine_goal(spec.wire, parse_sine(kDefaultSine)).curvature;
    spec.goal_path = std::string("sine:") + kDefaultSine;
  }
}

// refuses (InputError) a checkpoint whose sizes the environment does not have
void check_sizes(const Agent& agent, const Env& env, const std::string& name) {
  if (env.observation_size() != agent.obs_dim() || env.action_size() != agent.act_dim())
    throw InputError(name + ": checkpoint sizes " + std::to_string(agent.obs_dim()) + "/" +
                     std::to_string(agent.act_dim()) + " do not match the environment's " +
                     std::to_string(env.observation_size()) + "/" + std::to_string(env.action_size()));
}

// [SECTION] train
void register_train(CLI::App& app) {
  struct Opts {
    std::string algo = "sac", env = "wire", goal, out, resume, config;
    bool force = false;
    std::vector<std::string> overrides;
    uint64_t seed = 0;
    int steps = 0, frames_every = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("train", "train DDPG, TD3 or SAC on the wire or on Pendulum");
  cmd->add_option("--algo", o->algo, "ddpg, td3 or sac")->check(CLI::IsMember(algorithm_names()));
  cmd->add_option("--env", o->env, "wire or pendulum")->check(CLI::IsMember({"wire", "pendulum"}));
  cmd->add_option("--goal", o->goal,
                  std::string("goal file of the wire (default: the sine goal ") + kDefaultSine + ")");
  cmd->add_option("--seed", o->seed, "random seed");
  cmd->add_option("--steps", o->steps, "environment steps (train.steps)")->check(CLI::PositiveNumber);
  cmd->add_option(
      "--config", o->config,
      "TOML file: any keys of `ductile config` and of a run's config.toml ([run], [train], [ddpg], [td3], [sac])");
  cli::add_set_option(cmd, o->overrides);
  cmd->add_option("--frames-every", o->frames_every, "dump frames of evaluation episodes, one every N control steps")
      ->check(CLI::PositiveNumber);
  auto* out = cmd->add_option("--out", o->out, "run directory");
  auto* res = cmd->add_option("--resume", o->resume, "continue the run in this directory from latest.safetensors");
  out->excludes(res);
  for (const char* f : {"--algo", "--env", "--seed", "--goal"}) cmd->get_option(f)->excludes(res);  // the run's
  cmd->add_flag("--force", o->force, "start over in an --out directory that holds a run (its run files are removed)")
      ->excludes(res);
  cmd->callback([o, cmd] {
    cli::exit_code() = cli::guarded([&] {
      RunSpec spec;
      std::string dir = o->out;
      if (!o->resume.empty()) {
        dir = o->resume;
        spec = read_run_toml(dir + "/config.toml");
        cli::apply_configuration(spec, o->config, o->overrides, cli::Keys::all_but_run);
      } else {
        if (dir.empty()) throw InputError("train needs --out RUN_DIR (or --resume RUN_DIR)");
        spec.algo = o->algo;
        spec.env = o->env;
        spec.seed = o->seed;
        // the file's and --set's [run] keys, then the flags given on the command line over them
        cli::apply_configuration(spec, o->config, o->overrides, cli::Keys::all);
        if (cmd->count("--algo")) spec.algo = o->algo;
        if (cmd->count("--env")) spec.env = o->env;
        if (cmd->count("--seed")) spec.seed = o->seed;
        // a run's [goal] read from --config stays, unless --goal, run.goal or a wire key changes it
        bool keep = !spec.goal.empty() && !cmd->count("--goal") && spec.env == "wire";
        for (const auto& kv : o->overrides) {
          const std::string key = kv.substr(0, kv.find('='));
          if (key == "run.goal" || is_wire_key(key)) keep = false;
        }
        if (!keep) {
          spec.goal.clear();
          resolve_goal(spec, cmd->count("--goal") ? o->goal : spec.goal_path);
        }
      }
      if (o->steps > 0) spec.train.steps = o->steps;
      TrainOptions opt;
      opt.out_dir = dir;
      opt.resume = !o->resume.empty();
      opt.force = o->force;
      opt.progress_bar = ::isatty(2);
      opt.stop = cli::catch_stop_signals();
      std::unique_ptr<FrameDumper> dump;
      int eval_index = 0;
      if (o->frames_every > 0 && spec.env == "wire") {
        opt.on_eval_step = [&, every = o->frames_every](const Env& env, int episode, int step, double action) {
          if (episode != 0) return;
          const auto& w = static_cast<const WireEnv&>(env);
          if (step == 0) {
            if (dump) dump->finish();
            char sub[64];
            std::snprintf(sub, sizeof sub, "/frames/eval_%04d", eval_index++);
            dump = std::make_unique<FrameDumper>(dir + sub, 640, 480, "", Eigen::MatrixXd());
          }
          dump->record(w.distance());
          if (step % every == 0) dump->frame(w, nullptr, action);
        };
      }
      const int status = train(spec, opt);
      if (dump) dump->finish();
      std::printf("run %s: %s\n", dir.c_str(), status == 0 ? "done" : status == kTrainStopped ? "interrupted" : "stopped");
      return status;
    });
  });
}

// [SECTION] upgrade-checkpoint
void register_upgrade_checkpoint(CLI::App& app) {
  struct Opts {
    std::string in, out;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("upgrade-checkpoint",
                                 "rewrite a checkpoint (a version-1 file: legacy) as the current version");
  cmd->add_option("CHECKPOINT", o->in, "the checkpoint to read")->required();
  cmd->add_option("--out", o->out, "where to write it (may be CHECKPOINT itself)")->required();
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      upgrade_checkpoint(o->in, o->out);
      std::printf("wrote %s (checkpoint version %d)\n", o->out.c_str(), kCheckpointVersion);
      return 0;
    });
  });
}

// [SECTION] eval
void register_eval(CLI::App& app) {
  struct Opts {
    std::string policy, goal, goals, out, frames, config;
    std::vector<std::string> overrides;
    int episodes = 0;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("eval", "evaluate a checkpoint's deterministic policy");
  cmd->add_option("--config", o->config,
                  "TOML file applied over the configuration the policy was trained with (another condition)");
  cli::add_set_option(cmd, o->overrides,
                      "override one key of the policy's configuration, e.g. task.threshold=0.03 (repeatable)");
  cmd->add_option("--policy", o->policy, "checkpoint (best.safetensors, final.safetensors, ...)")->required();
  auto* one = cmd->add_option("--goal", o->goal, "goal file (default: the goal the policy was trained on)");
  auto* set = cmd->add_option("--goals", o->goals, "a folder of goal files (a goal set): episode i has goal i mod N");
  one->excludes(set);
  cmd->add_option("--episodes", o->episodes,
                  "episodes (default: one per goal with --goals, else 1 for the deterministic wire and 10 otherwise)")
      ->check(CLI::Range(1, 1000000));
  cmd->add_option("--frames", o->frames, "also write the first episode's frames to this directory");
  cmd->add_flag("--json", o->json, "print the summary as JSON on stdout");
  cmd->add_option("--out", o->out, "output directory (eval.json, episodes.csv; required unless --json)");
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      if (o->out.empty() && !o->json) throw InputError("eval needs --out DIR or --json");
      RunSpec spec;
      std::shared_ptr<Agent> agent = load_policy(o->policy, &spec);
      // judged under another condition or threshold; the sizes are checked below
      if (!o->config.empty() || !o->overrides.empty())
        cli::apply_configuration(spec, o->config, o->overrides, cli::Keys::all_but_run);
      std::vector<Goal> goals;
      std::vector<std::string> goal_names;
      if (!o->goal.empty()) {
        goals.push_back(load_goal(o->goal, spec.wire));
        spec.goal = goals.back().curvature;
        goal_names.push_back(o->goal);
      }
      if (!o->goals.empty()) {
        if (spec.env != "wire") throw InputError("--goals: the policy was trained on " + spec.env + ", not the wire");
        try {
          goal_names = goal_files_in(o->goals);
        } catch (const InputError& e) {
          throw InputError(std::string("--goals: ") + (std::strchr(e.what(), ' ') + 1));
        }
        for (const auto& f : goal_names) goals.push_back(load_goal(f, spec.wire));
      }
      std::unique_ptr<Env> env = make_env(spec);
      check_sizes(*agent, *env, o->policy);
      if (!o->out.empty()) ensure_output_dir(o->out);
      const int episodes = o->episodes > 0        ? o->episodes
                           : !o->goals.empty()    ? static_cast<int>(goals.size())
                           : env->deterministic() ? 1
                                                  : 10;
      std::unique_ptr<FrameDumper> dump;
      EvalObserver observer;
      if (!o->frames.empty() && spec.env == "wire") {
        dump = std::make_unique<FrameDumper>(
            o->frames, 640, 480, "", goal_names.empty() ? Eigen::MatrixXd() : load_goal(goal_names[0], spec.wire).wire);
        observer = [&](const Env& e, int episode, int, double action) {
          if (episode != 0) return;
          const auto& w = static_cast<const WireEnv&>(e);
          dump->record(w.distance());
          dump->frame(w, nullptr, action);
        };
      }
      // a progress line every few seconds over the control steps, so that long episodes (up to
      // task.episode_steps = 1e8, from a file or a checkpoint's configuration) show theirs too
      cli::ProgressLine progress("eval");
      const EvalObserver frames = observer;
      const long long per_episode =
          spec.env == "wire" ? static_cast<long long>(spec.wire.task.episode_steps) : PendulumEnv::episode_steps;
      long long steps_done = 0;
      observer = [&](const Env& e, int episode, int step, double action) {
        progress.update(steps_done++, per_episode * episodes, "control steps");
        if (frames) frames(e, episode, step, action);
      };
      const EvalResult ev = evaluate(*agent, *env, episodes, kEvalSeedBase, observer, &goals);
      if (dump) dump->finish();
      const bool wire = spec.env == "wire";
      nlohmann::json j = {{"policy", o->policy},
                          {"algo", agent->algo()},
                          {"episodes", episodes},
                          {"return_mean", ev.mean},
                          {"return_std", ev.stdev}};
      std::ostringstream csv;
      csv << "episode,return" << (wire ? ",goal,final_L,success_step" : "") << "\n";
      for (int i = 0; i < episodes; ++i) {
        csv << i << "," << num(ev.returns[i]);
        if (wire)
          csv << "," << (goal_names.empty() ? std::string("trained") : goal_names[i % goal_names.size()]) << ","
              << num(ev.final_distances[i]) << "," << ev.success_steps[i];
        csv << "\n";
      }
      if (wire) {
        const double threshold = static_cast<WireEnv&>(*env).config().task.threshold;
        int successes = 0;
        for (int s : ev.success_steps) successes += s >= 0;
        j["threshold"] = threshold;
        j["goals"] = goal_names.empty() ? nlohmann::json("the training goal") : nlohmann::json(goal_names.size());
        j["success_rate"] = ev.success_rate;
        j["successes"] = successes;
        j["final_L_mean"] = ev.final_distance_mean;
        j["final_L"] = ev.final_distance;
        j["success"] = ev.success;
        j["success_step"] = ev.success_step;
        // success at other thresholds: the final stretch below t ends at the last step, so it is
        // final L below t (and no blow-up)
        nlohmann::json at = nlohmann::json::object();
        for (double t : {0.03, 0.06}) {
          int k = 0;
          for (int e = 0; e < episodes; ++e) k += !ev.blowups[e] && ev.final_distances[e] < t;
          at[num(t)] = static_cast<double>(k) / episodes;
        }
        j["success_rate_at"] = at;
      }
      if (!o->out.empty()) {
        write_file_atomic(o->out + "/episodes.csv", csv.str());
        if (wire) {
          // the first episode again, recorded step by step like `ductile rollout`
          auto& w = static_cast<WireEnv&>(*env);
          if (goals.empty())
            w.reset(kEvalSeedBase);
          else if (goals[0].on_instance)
            w.reset_instance(goals[0].instance, goals[0].curvature);
          else
            w.reset(kEvalSeedBase, goals[0].curvature);
          ActionScript script;
          script.policy = agent;
          record_episode(w, script, w.config().task.episode_steps, o->out);
        }
        write_file_atomic(o->out + "/eval.json", j.dump(2) + "\n");
      }
      if (o->json) {
        std::printf("%s\n", j.dump(2).c_str());
      } else if (wire) {
        std::printf("%d episode(s): return %.3f +/- %.3f, success rate %.3f, mean final L %.4f -> %s/\n", episodes,
                    ev.mean, ev.stdev, ev.success_rate, ev.final_distance_mean, o->out.c_str());
      } else {
        std::printf("%d episode(s): return %.3f +/- %.3f -> %s/\n", episodes, ev.mean, ev.stdev, o->out.c_str());
      }
      return 0;
    });
  });
}

// [SECTION] experiment
struct Progress {
  std::vector<double> steps, eval, success, success_rate;  ///< success_rate: NaN in older files
  std::vector<double> wall;                                 ///< s, wall time at each evaluation
};

// the env_steps column of a progress.csv: whole numbers, strictly increasing (a file whose rows
// do not follow its header, a header edited or rows moved, is refused here rather than misread)
size_t steps_column(const CsvTable& t, const std::string& name) {
  const size_t col = t.column("env_steps", name);
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const double s = t.rows[i][col];
    if (!(s >= 0 && s == std::floor(s) && s <= 9.0e15) || (i > 0 && !(s > t.rows[i - 1][col])))
      throw InputError(name + ": env_steps of data row " + std::to_string(i + 1) + " (" + num(s) +
                       ") is not a step count after the row before it");
  }
  return col;
}

// progress.csv, read by column name (files from before success_rate was logged still read)
Progress read_progress(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(printable(path, 200) + ": cannot open (is the run finished?)");
  const CsvTable t = read_csv_table(path);
  const std::string name = printable(path, 200);
  const size_t steps = steps_column(t, name), eval = t.column("eval_return_mean", name),
               success = t.column("success", name);
  const auto wall = std::find(t.columns.begin(), t.columns.end(), "wall_time_s");  // optional
  const auto rate = std::find(t.columns.begin(), t.columns.end(), "success_rate");
  Progress p;
  for (const auto& row : t.rows) {
    p.steps.push_back(row[steps]);
    p.eval.push_back(row[eval]);
    p.success.push_back(row[success]);
    p.wall.push_back(wall != t.columns.end() ? row[static_cast<size_t>(wall - t.columns.begin())] : NAN);
    p.success_rate.push_back(rate != t.columns.end() ? row[static_cast<size_t>(rate - t.columns.begin())]
                                                     : p.success.back());
  }
  if (p.steps.empty()) throw InputError(name + ": no evaluations yet");
  return p;
}

// mean and 95 % percentile-bootstrap interval of the mean over seeds (10,000 resamples, fixed seed)
struct MeanCI {
  double mean = NAN, lo = NAN, hi = NAN;
};
MeanCI bootstrap_mean(const std::vector<double>& all) {
  MeanCI r;
  std::vector<double> v;  // the values that were computed (NaN: not, e.g. Pendulum's success rate)
  for (double x : all)
    if (!std::isnan(x)) v.push_back(x);
  if (v.empty()) return r;
  double s = 0;
  for (double x : v) s += x;
  r.mean = s / v.size();
  Rng rng(20261213);
  std::vector<double> means(10000);
  for (double& m : means) {
    double t = 0;
    for (size_t i = 0; i < v.size(); ++i) t += v[rng.below(v.size())];
    m = t / v.size();
  }
  std::sort(means.begin(), means.end());
  r.lo = means[249];
  r.hi = means[9749];
  return r;
}

// the held-out evaluation of one trial's checkpoint: cached next to it as test_<name>.json
// the condition the held-out goals are judged under: the checkpoint's configuration, then these
struct TestCondition {
  std::string config;
  std::vector<std::string> overrides;
  std::string text() const {  // the file's contents, not only its name
    std::string t = config.empty() ? std::string() : config + ":" + std::to_string(std::hash<std::string>()(read_text_file(config)));
    for (const auto& o : overrides) t += "|" + o;
    return t;
  }
};

nlohmann::json test_trial(const fs::path& trial, const std::string& checkpoint, const std::string& goals_dir,
                          const TestCondition& condition = {}) {
  const fs::path cache = trial / ("test_" + fs::path(checkpoint).stem().string() + ".json");
  // the cache is valid for this checkpoint file and these goal files only
  const std::vector<std::string> files = goal_files_in(goals_dir);
  // a usable cache: an object with the two figures as finite numbers
  auto read_cache = [&]() -> nlohmann::json {
    const nlohmann::json j = nlohmann::json::parse(read_text_file(cache.string()), nullptr, false);
    for (const char* k : {"success_rate", "final_L_mean"})
      if (!j.is_object() || !j.contains(k) || !j[k].is_number() || !std::isfinite(j[k].get<double>()))
        return nlohmann::json();
    return j;
  };
  if (!fs::exists(trial / checkpoint) && fs::exists(cache)) {
    // a committed result without its checkpoint: the recorded evaluation is all there is
    const nlohmann::json j = read_cache();
    if (j.is_null())
      throw InputError(printable(cache.string(), 200) +
                       ": not a held-out evaluation (success_rate and final_L_mean as numbers), and " + checkpoint +
                       " is not there to redo it");
    return j;
  }
  std::string key = std::to_string(fs::file_size(trial / checkpoint)) + ":" +
                    std::to_string(fs::last_write_time(trial / checkpoint).time_since_epoch().count()) + "|" +
                    condition.text();
  for (const auto& f : files)
    key += "|" + fs::path(f).filename().string() + ":" + std::to_string(fs::file_size(f)) + ":" +
           std::to_string(fs::last_write_time(f).time_since_epoch().count());
  if (fs::exists(cache)) {  // else, or when it does not match, evaluated again and rewritten
    const nlohmann::json j = read_cache();
    if (!j.is_null() && j.contains("key") && j["key"].is_string() && j["key"].get<std::string>() == key) return j;
  }
  RunSpec spec;
  std::unique_ptr<Agent> agent = load_policy((trial / checkpoint).string(), &spec);
  if (!condition.config.empty() || !condition.overrides.empty())
    cli::apply_configuration(spec, condition.config, condition.overrides, cli::Keys::all_but_run);
  std::vector<Goal> goals;
  for (const auto& f : goal_files_in(goals_dir)) goals.push_back(load_goal(f, spec.wire));
  std::unique_ptr<Env> env = make_env(spec);
  check_sizes(*agent, *env, (trial / checkpoint).string() + " (under the test condition)");
  const EvalResult ev = evaluate(*agent, *env, static_cast<int>(goals.size()), kEvalSeedBase, {}, &goals);
  const nlohmann::json j = {{"goals_dir", goals_dir},
                            {"checkpoint", checkpoint},
                            {"episodes", goals.size()},
                            {"success_rate", ev.success_rate},
                            {"final_L_mean", ev.final_distance_mean},
                            {"return_mean", ev.mean},
                            {"final_L", ev.final_distances},
                            {"blowup", std::vector<int>(ev.blowups.begin(), ev.blowups.end())},
                            {"key", key}};
  write_file_atomic(cache.string(), j.dump(2) + "\n");
  return j;
}

// Where a trial stands: finished when its progress.csv reached the steps of its config.toml (a
// trial without config.toml, from older builds, is taken as finished), else what it is: failed
// (TRIAL.status holds a nonzero exit status, with the last line of TRIAL.log), not started, or
// under way (at step N of M: running, pending in a queue, or stopped and resumable).
struct TrialState {
  bool finished = false;
  std::string what;
};

std::string last_line(const fs::path& file) {
  std::error_code ec;
  if (!fs::is_regular_file(file, ec)) return "";
  std::string text = read_text_file(file.string());
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  const size_t nl = text.find_last_of("\r\n");
  return printable(nl == std::string::npos ? text : text.substr(nl + 1), 160);
}

// How far progress.csv got: trial_state without the status file
TrialState progress_state(const fs::path& trial) {
  TrialState st;
  std::error_code ec;
  if (!fs::exists(trial / "progress.csv", ec)) {
    st.what = "has not started";
    return st;
  }
  if (!fs::exists(trial / "config.toml", ec)) {
    st.finished = true;
    return st;
  }
  const int64_t steps = read_run_toml((trial / "config.toml").string()).train.steps;
  const CsvTable t = read_csv_table((trial / "progress.csv").string());
  const size_t col = steps_column(t, printable((trial / "progress.csv").string(), 200));
  const double last = t.rows.empty() ? 0 : t.rows.back()[col];
  st.finished = last >= static_cast<double>(steps);
  if (!st.finished) st.what = "is not finished (evaluated at step " + num(last) + " of " + std::to_string(steps) + ")";
  return st;
}

// "failed (exit status N: the log's last line)" when TRIAL.status holds a nonzero status, else empty
std::string trial_failure(const fs::path& trial) {
  std::error_code ec;
  const fs::path status = trial.string() + ".status";
  if (!fs::is_regular_file(status, ec)) return "";
  std::string code = read_text_file(status.string());
  while (!code.empty() && std::isspace(static_cast<unsigned char>(code.back()))) code.pop_back();
  if (code == "0") return "";
  const std::string why = last_line(trial.string() + ".log");
  return "failed (exit status " + printable(code, 12) + (why.empty() ? "" : ": " + why) + ")";
}

TrialState trial_state(const fs::path& trial) {
  const std::string failure = trial_failure(trial);
  return failure.empty() ? progress_state(trial) : TrialState{false, failure};
}

// How a local experiment run again on its directory starts a trial (without --force, which starts
// every trial over): a finished one (progress.csv at its steps, final.safetensors written) is kept,
// a cut-off one continues from latest.safetensors, one stopped before its first checkpoint starts
// over. A trial started with other options (TRIAL.command, the options it was started with, differs)
// or one that failed (TRIAL.status) is refused, with what to do.
enum class TrialStart { Fresh, Keep, Resume, Restart };

// the options of a trial's command, but for the executable and the trial's directory (either may
// move between calls)
std::string trial_options(const cli::Trial& t) {
  std::string s;
  for (size_t i = 1; i < t.command.size(); ++i)
    if (t.command[i] == "--out")
      ++i;
    else
      s += t.command[i] + "\n";
  return s;
}

TrialStart local_start(const cli::Trial& t, int64_t steps) {
  const fs::path dir = t.dir;
  std::error_code ec;
  if (!fs::exists(dir / "progress.csv", ec)) return TrialStart::Fresh;
  const std::string where = printable(t.dir, 200);
  const std::string record = t.dir + ".command";
  const std::string redo = "; pass --force to start every trial over, or choose another --out";
  if (fs::exists(record, ec) && read_text_file(record) != trial_options(t))
    throw InputError(where + ": holds a trial started with other options (" + printable(record, 200) + ")" + redo);
  if (steps > 0 && fs::exists(dir / "config.toml", ec)) {
    const int64_t had = read_run_toml((dir / "config.toml").string()).train.steps;
    if (had != steps)
      throw InputError(where + ": holds a trial of " + std::to_string(had) + " steps, not " + std::to_string(steps) +
                       redo);
  }
  if (progress_state(dir).finished && fs::exists(dir / "final.safetensors", ec)) return TrialStart::Keep;
  const std::string failure = trial_failure(dir);
  if (!failure.empty())
    throw InputError(where + " " + failure + ": continue it with ductile train --resume " + where + redo);
  return fs::exists(dir / "latest.safetensors", ec) ? TrialStart::Resume : TrialStart::Restart;
}

std::string join_names(const std::vector<std::string>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
  return s;
}

void aggregate(const std::string& dir, const std::vector<std::string>& algos, const std::string& test_goals,
               const TestCondition& condition = {}) {
  std::ostringstream summary;
  summary << "algo,trials,max_return,final_return_mean,final_return_ci_lo,final_return_ci_hi,"
             "final_success_rate_mean,final_success_rate_ci_lo,final_success_rate_ci_hi,"
             "first_success_steps_mean,successful_trials";
  summary << ",trials_reaching_0.8,steps_to_0.8_mean,minutes_to_0.8_mean";
  if (!test_goals.empty()) {
    summary << ",test_success_rate_mean,test_success_rate_ci_lo,test_success_rate_ci_hi,"
               "test_final_L_mean,test_success_rates";
    // over seeds x goals, 95 % stratified bootstrap intervals (seeds within goals, and the goals)
    for (const char* t : {"0.06", "0.03"})
      for (const char* m : {"mean", "iqm"})
        summary << ",test_success_" << t << "_" << m << ",test_success_" << t << "_" << m << "_lo,test_success_" << t
                << "_" << m << "_hi";
    summary << ",test_final_L_iqm,test_final_L_iqm_lo,test_final_L_iqm_hi";
  }
  summary << "\n";
  // success against the threshold, over seeds x goals (with --test-goals)
  std::vector<double> thresholds;
  for (int k = 1; k <= 40; ++k) thresholds.push_back(0.005 * k);
  std::ostringstream curve_csv;
  curve_csv << "threshold";
  for (const auto& a : algos) curve_csv << "," << a;
  curve_csv << "\n";
  std::vector<std::vector<double>> curves;
  PlotSpec curve_plot;
  curve_plot.title = "held-out success against the threshold (seeds x goals)";
  curve_plot.x_label = "threshold on the final L";
  curve_plot.y_label = "success rate";
  PlotSpec plot;
  plot.title = "mean evaluation return (band: 95 % bootstrap interval over trials)";
  plot.x_label = "environment steps";
  plot.y_label = "return";
  const Color palette[] = {{31, 119, 180, 255}, {255, 127, 14, 255}, {44, 160, 44, 255}, {214, 39, 40, 255}};
  int ci = 0, summarised = 0;
  for (const auto& algo : algos) {
    std::vector<Progress> runs;
    std::vector<fs::path> trials;
    std::vector<fs::path> found;
    if (fs::is_directory(dir + "/" + algo))
      for (const auto& e : fs::directory_iterator(dir + "/" + algo))
        if (e.is_directory()) found.push_back(e.path());
    std::sort(found.begin(), found.end());
    // only finished trials are summarised; the others are named with what they are
    for (const auto& t : found) {
      const TrialState st = trial_state(t);
      if (st.finished)
        trials.push_back(t);
      else
        std::fprintf(stderr, "ductile: %s %s: left out of the summary\n", t.string().c_str(), st.what.c_str());
    }
    for (const auto& t : trials) runs.push_back(read_progress((t / "progress.csv").string()));
    if (runs.empty()) {
      std::fprintf(stderr, "ductile: %s/%s: no finished trials of %s yet: no row in the summary\n", dir.c_str(),
                   algo.c_str(), algo.c_str());
      continue;
    }
    ++summarised;
    double best = -INFINITY, succ_sum = 0;
    int succ_n = 0;
    size_t len = runs[0].steps.size();
    std::vector<double> finals, final_rates;
    for (const auto& r : runs) len = std::min(len, r.steps.size());
    for (size_t t = 0; t < runs.size(); ++t)
      if (runs[t].steps.size() != len)
        std::fprintf(stderr, "ductile: %s has %zu evaluations, another trial %zu: the summary uses the first %zu\n",
                     trials[t].string().c_str(), runs[t].steps.size(), len, len);
    for (const auto& r : runs) {
      for (size_t i = 0; i < len; ++i) best = std::max(best, r.eval[i]);
      finals.push_back(r.eval[len - 1]);
      final_rates.push_back(r.success_rate[len - 1]);
      for (size_t i = 0; i < len; ++i)
        if (r.success_rate[i] > 0) {
          succ_sum += r.steps[i];
          ++succ_n;
          break;
        }
    }
    const MeanCI fr = bootstrap_mean(finals), sr = bootstrap_mean(final_rates);
    summary << algo << "," << runs.size() << "," << num(best) << "," << num(fr.mean) << "," << num(fr.lo) << ","
            << num(fr.hi) << "," << num(sr.mean) << "," << num(sr.lo) << "," << num(sr.hi) << ","
            << (succ_n ? num(succ_sum / succ_n) : "") << "," << succ_n;
    // env steps and wall-clock minutes to a validation success rate of 0.8 (trials that reach it)
    {
      int reach = 0;
      double st = 0, mi = 0;
      for (const auto& r : runs)
        for (size_t i = 0; i < len; ++i)
          if (r.success_rate[i] >= 0.8) {
            ++reach;
            st += r.steps[i];
            mi += r.wall[i] / 60.0;
            break;
          }
      summary << "," << reach << "," << (reach ? num(st / reach) : "") << ","
              << (reach && std::isfinite(mi) ? num(mi / reach) : "");  // no wall times in older files: empty
    }
    if (!test_goals.empty()) {
      std::vector<double> rates, Ls;
      std::string each;
      for (const auto& t : trials) {
        const nlohmann::json j = test_trial(t, "best.safetensors", test_goals, condition);
        rates.push_back(j["success_rate"].get<double>());
        Ls.push_back(j["final_L_mean"].get<double>());
        each += (each.empty() ? "" : " ") + num(rates.back());
      }
      const MeanCI tr = bootstrap_mean(rates);
      summary << "," << num(tr.mean) << "," << num(tr.lo) << "," << num(tr.hi) << "," << num(bootstrap_mean(Ls).mean)
              << "," << each;
      // the seeds x goals matrix of final L (cached evaluations of older builds lack it: empty)
      ScoreMatrix L;
      std::vector<std::vector<int>> blew;
      for (const auto& t : trials) {
        const nlohmann::json j = test_trial(t, "best.safetensors", test_goals, condition);
        if (!j.contains("final_L") || !j["final_L"].is_array() || !j.contains("blowup")) {
          L.clear();
          break;
        }
        L.push_back(j["final_L"].get<std::vector<double>>());
        blew.push_back(j["blowup"].get<std::vector<int>>());
        if (blew.back().size() != L.back().size())
          throw InputError((t / "test_best.json").string() + ": \"blowup\" and \"final_L\" differ in length");
      }
      const bool full = !L.empty() && std::all_of(L.begin(), L.end(), [&](const auto& r) {
        return !r.empty() && r.size() == L[0].size();
      });
      const auto successes = [&](double threshold) {
        ScoreMatrix m = L;
        for (size_t i = 0; i < m.size(); ++i)
          for (size_t g = 0; g < m[i].size(); ++g) m[i][g] = !blew[i][g] && L[i][g] < threshold ? 1.0 : 0.0;
        return m;
      };
      for (double t : {0.06, 0.03})
        for (const auto& f : {aggregate_mean, aggregate_iqm}) {
          if (!full) {
            summary << ",,,";
            continue;
          }
          const Interval iv = stratified_bootstrap(successes(t), f, 10000, 20261218, true);
          summary << "," << num(iv.point) << "," << num(iv.lo) << "," << num(iv.hi);
        }
      if (full) {
        const Interval iv = stratified_bootstrap(L, aggregate_iqm, 10000, 20261218, true);
        summary << "," << num(iv.point) << "," << num(iv.lo) << "," << num(iv.hi);
        std::vector<double> c;
        PlotSeries cs{algo};
        cs.color = palette[ci % 4];
        for (double t : thresholds) {
          c.push_back(aggregate_mean(successes(t)));
          cs.x.push_back(t);
          cs.y.push_back(c.back());
        }
        curves.push_back(c);
        curve_plot.series.push_back(cs);
      } else {
        summary << ",,,";
        curves.emplace_back();
      }
    }
    summary << "\n";
    PlotSeries s{algo};
    s.color = palette[ci++ % 4];
    // the curve at most kCurvePoints evaluations (evenly spaced, the last one kept), so that
    // aggregation stays linear in the rows of progress.csv: each point's band is 10,000 resamples
    constexpr size_t kCurvePoints = 500;
    const size_t stride = std::max<size_t>(1, (len + kCurvePoints - 1) / kCurvePoints);
    std::vector<size_t> points;
    for (size_t i = 0; i < len; i += stride) points.push_back(i);
    if (points.back() != len - 1) points.push_back(len - 1);
    for (size_t i : points) {
      std::vector<double> at;
      for (const auto& r : runs) at.push_back(r.eval[i]);
      const MeanCI m = bootstrap_mean(at);
      s.x.push_back(runs[0].steps[i]);
      s.y.push_back(m.mean);
      s.lo.push_back(m.lo);
      s.hi.push_back(m.hi);
    }
    plot.series.push_back(s);
  }
  if (summarised == 0) throw InputError(printable(dir, 200) + ": no finished trials of " + join_names(algos) + " yet");
  write_file_atomic(dir + "/summary.csv", summary.str());
  const Font font = load_font("");
  const int W = 900, H = 560;
  const auto write_plot = [&](const PlotSpec& spec, const std::string& path) {
    DrawList dl(W, H, &font);
    dl.background = {255, 255, 255, 255};
    draw_plot(dl, spec, {10, 10}, {W - 10.0f, H - 10.0f});
    OffscreenRenderer r(W, H, font);
    const std::vector<uint8_t> png = encode_png(r.render(dl));
    write_file_atomic(path, std::string(png.begin(), png.end()));
  };
  write_plot(plot, dir + "/figure3.png");
  if (!curve_plot.series.empty()) {
    for (size_t k = 0; k < thresholds.size(); ++k) {
      curve_csv << num(thresholds[k]);
      for (const auto& c : curves) curve_csv << "," << (c.empty() ? std::string() : num(c[k]));
      curve_csv << "\n";
    }
    write_file_atomic(dir + "/test_success_curve.csv", curve_csv.str());
    write_plot(curve_plot, dir + "/test_success_curve.png");
  }
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string x; std::getline(ss, x, ',');)
    if (!x.empty()) out.push_back(x);
  return out;
}

// A preset of --presets: a name under assets/tasks/ (robust, pins, ...) or a TOML file; its trials go
// under DIR/STEM/.
struct Preset {
  std::string name, file;
};
std::vector<Preset> resolve_presets(const std::vector<std::string>& given) {
  std::vector<Preset> out;
  for (const auto& g : given) {
    Preset p;
    std::error_code ec;
    if (g.size() > 5 && g.compare(g.size() - 5, 5, ".toml") == 0) {
      if (!fs::is_regular_file(g, ec)) throw InputError("--presets: " + printable(g, 200) + ": no such file");
      p.file = fs::absolute(g).lexically_normal().string();
    } else {
      if (g.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") != std::string::npos)
        throw InputError("--presets: '" + printable(g, 60) + "' is neither a preset name of assets/tasks/ nor a .toml file");
      const std::string f = find_asset("tasks/" + g + ".toml");
      if (!fs::is_regular_file(f, ec)) throw InputError("--presets: no preset '" + g + "' in assets/tasks/");
      p.file = fs::absolute(f).lexically_normal().string();
    }
    p.name = fs::path(p.file).stem().string();
    for (const auto& q : out)
      if (q.name == p.name) throw InputError("--presets: '" + p.name + "' is given twice");
    out.push_back(p);
  }
  return out;
}

// summary.csv and figure3.png of DIR, or, for an experiment over presets, of each DIR/PRESET;
// names the listed trials that have not started (a queue's)
void aggregate_experiment(const std::string& dir, const std::vector<std::string>& algos, const std::string& test_goals,
                          const TestCondition& condition) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(printable(dir, 200) + ": no such experiment directory");
  const fs::path listed = fs::path(dir) / "slurm" / "trials.txt";
  if (fs::is_regular_file(listed, ec)) {
    std::istringstream lines(read_text_file(listed.string()));
    for (std::string t; std::getline(lines, t);)
      if (!t.empty() && !fs::exists(t, ec))  // a trial that failed before it made its directory, or queued
        std::fprintf(stderr, "ductile: %s %s: left out of the summary\n", printable(t, 200).c_str(),
                     trial_state(t).what.c_str());
  }
  const auto holds_algos = [&](const fs::path& d) {
    for (const auto& a : algos)
      if (fs::is_directory(d / a, ec)) return true;
    return false;
  };
  std::vector<std::string> groups;
  if (holds_algos(dir)) {
    groups.push_back(dir);
  } else {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_directory() && holds_algos(e.path())) groups.push_back(e.path().string());
    std::sort(groups.begin(), groups.end());
  }
  if (groups.empty())
    throw InputError(printable(dir, 200) + ": no trials of " + join_names(algos) + " (DIR/ALGO/seed_N or DIR/PRESET/ALGO/seed_N)");
  if (groups.size() > 1 && !test_goals.empty())
    throw InputError("--test-goals: " + printable(dir, 200) + " holds several presets; give each its own set with "
                     "experiment --aggregate DIR/PRESET --test-goals SET");
  for (const auto& g : groups) {
    aggregate(g, algos, test_goals, condition);
    std::printf("wrote %s/summary.csv and %s/figure3.png\n", g.c_str(), g.c_str());
  }
}

void register_experiment(CLI::App& app) {
  struct Opts {
    std::string algos = "ddpg,td3,sac", env = "wire", goal, out, aggregate_dir, config, test_goals, presets;
    std::string launcher = "local";
    std::vector<std::string> overrides;
    int trials = 5, steps = 0, jobs = 0;
    bool print = false, force = false, wait = false, dry_run = false;
    cli::SlurmOptions slurm;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd =
      app.add_subcommand("experiment", "several trials of several algorithms, then summary.csv and figure3.png");
  cmd->add_option("--algos", o->algos, "comma-separated algorithms (default ddpg,td3,sac)");
  cmd->add_option("--trials", o->trials, "trials (seeds 0 .. N-1) per algorithm")->check(CLI::PositiveNumber);
  cmd->add_option("--steps", o->steps, "environment steps per trial")->check(CLI::PositiveNumber);
  cmd->add_option("--jobs", o->jobs, "trials at once (default: the number of cores)")->check(CLI::PositiveNumber);
  cmd->add_option("--env", o->env, "wire or pendulum")->check(CLI::IsMember({"wire", "pendulum"}));
  cmd->add_option("--goal", o->goal, "goal file of the wire");
  auto* config = cmd->add_option("--config", o->config,
                  "TOML file passed to every trial; with --aggregate, applied over each checkpoint's configuration "
                  "for --test-goals");
  cmd->add_option("--presets", o->presets,
                  "comma-separated task presets (names of assets/tasks/, or .toml files): the trials of each under "
                  "DIR/PRESET/, with the preset as their --config")
      ->excludes(config);
  cli::add_set_option(cmd, o->overrides,
                      "override passed to every trial (repeatable); with --aggregate, the condition of --test-goals "
                      "(e.g. task.threshold=0.03)");
  cmd->add_flag("--print-commands", o->print, "print one `ductile train` command per trial and exit");
  cmd->add_option("--aggregate", o->aggregate_dir,
                  "only build summary.csv and figure3.png from the finished trials in DIR (and name the others)");
  cmd->add_option("--test-goals", o->test_goals,
                  "held-out goal set: evaluate every trial's best.safetensors on it (summary.csv's test_ columns)");
  cmd->add_option("--out", o->out, "experiment directory (DIR/ALGO/seed_N/ per trial)");
  cmd->add_flag("--force", o->force,
                "pass --force to every trial: start over where a trial directory holds a run (without it, a local "
                "run keeps the finished trials and continues the cut-off ones)");
  cmd->add_option("--launcher", o->launcher,
                  "local: the trials run here, --jobs at once (default); slurm: one Slurm array task per trial")
      ->check(CLI::IsMember({"local", "slurm"}));
  cmd->add_option("--partition", o->slurm.partition, "slurm: the partition");
  cmd->add_option("--time", o->slurm.time, "slurm: time limit of one task (sbatch's format, e.g. 30:00)");
  cmd->add_option("--cpus-per-task", o->slurm.cpus_per_task, "slurm: cores of one task (default 1)")
      ->check(CLI::Range(1, 4096));
  cmd->add_option("--mem", o->slurm.mem, "slurm: memory of one task (sbatch's format, e.g. 4G)");
  cmd->add_option("--signal-lead", o->slurm.signal_lead,
                  "slurm: seconds before the time limit at which a task saves and requeues itself (default 120)")
      ->check(CLI::Range(1, 65535));
  cmd->add_option("--sbatch", o->slurm.sbatch_args, "slurm: one more sbatch option for the script (repeatable), "
                  "e.g. --sbatch=--account=X");
  cmd->add_flag("--wait", o->wait, "slurm: wait until every task has ended, then aggregate");
  cmd->add_flag("--dry-run", o->dry_run, "slurm: write DIR/slurm/array.sbatch and print how to submit it, only");
  cmd->callback([o, cmd] {
    cli::exit_code() = cli::guarded([&] {
      const auto algos = split_list(o->algos);
      if (algos.empty()) throw InputError("--algos: no algorithm given");
      if (!o->test_goals.empty()) goal_files_in(o->test_goals);  // refuse a bad set before training
      for (const auto& a : algos)
        if (std::find(algorithm_names().begin(), algorithm_names().end(), a) == algorithm_names().end())
          throw InputError("--algos: unknown algorithm '" + a + "'");
      const bool slurm = o->launcher == "slurm";
      for (const char* f : {"--partition", "--time", "--cpus-per-task", "--mem", "--signal-lead", "--sbatch", "--wait",
                            "--dry-run"})
        if (!slurm && cmd->count(f)) throw InputError(std::string(f) + " is an option of --launcher slurm");
      if (o->wait && o->dry_run) throw InputError("--wait and --dry-run: a dry run submits nothing to wait for");
      if (cmd->count("--jobs") && slurm) throw InputError("--jobs is an option of --launcher local (Slurm schedules)");
      if (!o->aggregate_dir.empty()) {
        // with --aggregate, --config and --set are the condition the held-out goals are judged under
        aggregate_experiment(o->aggregate_dir, algos, o->test_goals, {o->config, o->overrides});
        return 0;
      }
      if (o->out.empty()) throw InputError("experiment needs --out DIR (or --aggregate DIR)");
      const std::vector<Preset> presets = resolve_presets(split_list(o->presets));
      if (presets.size() > 1 && !o->test_goals.empty())
        throw InputError("--test-goals with several --presets: each preset has its own held-out instances; aggregate "
                         "each with experiment --aggregate DIR/PRESET --test-goals SET");
      char exe[4096];
      const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
      const std::string self = n > 0 ? std::string(exe, n) : "ductile";
      // absolute paths, so that each command runs from any directory
      const auto absolute = [](const std::string& p) {
        std::string a = p.empty() ? p : fs::absolute(p).lexically_normal().string();
        while (a.size() > 1 && a.back() == '/') a.pop_back();  // DIR/ names DIR
        return a;
      };
      const std::string out_dir = absolute(o->out), goal = absolute(o->goal);
      std::vector<cli::Trial> trials;
      std::vector<Preset> groups = presets;
      if (groups.empty()) groups.push_back({"", absolute(o->config)});
      for (const auto& g : groups)
        for (const auto& a : algos)
          for (int t = 0; t < o->trials; ++t) {
            const std::string dir =
                out_dir + (g.name.empty() ? "" : "/" + g.name) + "/" + a + "/seed_" + std::to_string(t);
            std::vector<std::string> c = {self,   "train",  "--algo",          a,       "--env",
                                          o->env, "--seed", std::to_string(t), "--out", dir};
            if (o->steps > 0) c.insert(c.end(), {"--steps", std::to_string(o->steps)});
            if (o->force) c.push_back("--force");
            if (!goal.empty()) c.insert(c.end(), {"--goal", goal});
            if (!g.file.empty()) c.insert(c.end(), {"--config", g.file});
            for (const auto& kv : o->overrides) c.insert(c.end(), {"--set", kv});
            trials.push_back({dir, c});
          }
      if (o->print) {
        for (const auto& t : trials) {
          // the absolute path of this executable and of the files, so that the lines run anywhere
          std::string line;
          for (size_t i = 0; i < t.command.size(); ++i) line += (i ? " " : "") + cli::shell_quote(t.command[i]);
          std::printf("%s\n", line.c_str());
        }
        return 0;
      }
      ensure_output_dir(o->out);
      // one experiment at a time in a directory (each trial also holds its own run lock)
      const DirLock lock(o->out, "ductile experiment");
      const TestCondition condition{presets.empty() ? o->config : std::string(), o->overrides};
      const volatile std::sig_atomic_t* stop = cli::catch_stop_signals();
      if (slurm) {
        const std::string last_job = out_dir + "/slurm/job_id";
        if (!o->dry_run && fs::exists(last_job)) {
          std::string id = read_text_file(last_job);
          while (!id.empty() && std::isspace(static_cast<unsigned char>(id.back()))) id.pop_back();
          if (!id.empty() && id.find_first_not_of("0123456789") == std::string::npos && cli::job_queued(id) == 1)
            throw InputError(printable(out_dir, 200) + ": its Slurm job " + id +
                             " is still queued or running; wait for it (squeue), or choose another --out");
        }
        const std::string script = cli::write_array_script(out_dir, trials, o->slurm);
        if (o->dry_run) {
          std::printf("wrote %s (%zu array tasks); submit it with: sbatch %s\n", script.c_str(), trials.size(),
                      script.c_str());
          return 0;
        }
        const std::string job = cli::submit_array(script);
        write_file_atomic(out_dir + "/slurm/job_id", job + "\n");
        std::printf("submitted %s: Slurm job %s, %zu array tasks (logs %s/slurm/task_N.out)\n", script.c_str(),
                    job.c_str(), trials.size(), out_dir.c_str());
        if (!o->wait) {
          std::printf("when they have ended: ductile experiment --algos %s --aggregate %s\n", o->algos.c_str(),
                      cli::shell_quote(out_dir).c_str());
          return 0;
        }
        std::fflush(stdout);
        if (!cli::wait_for_job(job, stop)) {
          std::fprintf(stderr, "ductile: stopped waiting (signal %d); job %s goes on: aggregate it later with "
                       "ductile experiment --aggregate %s\n", static_cast<int>(*stop), job.c_str(), out_dir.c_str());
          return kTrainStopped;
        }
      } else {
        const int jobs = o->jobs > 0 ? o->jobs : std::max(1u, std::thread::hardware_concurrency());
        // every trial's start is decided before the first one runs (a refusal leaves nothing running)
        std::vector<TrialStart> plan(trials.size(), TrialStart::Fresh);
        if (!o->force)
          for (size_t i = 0; i < trials.size(); ++i) plan[i] = local_start(trials[i], o->steps);
        size_t next = 0;
        std::map<pid_t, std::string> running;
        bool forwarded = false;
        while (next < trials.size() || !running.empty()) {
          while (!*stop && static_cast<int>(running.size()) < jobs && next < trials.size()) {
            const size_t index = next++;
            const auto& t = trials[index];
            const TrialStart start = plan[index];
            if (start == TrialStart::Keep) {
              write_file_atomic(t.dir + ".status", "0\n");
              std::fprintf(stderr, "kept %s (finished)\n", t.dir.c_str());
              continue;
            }
            std::vector<std::string> command = t.command;
            if (start == TrialStart::Resume) command = {t.command[0], "train", "--resume", t.dir};
            if (start == TrialStart::Restart) command.push_back("--force");
            const std::string log = t.dir + ".log";
            fs::create_directories(fs::path(t.dir).parent_path());
            fs::remove(t.dir + ".status");
            if (start != TrialStart::Resume) write_file_atomic(t.dir + ".command", trial_options(t));
            const pid_t pid = ::fork();
            if (pid == 0) {
              // the child: its stderr (progress) goes to the trial's log
              const char* mode = start == TrialStart::Resume ? "a" : "w";  // a resumed trial's log goes on
              if (!std::freopen(log.c_str(), mode, stderr) || !std::freopen("/dev/null", "w", stdout)) _exit(126);
              std::vector<char*> argv;
              for (const auto& w : command) argv.push_back(const_cast<char*>(w.c_str()));
              argv.push_back(nullptr);
              ::execv(argv[0], argv.data());
              _exit(127);
            }
            running[pid] = t.dir;
            std::fprintf(stderr, "%s %s\n", start == TrialStart::Resume ? "resumed" : "started", t.dir.c_str());
          }
          if (running.empty()) break;
          if (*stop && !forwarded) {
            // a signal to this process alone reaches the trials too (they stop at a step boundary)
            for (const auto& r : running) ::kill(r.first, SIGUSR1);
            forwarded = true;
          }
          // polled, so that a signal that comes just before the wait is seen within 20 ms
          int status = 0;
          pid_t done = 0;
          while ((done = ::waitpid(-1, &status, WNOHANG)) == 0 && !(*stop && !forwarded))
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
          if (done == 0) continue;  // a signal: passed on to the trials first
          if (done < 0) {
            if (errno == EINTR) continue;
            break;
          }
          const auto it = running.find(done);
          if (it == running.end()) continue;
          const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
          if (code != kTrainStopped) write_file_atomic(it->second + ".status", std::to_string(code) + "\n");
          std::fprintf(stderr, "%s %s\n", code == 0 ? "finished" : code == kTrainStopped ? "interrupted" : "FAILED",
                       it->second.c_str());
          running.erase(it);
        }
        if (*stop) {
          std::fprintf(stderr, "ductile: experiment stopped by signal %d; the trials that ran saved latest.safetensors: "
                       "the same command continues them\n", static_cast<int>(*stop));
          return kTrainStopped;
        }
      }
      // the trials' own status files say which failed
      std::vector<std::string> failed;
      for (const auto& t : trials) {
        const TrialState st = trial_state(t.dir);
        if (!st.finished) failed.push_back(t.dir + " " + st.what);
      }
      aggregate_experiment(out_dir, algos, o->test_goals, condition);
      std::printf("%zu trials (%zu not finished)\n", trials.size(), failed.size());
      return failed.empty() ? 0 : 1;
    });
  });
}

// [SECTION] bench agents
double sgemm_gflops() {
  const int n = 512;
  nn::Mat a = nn::Mat::Random(n, n), b = nn::Mat::Random(n, n), c(n, n);
  c.noalias() = a * b;
  const auto t0 = clock_type::now();
  int reps = 0;
  while (std::chrono::duration<double>(clock_type::now() - t0).count() < 1.0) {
    c.noalias() = a * b;
    ++reps;
  }
  return 2.0 * n * n * n * reps / std::chrono::duration<double>(clock_type::now() - t0).count() / 1e9;
}

void register_bench_agents(CLI::App& app) {
  struct Opts {
    bool json = false;
    double seconds = 3;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.get_subcommand("bench")->add_subcommand("agents", "gradient updates and training steps per second");
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--seconds", o->seconds, "measuring time per figure")->check(cli::finite_in(0.01, 3600));
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const Config cfg;
      const int obs_dim = cfg.task.tracked_points - 2 + 6, act_dim = 1;
      nlohmann::json j;
      j["sgemm_gflops"] = sgemm_gflops();
      for (const auto& algo : algorithm_names()) {
        AgentConfigs ac;
        auto agent = make_agent(algo, ac, obs_dim, act_dim, 1);
        ReplayBuffer rb(obs_dim, act_dim, 20000);
        Rng rng(1);
        Eigen::VectorXf ob = Eigen::VectorXf::Random(obs_dim), a(1);
        for (int i = 0; i < 20000; ++i) {
          a[0] = static_cast<float>(rng.uniform(-1, 1));
          rb.add(ob, a, static_cast<float>(rng.normal()), Eigen::VectorXf::Random(obs_dim), false, false);
        }
        Batch batch;
        auto t0 = clock_type::now();
        int updates = 0;
        while (std::chrono::duration<double>(clock_type::now() - t0).count() < o->seconds) {
          rb.sample(agent->batch_size(), rng, batch);
          agent->update(batch, rng);
          ++updates;
        }
        const double ups = updates / std::chrono::duration<double>(clock_type::now() - t0).count();
        // the same on one core, with the matrix products timed: their share of an update
        g_pairs_parallel = false;
        nn::ProductClock::nanoseconds = 0;
        nn::ProductClock::on = true;
        t0 = clock_type::now();
        int updates1 = 0;
        while (std::chrono::duration<double>(clock_type::now() - t0).count() < o->seconds) {
          rb.sample(agent->batch_size(), rng, batch);
          agent->update(batch, rng);
          ++updates1;
        }
        const double wall1 = std::chrono::duration<double>(clock_type::now() - t0).count();
        nn::ProductClock::on = false;
        g_pairs_parallel = true;
        const double share1 = 1e-9 * static_cast<double>(nn::ProductClock::nanoseconds.load()) / wall1;
        // end to end on the wire: act, step, store, update
        WireEnv env(cfg, make_sine_goal(cfg, parse_sine(kDefaultSine)).curvature);
        Eigen::VectorXd obs = env.reset(0);
        t0 = clock_type::now();
        int steps = 0;
        while (std::chrono::duration<double>(clock_type::now() - t0).count() < o->seconds) {
          const Eigen::VectorXf act = agent->act_explore(obs.cast<float>(), false, rng);
          const StepResult r = env.step(act.cast<double>());
          rb.add(obs.cast<float>(), act, static_cast<float>(r.reward), r.observation.cast<float>(), r.terminated,
                 r.truncated);
          obs = r.truncated || r.terminated ? env.reset(steps) : r.observation;
          rb.sample(agent->batch_size(), rng, batch);
          agent->update(batch, rng);
          ++steps;
        }
        const double sps = steps / std::chrono::duration<double>(clock_type::now() - t0).count();
        j[algo] = {{"updates_per_s", ups},
                   {"env_steps_per_s", sps},
                   {"updates_per_s_one_core", updates1 / wall1},
                   {"product_share_one_core", share1}};
      }
      // the small configuration end to end: `ductile train` on Pendulum, 64x64 networks, batch
      // 100, learning from step 100, 10,000 steps, one evaluation at the end (10 episodes)
      for (const auto& algo : algorithm_names()) {
        RunSpec spec;
        spec.algo = algo;
        spec.env = "pendulum";
        Settings s;
        bind(s, spec);
        for (const char* kv : {"hidden1=64", "hidden2=64", "batch_size=100", "min_steps_learn=100"})
          s.apply_override(algo + "." + kv);
        spec.train.steps = spec.train.eval_interval = spec.train.checkpoint_interval = 10000;
        TrainOptions opt;
        opt.out_dir = (fs::temp_directory_path() / ("ductile_bench_small_" + std::to_string(::getpid()))).string();
        opt.force = true;
        opt.quiet = true;
        const auto t0 = clock_type::now();
        if (train(spec, opt) != 0) throw std::runtime_error("the small configuration's training failed");
        const double wall = std::chrono::duration<double>(clock_type::now() - t0).count();
        const CsvTable t = read_csv_table(opt.out_dir + "/progress.csv");
        const double ups = t.rows.back()[t.column("updates_per_s", "progress.csv")];
        fs::remove_all(opt.out_dir);
        // the share of the matrix products in its updates, timed apart (the clock's cost is a
        // large part of a product of these sizes, so it stays out of the wall time above)
        double small_share = 0;
        {
          auto agent = make_agent(algo, spec.agents, 3, 1, 1);
          ReplayBuffer rb(3, 1, 5000);
          Rng rng(1);
          Eigen::VectorXf ob(3), a(1);
          for (int i = 0; i < 5000; ++i) {
            for (int k = 0; k < 3; ++k) ob[k] = static_cast<float>(rng.uniform(-1, 1));
            a[0] = static_cast<float>(rng.uniform(-1, 1));
            rb.add(ob, a, static_cast<float>(rng.normal()), ob, false, false);
          }
          Batch batch;
          nn::ProductClock::nanoseconds = 0;
          nn::ProductClock::on = true;
          const auto u0 = clock_type::now();
          while (std::chrono::duration<double>(clock_type::now() - u0).count() < std::min(1.0, o->seconds)) {
            rb.sample(agent->batch_size(), rng, batch);
            agent->update(batch, rng);
          }
          small_share = 1e-9 * static_cast<double>(nn::ProductClock::nanoseconds.load()) /
                        std::chrono::duration<double>(clock_type::now() - u0).count();
          nn::ProductClock::on = false;
        }
        j["small"][algo] = {{"wall_s", wall},
                            {"updates_per_s", ups},
                            {"env_steps_per_s", 10000 / wall},
                            {"product_share_of_updates", small_share}};
      }
      if (o->json) {
        std::printf("%s\n", j.dump(2).c_str());
      } else {
        std::printf("single-core SGEMM (512x512, Eigen): %.1f GFLOP/s\n", j["sgemm_gflops"].get<double>());
        std::printf("default sizes (DDPG and TD3 400x300 with batch 100, SAC 256x256 with batch 256)\n");
        std::printf("%6s %16s %22s %18s %22s\n", "algo", "updates/s", "wire training steps/s", "updates/s, 1 core",
                    "matrix products, 1 core");
        for (const auto& algo : algorithm_names())
          std::printf("%6s %16.0f %22.0f %18.0f %21.1f%%\n", algo.c_str(), j[algo]["updates_per_s"].get<double>(),
                      j[algo]["env_steps_per_s"].get<double>(), j[algo]["updates_per_s_one_core"].get<double>(),
                      100 * j[algo]["product_share_one_core"].get<double>());
        std::printf("small: Pendulum, 64x64, batch 100, 10,000 steps of `ductile train` (one evaluation)\n");
        std::printf("%6s %10s %16s %22s %22s\n", "algo", "wall s", "updates/s", "env steps/s", "products in updates");
        for (const auto& algo : algorithm_names())
          std::printf("%6s %10.2f %16.0f %22.0f %21.1f%%\n", algo.c_str(), j["small"][algo]["wall_s"].get<double>(),
                      j["small"][algo]["updates_per_s"].get<double>(),
                      j["small"][algo]["env_steps_per_s"].get<double>(),
                      100 * j["small"][algo]["product_share_of_updates"].get<double>());
      }
      return 0;
    });
  });
}

}  // namespace

void register_agent_commands(CLI::App& app) {
  register_train(app);
  register_eval(app);
  register_upgrade_checkpoint(app);
  register_experiment(app);
  register_bench_agents(app);
}

}  // namespace ductile
