// ductile — subcommands on the wire: curvature, goal, goals, baseline, rollout, config, verify.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/cli_common.hpp"
#include "app/script.hpp"
#include "core/baseline.hpp"
#include "core/curvature.hpp"
#include "core/env.hpp"
#include "core/goal.hpp"
#include "core/goal_family.hpp"
#include "core/io.hpp"
#include "core/verify.hpp"

namespace ductile {
namespace {

using cli::ConfigOptions;
using cli::guarded;

// [SECTION] curvature
void register_curvature(CLI::App& app) {
  struct Opts {
    std::string file;
    bool is_signed = false;
    double l = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("curvature", "discrete curvature (eqs. 1-3) of points in a CSV file");
  cmd->add_option("POINTS", o->file, "CSV with rows x,y or x,y,z (header optional)")->required();
  cmd->add_flag("--signed", o->is_signed, "signed planar curvature (sign of the z of T_ij x T_jk)");
  cmd->add_option("--segment-length", o->l, "l of eq. (1) in the points' unit (default: mean of the two tangents)")
      ->check(cli::finite_in(1e-300, 1e300));
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      const Eigen::MatrixXd p = read_numeric_csv(o->file, 2, 3);
      if (p.rows() < 3) throw InputError(o->file + ": needs at least 3 points, got " + std::to_string(p.rows()));
      CurvatureOptions opt;
      opt.is_signed = o->is_signed;
      opt.l = o->l;
      std::vector<double> k;
      try {
        k = discrete_curvature(p, opt);
      } catch (const std::invalid_argument& e) {
        throw InputError(o->file + ": " + e.what());
      }
      std::string out;
      for (double v : k) out += num(v) + "\n";
      std::fputs(out.c_str(), stdout);
      return 0;
    });
  });
}

// [SECTION] goal
void register_goal(CLI::App& app) {
  struct Opts {
    ConfigOptions cfg;
    std::string sine, out;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("goal", "make a goal shape by driving the grip along a sinusoid");
  cmd->add_option("--sine", o->sine, "AMPLITUDE,PERIOD,DURATION in m, s, s (e.g. 0.02,8,3)")->required();
  o->cfg.add_to(cmd);
  cmd->add_option("--out", o->out, "goal file to write (JSON)")->required();
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      const Config cfg = o->cfg.resolve();
      const SineSpec s = parse_sine(o->sine);
      const auto parent = std::filesystem::path(o->out).parent_path();
      if (!parent.empty()) ensure_output_dir(parent.string());
      const Goal g = make_sine_goal(cfg, s);
      save_goal(g, o->out);
      std::vector<double> straight(g.curvature.size(), 0.0);
      std::printf("wrote %s: %zu curvature values, L(straight, goal) = %.4f, %zu control steps\n", o->out.c_str(),
                  g.curvature.size(), curvature_distance(straight, g.curvature), g.actions.size());
      return 0;
    });
  });
}

// [SECTION] goals
void register_goals(CLI::App& app) {
  struct Opts {
    ConfigOptions cfg;
    std::string family, out;
    int count = 0;
    uint64_t seed = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("goals", "draw a set of goals from a goal family and write them with an index");
  cmd->add_option("--family", o->family,
                  "TOML file with the family's [goals] keys (default: the goal-conditioned task's training family)");
  cmd->add_option("--count", o->count, "goals to draw (1 .. 10000)")->required()->check(CLI::Range(1, 10000));
  cmd->add_option("--seed", o->seed, "seed of the set (goal i is drawn with goal_set_seed(seed, i))");
  o->cfg.add_to(cmd);
  cmd->add_option("--out", o->out, "directory to write goal_0000.json ... and index.json to")->required();
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      Config cfg = o->cfg.resolve();
      if (!o->family.empty()) {
        load_config_file(cfg, o->family);
        validate(cfg);
      }
      if (o->seed >= (1ULL << 20)) throw InputError("--seed: " + std::to_string(o->seed) + " is not below 2^20");
      if (std::filesystem::exists(o->out + "/index.json"))
        throw InputError("--out: " + o->out + " already holds a goal set (index.json); choose another directory");
      ensure_output_dir(o->out);
      const GoalFamily family(cfg);
      nlohmann::json index = {{"format", "ductile-goal-set"}, {"version", 1}, {"count", o->count}, {"seed", o->seed}};
      nlohmann::json fam = nlohmann::json::object();
      for (const auto& f : config_fields())
        if (f.key.rfind("goals.", 0) == 0) fam[f.key] = nlohmann::json::parse(get_text(cfg, f.key));
      index["family"] = fam;
      index["goals"] = nlohmann::json::array();
      double Lmin = INFINITY, Lmax = 0;
      cli::ProgressLine progress("goals");
      for (int i = 0; i < o->count; ++i) {
        progress.update(i, o->count, "goals");
        const uint64_t seed = goal_set_seed(o->seed, i);
        const EpisodeDraw d = family.draw(seed);
        char name[32];
        std::snprintf(name, sizeof name, "goal_%04d.json", i);
        save_goal(d.goal, o->out + "/" + name);
        const double L = curvature_distance(d.goal.curvature, family.straight());
        Lmin = std::min(Lmin, L);
        Lmax = std::max(Lmax, L);
        nlohmann::json e = {{"file", name}, {"seed", seed}, {"L_straight", L}, {"redraws", d.redraws}};
        if (d.goal_file >= 0)
          e["source"] = family.files()[d.goal_file];
        else
          e["sine"] = {
              {"amplitude", d.goal.sine.amplitude}, {"period", d.goal.sine.period}, {"duration", d.goal.sine.duration}};
        index["goals"].push_back(e);
      }
      // the index last: a set without one is unfinished
      write_file_atomic(o->out + "/index.json", index.dump(1) + "\n");
      std::printf("wrote %d goals to %s/ (L from the straight wire %.3f .. %.3f)\n", o->count, o->out.c_str(), Lmin,
                  Lmax);
      return 0;
    });
  });
}

// [SECTION] baseline
void register_baseline(CLI::App& app) {
  struct Opts {
    ConfigOptions cfg;
    std::string goal, goals, out, library_family,
        only = "monotone_push,two_phase,open_loop,oracle,nearest_neighbour,mpc";
    int library = 1000, mpc_every = 5;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "baseline",
      "scripted baselines per goal or episode instance: monotone push, two-phase push-then-pull, open loop, "
      "oracle, nearest-neighbour replay, model-predictive control");
  auto* one = cmd->add_option("--goal", o->goal, "one goal file");
  auto* set = cmd->add_option("--goals", o->goals, "a folder of goal files (a goal set)");
  one->excludes(set);
  o->cfg.add_to(cmd);
  cmd->add_option("--only", o->only, "comma-separated baselines to run (default: all six)");
  cmd->add_option("--library", o->library, "training-family goals nearest_neighbour chooses from (default 1000)")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--library-family", o->library_family,
                  "TOML file with the [goals] keys of the family the library is drawn from (default: the training "
                  "family, assets/goals/family.toml, whatever family the goals came from)");
  cmd->add_option("--mpc-every", o->mpc_every, "control steps between the plans of mpc (default 5)")
      ->check(CLI::Range(1, 100000));
  cmd->add_flag("--json", o->json, "print the summary as JSON on stdout");
  cmd->add_option("--out", o->out, "directory for baselines.csv and baselines.json");
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      if (o->goal.empty() && o->goals.empty()) throw InputError("baseline needs --goal FILE or --goals DIR");
      static const std::vector<std::string> kNames = {"monotone_push", "two_phase", "open_loop",
                                                      "oracle",        "nearest_neighbour", "mpc"};
      std::vector<bool> on(kNames.size(), false);
      {
        std::stringstream ss(o->only);
        for (std::string x; std::getline(ss, x, ',');) {
          const auto it = std::find(kNames.begin(), kNames.end(), x);
          if (it == kNames.end()) throw InputError("--only: unknown baseline '" + printable(x, 60) + "'");
          on[it - kNames.begin()] = true;
        }
      }
      const std::vector<std::string> files = o->goal.empty() ? goal_files_in(o->goals) : std::vector{o->goal};
      // the task: --config and --set, else the configuration the first goal was made with
      Config task;
      if (o->cfg.file.empty() && o->cfg.overrides.empty()) {
        task = load_goal_as_made(files[0]).config;
      } else {
        task = o->cfg.resolve();
      }
      const Config cfg = scripted_task(task);  // scripts see no goal
      std::vector<Goal> goals;
      for (const auto& f : files) goals.push_back(load_goal(f, cfg));
      if (!o->out.empty()) ensure_output_dir(o->out);
      const std::vector<Push> pushes = on[0] ? monotone_pushes(cfg, default_push_speeds()) : std::vector<Push>{};
      const bool plan_nominal = on[1] || on[2];
      const std::vector<TwoPhaseShape> grid = plan_nominal ? two_phase_grid(cfg) : std::vector<TwoPhaseShape>{};
      // the library: the training family (the [goals] defaults), not the family the goals came from
      Config library_task = task;
      library_task.goals = GoalFamilyDef();
      if (!o->library_family.empty()) {
        load_config_file(library_task, o->library_family);
        validate(library_task);
      }
      const std::vector<Goal> library = on[4] ? training_library(library_task, o->library) : std::vector<Goal>{};
      std::ostringstream csv;
      // columns of each baseline run: PREFIX_final_L, PREFIX_return, PREFIX_success_step (the
      // monotone push's prefix is "push", as in the files of version 1)
      const auto prefix = [&](size_t b) { return b == 0 ? std::string("push") : kNames[b]; };
      csv << "goal";
      for (size_t b = 0; b < kNames.size(); ++b)
        if (on[b]) csv << "," << prefix(b) << "_final_L," << prefix(b) << "_return," << prefix(b) << "_success_step";
      csv << ",push_speed,push_steps,two_phase_push,two_phase_pull,oracle_push,oracle_pull,neighbour,mpc_plans\n";
      std::vector<int> ok(kNames.size(), 0);
      std::vector<double> sumL(kNames.size(), 0.0);
      cli::ProgressLine progress("baseline");
      for (size_t i = 0; i < goals.size(); ++i) {
        progress.update(static_cast<long long>(i), static_cast<long long>(goals.size()), "goals");
        const Goal& goal = goals[i];
        const std::vector<double>& g = goal.curvature;
        const Instance& inst = goal.instance;  // the nominal straight start for goals of versions 1 and 2
        std::vector<ScriptOutcome> res(kNames.size());
        NearestPush np;
        NearestTwoPhase nt, orc;
        int neighbour = -1, plans = 0;
        if (on[0]) {
          np = nearest_push(pushes, g);
          res[0] = run_script(cfg, g, std::vector<double>(np.push.steps, -np.push.speed));
        }
        if (plan_nominal) nt = nearest_two_phase(cfg, grid, g);
        const std::vector<double> plan = two_phase_actions(nt.script, cfg.task.episode_steps);
        if (on[1]) res[1] = run_script(cfg, g, plan);
        if (on[2]) res[2] = run_script(cfg, g, plan, inst, true);
        if (on[3]) {
          orc = nearest_two_phase(cfg, two_phase_grid(cfg, 3, inst), g, 3, inst);
          res[3] = run_script(cfg, g, two_phase_actions(orc.script, cfg.task.episode_steps), inst, false);
        }
        if (on[4]) {
          neighbour = nearest_goal(library, g);
          res[4] = run_script(cfg, g, library[neighbour].actions, inst, true);
        }
        if (on[5]) {
          MpcOptions mo;
          mo.replan_every = o->mpc_every;
          const MpcOutcome m = run_mpc(cfg, g, inst, mo);
          res[5] = m.outcome;
          plans = m.plans;
        }
        csv << files[i];
        std::string line;
        for (size_t b = 0; b < kNames.size(); ++b) {
          if (!on[b]) continue;
          ok[b] += res[b].success_step >= 0;
          sumL[b] += res[b].final_distance;
          csv << "," << num(res[b].final_distance) << "," << num(res[b].episode_return) << "," << res[b].success_step;
          char part[96];
          std::snprintf(part, sizeof part, " %s L %.4f%s", kNames[b].c_str(), res[b].final_distance,
                        res[b].success_step >= 0 ? " (success)" : "");
          line += part;
        }
        csv << "," << num(np.push.speed) << "," << np.push.steps << "," << num(nt.script.push) << ","
            << num(nt.script.pull) << "," << num(orc.script.push) << "," << num(orc.script.pull) << "," << neighbour
            << "," << plans << "\n";
        if (!o->json) std::fprintf(stderr, "%s:%s\n", files[i].c_str(), line.c_str());
      }
      const double n = static_cast<double>(goals.size());
      nlohmann::json j = {{"goals", goals.size()}, {"threshold", cfg.task.threshold}};
      std::string summary;
      for (size_t b = 0; b < kNames.size(); ++b) {
        if (!on[b]) continue;
        j[kNames[b]] = {{"success_rate", ok[b] / n}, {"final_L_mean", sumL[b] / n}};
        char part[128];
        std::snprintf(part, sizeof part, "%s%s %.3f (mean final L %.4f)", summary.empty() ? "" : ", ",
                      kNames[b].c_str(), ok[b] / n, sumL[b] / n);
        summary += part;
      }
      if (on[4]) j["nearest_neighbour"]["library"] = o->library;
      if (on[5]) j["mpc"]["replan_every"] = o->mpc_every;
      if (!o->out.empty()) {
        write_file_atomic(o->out + "/baselines.csv", csv.str());
        write_file_atomic(o->out + "/baselines.json", j.dump(2) + "\n");
      }
      if (o->json)
        std::printf("%s\n", j.dump(2).c_str());
      else
        std::printf("%zu goal(s), success rate: %s\n", goals.size(), summary.c_str());
      return 0;
    });
  });
}

// [SECTION] rollout
void register_rollout(CLI::App& app) {
  struct Opts {
    ConfigOptions cfg;
    ActionScriptOptions script;
    std::string goal, out;
    int steps = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("rollout", "run one episode with scripted actions and record it");
  o->script.add_to(cmd);
  cmd->add_option("--goal", o->goal, "goal file (default: the straight wire)");
  cmd->add_option("--steps", o->steps,
                  "control steps, at most task.episode_steps (default: task.episode_steps for --sine and --policy, the "
                  "rows of --actions)")
      ->check(CLI::PositiveNumber);
  o->cfg.add_to(cmd);
  cmd->add_option("--out", o->out, "output directory")->required();
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      const Config cfg = o->cfg.resolve();
      const ActionScript script = o->script.parse(cfg);
      std::vector<double> goal;
      if (!o->goal.empty()) goal = load_goal(o->goal, cfg).curvature;
      ensure_output_dir(o->out);
      WireEnv env(cfg, goal);
      env.reset(0);
      const int steps = script.steps(cfg, o->steps);
      const EpisodeSummary sum = record_episode(env, script, steps, o->out);
      std::printf("%d steps, return %.3f, final L %.4f, max plastic rotation %.4f rad%s -> %s/\n", sum.steps,
                  sum.episode_return, sum.final_distance, sum.max_plastic_rotation, sum.blowup ? " (BLOW-UP)" : "",
                  o->out.c_str());
      if (sum.blowup) std::fprintf(stderr, "ductile: the simulation blew up: %s\n", sum.blowup_reason.c_str());
      return sum.blowup ? 1 : 0;
    });
  });
}

// [SECTION] config
void register_config(CLI::App& app) {
  auto o = std::make_shared<ConfigOptions>();
  auto* cmd = app.add_subcommand("config", "print the resolved configuration as TOML");
  o->add_to(cmd);
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      std::fputs(to_toml(o->resolve()).c_str(), stdout);
      return 0;
    });
  });
}

// [SECTION] verify
void register_verify(CLI::App& app) {
  struct Opts {
    ConfigOptions cfg;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd =
      app.add_subcommand("verify", "check the wire as configured against closed forms (beams, sections, buckling)");
  o->cfg.add_to(cmd);
  cmd->add_flag("--json", o->json, "print the checks as JSON");
  cmd->callback([o] {
    cli::exit_code() = guarded([&] {
      const auto checks = run_checks(o->cfg.resolve());
      bool all = true;
      for (const auto& c : checks) all = all && c.pass;
      if (o->json) {
        nlohmann::json j;
        j["checks"] = nlohmann::json::array();
        for (const auto& c : checks)
          j["checks"].push_back({{"name", c.name},
                                 {"model", std::isfinite(c.model) ? nlohmann::json(c.model) : nlohmann::json()},
                                 {"theory", c.theory},
                                 {"relative_error", std::isfinite(c.relative_error) ? nlohmann::json(c.relative_error)
                                                                                    : nlohmann::json()},
                                 {"tolerance", c.tolerance},
                                 {"pass", c.pass},
                                 {"unit", c.unit}});
        std::printf("%s\n", j.dump(2).c_str());
      } else {
        int w = 5;
        for (const auto& c : checks) w = std::max(w, static_cast<int>(c.name.size()));
        std::printf("%-*s %12s %12s %8s %6s\n", w, "check", "model", "theory", "error", "tol");
        for (const auto& c : checks)
          std::printf("%-*s %12.6g %12.6g %7.3f%% %5.1f%%  %s  [%s] %s\n", w, c.name.c_str(), c.model, c.theory,
                      100 * c.relative_error, 100 * c.tolerance, c.pass ? "PASS" : "FAIL", c.unit.c_str(),
                      c.detail.c_str());
      }
      return all ? 0 : 1;
    });
  });
}

}  // namespace

void register_sim_commands(CLI::App& app) {
  register_curvature(app);
  register_goal(app);
  register_goals(app);
  register_baseline(app);
  register_rollout(app);
  register_config(app);
  register_verify(app);
}

}  // namespace ductile
