// ductile — benchmarks: programs that print figures (`ductile bench ...`).
#include <box2d/box2d.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>

#include "app/cli/cli_common.hpp"
#include "core/model/box2d_chain.hpp"
#include "core/task/env.hpp"
#include "core/model/material.hpp"

namespace ductile {
namespace {

using clock_type = std::chrono::steady_clock;
double seconds_since(clock_type::time_point t) { return std::chrono::duration<double>(clock_type::now() - t).count(); }

// [SECTION] bench sim
struct SimFigures {
  std::string scene = "free";
  int segments = 0;
  double control_steps_per_s = 0, solver_share = 0, box2d_share = 0, outside_share = 0;
  double contact_query_share = 0;  ///< Box2D's broad phase for contact (inside the solver's share)
  double touching = 0;             ///< share of control steps with an obstacle inside the barrier's reach
};

// a reproducible workload: a smooth random walk of the action, an episode reset every
// task.episode_steps; runs for at least `min_seconds` and `min_steps` control steps
SimFigures measure_sim(const Config& cfg, double min_seconds, int min_steps, bool profile_contact = false) {
  WireEnv env(cfg, {});
  env.set_profiling(profile_contact);
  env.reset(0);
  uint64_t rng = 12345;
  auto uniform = [&rng] {
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(rng >> 11) / 9007199254740992.0 * 2.0 - 1.0;
  };
  Eigen::VectorXd a = Eigen::VectorXd::Zero(1);
  const auto t0 = clock_type::now();
  const auto timing0 = env.timing();
  int steps = 0, touching = 0;
  while (steps < min_steps || seconds_since(t0) < min_seconds) {
    a[0] = std::clamp(0.9 * a[0] + 0.3 * uniform(), -1.0, 1.0);
    const StepResult r = env.step(a);
    ++steps;
    touching +=
        std::any_of(r.info.contacts.begin(), r.info.contacts.end(), [](const ContactForce& c) { return c.pairs > 0; });
    if (r.truncated || r.terminated) env.reset(steps);
  }
  const double total = seconds_since(t0);
  SimFigures f;
  f.segments = env.model().n;
  f.control_steps_per_s = steps / total;
  f.solver_share = (env.timing().solver_s - timing0.solver_s) / total;
  f.box2d_share = (env.timing().box2d_s - timing0.box2d_s) / total;
  f.outside_share = 1.0 - f.solver_share - f.box2d_share;
  f.contact_query_share = (env.timing().contact_query_s - timing0.contact_query_s) / total;
  f.touching = static_cast<double>(touching) / steps;
  if (!env.model().obstacles.empty()) f.scene = std::to_string(env.model().obstacles.size()) + " obstacles";
  return f;
}

nlohmann::json to_json(const SimFigures& f) {
  return {{"scene", f.scene},
          {"contact_query_share", f.contact_query_share},
          {"touching_share", f.touching},
          {"segments", f.segments},
          {"control_steps_per_s", f.control_steps_per_s},
          {"solver_share", f.solver_share},
          {"box2d_share", f.box2d_share},
          {"outside_share", f.outside_share}};
}

void register_bench_sim(CLI::App* bench) {
  struct Opts {
    cli::ConfigOptions cfg;
    bool json = false;
    double seconds = 2.0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = bench->add_subcommand("sim", "control steps per second of the wire environment");
  o->cfg.add_to(cmd);
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--seconds", o->seconds, "minimum measuring time per configuration")
      ->check(cli::finite_in(0.01, 3600));
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const Config base = o->cfg.resolve();
      const SimFigures def = measure_sim(base, o->seconds, 200);
      // the contact scene: three pins (assets/scenes/three_pins.toml) on the same wire
      Config pinned = base;
      pinned.scene.pins = {0.03, -0.007, 0.0015, 0.3, 0.05, 0.006, 0.0015, 0.3, 0.07, -0.007, 0.0015, 0.3};
      for (size_t k = 0; k < pinned.scene.pins.size(); k += 4) {  // at the same places along the wire
        pinned.scene.pins[k] *= base.wire.length / 0.1;
        pinned.scene.pins[k + 1] *= base.wire.length / 0.1;
      }
      validate(pinned);
      // its speed without the contact queries' clock, then their share with it
      SimFigures pins = measure_sim(pinned, o->seconds, 200);
      const SimFigures timed = measure_sim(pinned, o->seconds, 200, true);
      pins.contact_query_share = timed.contact_query_share;
      const double timed_speed = timed.control_steps_per_s;
      std::vector<SimFigures> scaling;
      for (int segs : {200, 400, 1000}) {
        Config c = base;
        c.wire.segments_per_metre = segs / c.wire.length;
        scaling.push_back(measure_sim(c, o->seconds, 50));
      }
      if (o->json) {
        nlohmann::json j;
        j["default"] = to_json(def);
        j["three_pins"] = to_json(pins);
        j["three_pins"]["timed_control_steps_per_s"] = timed_speed;
        j["scaling"] = nlohmann::json::array();
        for (const auto& f : scaling) j["scaling"].push_back(to_json(f));
        std::printf("%s\n", j.dump(2).c_str());
      } else {
        std::printf("%9s %12s %18s %13s %13s %13s\n", "segments", "scene", "control steps/s", "wire solver", "box2d",
                    "elsewhere");
        std::vector<SimFigures> rows{def};
        rows.insert(rows.end(), scaling.begin(), scaling.end());
        for (const SimFigures& f : rows)
          std::printf("%9d %12s %18.0f %12.1f%% %12.1f%% %12.1f%%\n", f.segments, f.scene.c_str(),
                      f.control_steps_per_s, 100 * f.solver_share, 100 * f.box2d_share, 100 * f.outside_share);
        std::printf("%9d %12s %18.0f %12.1f%% %12.1f%% %12.1f%%\n", pins.segments, "3 pins", pins.control_steps_per_s,
                    100 * pins.solver_share, 100 * pins.box2d_share, 100 * pins.outside_share);
        std::printf(
            "3 pins: %.1f%% of the time in the contact queries (Box2D's broad phase and the pairs it yields, inside "
            "the solver's share); an obstacle "
            "within reach in %.0f%% of the control steps\n",
            100 * pins.contact_query_share, 100 * pins.touching);
        std::printf("(the share timed in a second run, at %.0f control steps/s with the clock)\n", timed_speed);
      }
      return 0;
    });
  });
}

// [SECTION] bench formulations
// The alternatives measured for docs/physics.md: a cantilever under a small tip load, built as a
// Box2D weld-joint chain (angular stiffness E I / l) and as the wire solver's chain, each compared
// with the exact tip deflection of the discrete chain, sum_j P d_j^2 / k_j.
struct Formulation {
  int segments = 0;
  double box2d_ratio = 0, box2d_ms = 0, wire_ratio = 0, wire_ms = 0;
};

Formulation measure_formulation(const Config& base, int n, int velocity_iterations) {
  Config cfg = base;
  cfg.wire.segments_per_metre = n / cfg.wire.length;
  const double L = cfg.wire.length, l = L / n;
  const Section sec = round_section(cfg.wire.radius);
  const double EI = cfg.material.youngs_modulus * sec.second_moment;
  const double my = cfg.material.yield_stress * sec.plastic_modulus;
  const double P = 0.02 * my / L;
  // discrete solution: joint j at distance d_j from the tip, stiffness EI/l (EI/(l/2) at the wall)
  double exact = 0;
  for (int j = 0; j < n; ++j) {
    const double d = L - j * l;
    exact += P * d * d / (j == 0 ? 2 * EI / l : EI / l);
  }
  Formulation f;
  f.segments = n;
  {
    // Box2D: weld joints with run-time angular stiffness, 10 substeps of 2 ms per 0.02 s step
    const float Ls = static_cast<float>(Box2DScale::length);
    b2World world(b2Vec2(0, 0));
    b2BodyDef gd;
    b2Body* ground = world.CreateBody(&gd);
    b2Body* prev = ground;
    const double seg_mass = cfg.material.density * sec.area * l;
    for (int i = 0; i < n; ++i) {
      b2BodyDef bd;
      bd.type = b2_dynamicBody;
      bd.position.Set(static_cast<float>((i + 0.5) * l * Ls), 0);
      b2Body* b = world.CreateBody(&bd);
      b2MassData md;
      md.mass = static_cast<float>(seg_mass * Box2DScale::mass);
      md.center.SetZero();
      md.I = md.mass * static_cast<float>(l * Ls * l * Ls) / 12.0f;
      b->SetMassData(&md);
      b2WeldJointDef wd;
      wd.Initialize(prev, b, b2Vec2(static_cast<float>(i * l * Ls), 0));
      wd.stiffness = static_cast<float>((i == 0 ? 2 * EI / l : EI / l) * Box2DScale::torque);
      wd.damping = wd.stiffness * 0.01f;
      world.CreateJoint(&wd);
      prev = b;
    }
    const auto t0 = clock_type::now();
    const int steps = 100;  // 2 s
    for (int s = 0; s < steps; ++s)
      for (int k = 0; k < 10; ++k) {
        prev->ApplyForce(b2Vec2(0, static_cast<float>(-P * Box2DScale::force)),
                         prev->GetWorldPoint(b2Vec2(static_cast<float>(0.5 * l * Ls), 0)), true);
        world.Step(0.002f, velocity_iterations, 3);
      }
    f.box2d_ms = 1e3 * seconds_since(t0) / steps;
    const b2Vec2 tip = prev->GetWorldPoint(b2Vec2(static_cast<float>(0.5 * l * Ls), 0));
    const double defl = -tip.y / Ls;
    f.box2d_ratio = std::isfinite(defl) ? defl / exact : NAN;
  }
  {
    WireScene sc;
    sc.end_mode = EndMode::Free;
    sc.grip_a_stiffness = INFINITY;
    sc.gravity = false;
    sc.tip_load = {0, -P};
    WireSolver solver(WireModel::build(cfg, sc));
    WireState s = solver.initial_state();
    const auto t0 = clock_type::now();
    const int steps = 100;
    for (int k = 0; k < steps; ++k) solver.step(s, 0.0);
    f.wire_ms = 1e3 * seconds_since(t0) / steps;
    f.wire_ratio = -s.x[2 * n + 1] / exact;
  }
  return f;
}

void register_bench_formulations(CLI::App* bench) {
  struct Opts {
    cli::ConfigOptions cfg;
    bool json = false;
    int iterations = 8;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = bench->add_subcommand("formulations",
                                    "cantilever: Box2D weld-joint chain vs the wire solver, against the discrete beam");
  o->cfg.add_to(cmd);
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--velocity-iterations", o->iterations, "Box2D velocity iterations")->check(CLI::Range(1, 1000));
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const Config base = o->cfg.resolve();
      nlohmann::json j = nlohmann::json::array();
      if (!o->json)
        std::printf("%9s %22s %14s %22s %14s\n", "segments", "box2d defl / exact", "box2d ms/step", "wire defl / exact",
                    "wire ms/step");
      for (int n : {2, 5, 10, 20, 100}) {
        const Formulation f = measure_formulation(base, n, o->iterations);
        if (o->json)
          j.push_back({{"segments", n},
                       {"box2d_ratio", f.box2d_ratio},
                       {"box2d_ms_per_step", f.box2d_ms},
                       {"wire_ratio", f.wire_ratio},
                       {"wire_ms_per_step", f.wire_ms}});
        else
          std::printf("%9d %22.4g %14.3f %22.6f %14.3f\n", n, f.box2d_ratio, f.box2d_ms, f.wire_ratio, f.wire_ms);
      }
      if (o->json) std::printf("%s\n", j.dump(2).c_str());
      return 0;
    });
  });
}

}  // namespace

void register_bench_commands(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "benchmarks (print figures)");
  bench->require_subcommand(1);
  register_bench_sim(bench);
  register_bench_formulations(bench);
}

}  // namespace ductile
