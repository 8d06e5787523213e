#include "agents/trainer.hpp"

#include "agents/her.hpp"
#include "agents/normalizer.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <toml++/toml.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "agents/checkpoint.hpp"
#include "core/util/io.hpp"
#include "core/task/pendulum.hpp"

namespace ductile {

namespace fs = std::filesystem;

// [SECTION] configuration

void bind(Settings& s, TrainConfig& c) {
  s.add("train.steps", c.steps, 1, 2e9, "-", "environment steps to train for");
  s.add("train.eval_interval", c.eval_interval, 1, 2e9, "-", "environment steps between evaluations");
  s.add("train.eval_episodes", c.eval_episodes, 0, 10000, "-", "evaluation episodes (0: 1 if deterministic, else 10)");
  s.add("train.checkpoint_interval", c.checkpoint_interval, 1, 2e9, "-", "steps between resumable checkpoints");
  s.add("train.replay_capacity", c.replay_capacity, 1, 1e8, "-", "transitions kept in the replay buffer");
  s.add("train.her_k", c.her_k, 0, 16, "-",
        "hindsight relabelling: goals achieved later in the episode stored per transition (0: off)");
  s.add("train.normalize_obs", c.normalize_obs, 0, 1, "-",
        "normalise observations by their running mean and variance (in the checkpoint, frozen at evaluation)");
  s.add("train.demo_episodes", c.demo_episodes, 0, 100000, "-",
        "demonstrations: training episodes played by the goal's recipe, half of every minibatch (0: none)");
}

RunSettings::RunSettings(RunSpec& r)
    : spec_(r), algo_(r.algo), env_(r.env), seed_(std::to_string(r.seed)), goal_(r.goal_path) {
  table_.add("run.algo", algo_, algorithm_names(), "learning algorithm");
  table_.add("run.env", env_, {"wire", "pendulum"}, "environment");
  table_.add("run.seed", seed_, {}, "random seed, an integer in [0, 2^64 - 1]");
  table_.add("run.goal", goal_, {},
             "goal of the wire: a goal file, or sine:A,P,C (empty: the sine goal; a run's config.toml "
             "records where its [goal] came from)");
  bind(table_, r);
}

void RunSettings::commit(const std::string& source) {
  uint64_t seed = 0;
  const auto res = std::from_chars(seed_.data(), seed_.data() + seed_.size(), seed);
  if (seed_.empty() || seed_[0] == '-' || seed_[0] == '+' || res.ec != std::errc() ||
      res.ptr != seed_.data() + seed_.size())
    throw ConfigError(source + ": run.seed: '" + printable(seed_, 40) + "' is not an integer in [0, 2^64 - 1]");
  spec_.algo = algo_;
  spec_.env = env_;
  spec_.seed = seed;
  spec_.goal_path = goal_;
}

void bind(Settings& s, RunSpec& r) {
  bind(s, r.wire);
  bind(s, r.train);
  bind(s, r.agents);
}

std::string run_toml(const RunSpec& r) {
  RunSpec copy = r;
  RunSettings rs(copy);
  std::string out = rs.table().to_toml();
  // the goal itself, so that a run can be evaluated without its goal file
  out += "\n# goal curvature used by the run\n[goal]\ncurvature = [";
  for (size_t i = 0; i < r.goal.size(); ++i) out += (i ? ", " : "") + format_number(r.goal[i]);
  out += "]\n";
  return out;
}

RunSpec read_run_toml(const std::string& path) { return parse_run_toml(read_text_file(path), path); }

namespace {
// a refusal of what the file `path` holds names the file (once)
[[noreturn]] void rethrow_naming(const ConfigError& e, const std::string& path) {
  const std::string what = e.what();
  if (what.rfind(path, 0) == 0) throw e;
  throw ConfigError(path + ": " + what);
}
}  // namespace

void apply_run_toml(RunSpec& r, const std::string& text, const std::string& path) {
  // split off the [goal] table (an array, which Settings does not hold)
  const auto g = text.rfind("[goal]", 0) == 0 ? 0 : text.find("\n[goal]");
  RunSettings rs(r);
  try {
    rs.table().apply_toml(text.substr(0, g), path);
    rs.commit(path);
  } catch (const ConfigError& e) {
    rethrow_naming(e, path);
  }
  if (g != std::string::npos) {
    // the [goal] table: one array of finite numbers, exactly as run_toml() writes it
    toml::table t;
    try {
      t = toml::parse(text.substr(g), path);
    } catch (const toml::parse_error& e) {
      throw ConfigError(path + ": [goal]: " + std::string(e.description()));
    }
    const toml::array* a = t["goal"]["curvature"].as_array();
    if (!a || t.size() != 1 || t["goal"].as_table()->size() != 1)
      throw ConfigError(path + ": [goal] must hold exactly curvature = [numbers]");
    r.goal.clear();
    for (const toml::node& v : *a) {
      const auto d = v.value<double>();
      if (!d || !(v.is_floating_point() || v.is_integer()) || !std::isfinite(*d))
        throw ConfigError(path + ": [goal] curvature holds a value that is not a finite number");
      r.goal.push_back(*d);
    }
  }
}

RunSpec parse_run_toml(const std::string& text, const std::string& path) {
  RunSpec r;
  apply_run_toml(r, text, path);
  try {
    validate(r.wire);
  } catch (const ConfigError& e) {
    rethrow_naming(e, path);
  }
  return r;
}

bool is_wire_key(const std::string& key) {
  Config probe;
  Settings wire;
  bind(wire, probe);
  for (const auto& f : wire.fields())
    if (f.key == key) return true;
  return false;
}

void apply_configuration(RunSpec& spec, const std::vector<std::string>& files,
                         const std::vector<std::pair<std::string, std::string>>& documents,
                         const std::vector<std::string>& overrides, ConfigKeys keys) {
  const RunSpec before = spec;
  for (const auto& file : files) {
    std::string text;
    try {
      text = read_text_file(file);
    } catch (const InputError& e) {
      throw ConfigError(std::string("configuration file ") + e.what());
    }
    apply_run_toml(spec, text, printable(file, 200));
  }
  for (const auto& [name, text] : documents) apply_run_toml(spec, text, name);
  RunSettings all(spec);
  for (const auto& o : overrides) {
    all.table().apply_override(o);  // a malformed assignment or an unknown key is refused as such
    const std::string key = o.substr(0, o.find('='));
    const bool is_wire = is_wire_key(key);
    const bool is_run = key.rfind("run.", 0) == 0;
    if ((keys == ConfigKeys::wire && !is_wire) || (keys == ConfigKeys::all_but_run && is_run))
      throw ConfigError(key + ": this command does not use the [" + key.substr(0, key.find('.')) + "] section" +
                        (keys == ConfigKeys::wire ? " (the training commands do)"
                                                  : " (the run's [run] keys come from its checkpoint or config.toml)"));
  }
  all.commit("--set");
  if (keys != ConfigKeys::all) {  // the run's identity stays what it was
    spec.algo = before.algo;
    spec.env = before.env;
    spec.seed = before.seed;
    spec.goal = before.goal;
    spec.goal_path = before.goal_path;
  }
  validate(spec.wire);
}

Config resolve_wire_config(const std::vector<std::string>& files, const std::vector<std::string>& overrides,
                           const std::vector<std::pair<std::string, std::string>>& documents) {
  RunSpec spec;
  apply_configuration(spec, files, documents, overrides, ConfigKeys::wire);
  return spec.wire;
}

std::unique_ptr<Env> make_env(const RunSpec& r) {
  if (r.env == "pendulum") return std::make_unique<PendulumEnv>();
  if (r.env == "wire") return std::make_unique<WireEnv>(r.wire, r.goal);
  throw ConfigError("unknown environment '" + r.env + "' (wire or pendulum)");
}

// [SECTION] evaluation

EvalResult evaluate(Agent& agent, Env& env, int episodes, uint64_t seed_base, const EvalObserver& observer,
                    const std::vector<Goal>* goals) {
  EvalResult res;
  const bool wire = env.name() == "wire";
  const double threshold = wire ? static_cast<WireEnv&>(env).config().task.threshold : 0.0;
  const bool given = wire && goals && !goals->empty();
  for (int e = 0; e < episodes; ++e) {
    Eigen::VectorXd obs;
    if (given) {
      const Goal& g = (*goals)[e % goals->size()];
      auto& w = static_cast<WireEnv&>(env);
      obs = g.on_instance ? w.reset_instance(g.instance, g.curvature) : w.reset(seed_base + e, g.curvature);
    } else {
      obs = env.reset(seed_base + e);
    }
    double ret = 0, last_L = NAN;
    int since = -1, k = 0;
    bool blew_up = false;
    for (bool done = false; !done; ++k) {
      const Eigen::VectorXf a = agent.act_deterministic(obs.cast<float>());
      const StepResult r = env.step(a.cast<double>());
      ret += r.reward;
      obs = r.observation;
      done = r.terminated || r.truncated;
      if (observer) observer(env, e, k, a[0]);
      if (wire) {
        last_L = r.info.distance;
        blew_up = blew_up || r.info.blowup;
        // a blow-up is never a success
        if (last_L < threshold && !r.info.blowup) {
          if (since < 0) since = k;
        } else {
          since = -1;
        }
      }
    }
    res.returns.push_back(ret);
    if (wire) {
      res.final_distances.push_back(last_L);
      res.success_steps.push_back(since);
      res.blowups.push_back(blew_up);
    }
  }
  double sum = 0, sq = 0;
  for (double v : res.returns) sum += v;
  res.mean = sum / res.returns.size();
  for (double v : res.returns) sq += (v - res.mean) * (v - res.mean);
  res.stdev = std::sqrt(sq / res.returns.size());
  if (wire && episodes > 0) {
    res.final_distance = res.final_distances[0];
    res.success_step = res.success_steps[0];
    res.success = res.success_step >= 0;
    int n = 0;
    double L = 0;
    for (int e = 0; e < episodes; ++e) {
      n += res.success_steps[e] >= 0;
      L += res.final_distances[e];
    }
    res.success_rate = static_cast<double>(n) / episodes;
    res.final_distance_mean = L / episodes;
  }
  return res;
}

// [SECTION] checkpoints

namespace {

std::map<std::string, std::string> policy_metadata(const RunSpec& spec, const Agent& agent, int64_t step) {
  return {{"algo", spec.algo},
          {"env", spec.env},
          {"obs_dim", std::to_string(agent.obs_dim())},
          {"act_dim", std::to_string(agent.act_dim())},
          {"step", std::to_string(step)},
          {"config", run_toml(spec)}};
}

bool all_finite(const std::vector<nn::ParamRef>& ts) {
  for (const auto& t : ts)
    if (!Eigen::Map<const Eigen::VectorXf>(t.value, t.size).allFinite()) return false;
  return true;
}

// training state that is not the agent's
// interval means of the update statistics (only the values an update computed)
struct StatMeans {
  static constexpr int kFields = 7;
  double sum[kFields] = {};
  double count[kFields] = {};
  static std::array<float, kFields> values(const UpdateStats& u) {
    return {u.critic_loss, u.actor_loss, u.q_mean, u.critic_grad_norm, u.actor_grad_norm, u.alpha, u.entropy};
  }
  void add(const UpdateStats& u) {
    const auto v = values(u);
    for (int i = 0; i < kFields; ++i)
      if (!std::isnan(v[i])) sum[i] += v[i], count[i] += 1;
  }
  // the means as CSV cells (empty where nothing was computed)
  std::string cells() const {
    std::string out;
    for (int i = 0; i < kFields; ++i) {
      char buf[32] = "";
      if (count[i] > 0) std::snprintf(buf, sizeof buf, "%.6g", sum[i] / count[i]);
      out += std::string(buf) + ",";
    }
    return out;
  }
  void clear() { *this = StatMeans{}; }
};

struct LoopState {
  int64_t step = 0, episode = 0, updates = 0;
  double best = -INFINITY;
  std::vector<double> recent_returns;  ///< training episode returns since the last evaluation
  StatMeans stats;                     ///< update statistics since the last evaluation
};

// a CSV cell: empty for a value that was not computed (no training episode ended, not the wire)
std::string cell(double v) {
  if (std::isnan(v)) return "";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string join(const std::vector<double>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + format_number(v[i]);
  return s;
}

void save_latest(const std::string& path, const RunSpec& spec, Agent& agent, ReplayBuffer& rb, const Rng& rng,
                 const LoopState& ls, const Env& env, const Eigen::VectorXd& obs, double ep_return,
                 const HerEpisode* her, int her_width) {
  auto md = policy_metadata(spec, agent, ls.step);
  md["episode"] = std::to_string(ls.episode);
  md["updates"] = std::to_string(ls.updates);
  md["best"] = format_number(ls.best);
  md["recent_returns"] = join(ls.recent_returns);
  md["stat_sums"] = join(std::vector<double>(ls.stats.sum, ls.stats.sum + StatMeans::kFields));
  md["stat_counts"] = join(std::vector<double>(ls.stats.count, ls.stats.count + StatMeans::kFields));
  md["replay_size"] = std::to_string(rb.size());
  md["replay_position"] = std::to_string(rb.position());
  const std::array<uint8_t, Rng::kBytes> st = rng.to_bytes();
  md["episode_return"] = format_number(ep_return);
  const std::vector<double> es = env.save_state();
  const int64_t n = rb.size();
  const int64_t od = rb.obs().rows(), ad = rb.act().rows();
  std::vector<RawTensor> raw = {
      {"rng", "U8", {static_cast<int64_t>(sizeof st)}, &st, sizeof st},
      {"env.state", "F64", {static_cast<int64_t>(es.size())}, es.data(), es.size() * 8},
      {"env.observation", "F64", {obs.size()}, obs.data(), static_cast<size_t>(obs.size()) * 8},
      {"replay.obs", "F32", {n, od}, rb.obs().data(), static_cast<size_t>(n * od) * 4},
      {"replay.act", "F32", {n, ad}, rb.act().data(), static_cast<size_t>(n * ad) * 4},
      {"replay.next_obs", "F32", {n, od}, rb.next_obs().data(), static_cast<size_t>(n * od) * 4},
      {"replay.reward", "F32", {n}, rb.rewards().data(), static_cast<size_t>(n) * 4},
      {"replay.terminated", "U8", {n}, rb.terminated().data(), static_cast<size_t>(n)},
      {"replay.truncated", "U8", {n}, rb.truncated().data(), static_cast<size_t>(n)}};
  // the episode under way, which hindsight relabelling stores again when it ends
  std::vector<double> episode;
  if (her) {
    episode = her->flatten();
    raw.push_back({"her.episode", "F64", {static_cast<int64_t>(her->size()), her_width}, episode.data(),
                   episode.size() * 8});
  }
  save_checkpoint(path, md, agent.tensors(), raw);
}

// the checkpoint's algorithm, environment and sizes are the run's
void check_identity(const CheckpointData& ck, const std::string& path, const RunSpec& spec, int obs, int act) {
  for (const auto& [key, want] : {std::pair<std::string, std::string>{"algo", spec.algo}, {"env", spec.env}}) {
    const auto it = ck.metadata.find(key);
    if (it == ck.metadata.end()) throw InputError(path + ": checkpoint metadata lacks '" + key + "'");
    if (it->second != want)
      throw InputError(path + ": checkpoint metadata '" + key + "' = \"" + printable(it->second, 40) +
                       "\" but its configuration says \"" + want + "\"");
  }
  for (const auto& [key, want] : {std::pair<std::string, int>{"obs_dim", obs}, {"act_dim", act}})
    if (metadata_int(ck, path, key, 1, 1 << 20) != want)
      throw InputError(path + ": checkpoint metadata '" + key + "' = " + ck.metadata.at(key) + " but the " + spec.env +
                       " environment has " + std::to_string(want));
}

void load_latest(const std::string& path, const RunSpec& spec, Agent& agent, ReplayBuffer& rb, Rng& rng, LoopState& ls,
                 Env& env, Eigen::VectorXd& obs, double& ep_return, HerEpisode* her, int goal_size) {
  const CheckpointData ck = load_checkpoint(path);
  check_identity(ck, path, spec, agent.obs_dim(), agent.act_dim());
  // its embedded configuration is checked as `eval --policy` checks a policy's (the run goes on
  // under RUN_DIR/config.toml, but a checkpoint that eval refuses is not resumed from either)
  const auto cfg = ck.metadata.find("config");
  if (cfg == ck.metadata.end()) throw InputError(path + ": checkpoint metadata lacks 'config'");
  RunSpec started;
  try {
    started = parse_run_toml(cfg->second, path + " (metadata config)");
  } catch (const ConfigError& e) {
    throw InputError(e.what());
  }
  // what a run learns with stays as it started: its replay and networks depend on these
  const auto layer_norm = [](const RunSpec& r) {
    return r.algo == "ddpg" ? r.agents.ddpg.critic_layer_norm
           : r.algo == "td3" ? r.agents.td3.critic_layer_norm
                             : r.agents.sac.critic_layer_norm;
  };
  const std::string layer_norm_key = spec.algo + ".critic_layer_norm";
  const std::pair<const char*, std::pair<int, int>> kept[] = {
      {"train.her_k", {started.train.her_k, spec.train.her_k}},
      {"train.normalize_obs", {started.train.normalize_obs, spec.train.normalize_obs}},
      {"train.demo_episodes", {started.train.demo_episodes, spec.train.demo_episodes}},
      {layer_norm_key.c_str(), {layer_norm(started), layer_norm(spec)}}};
  for (const auto& [key, v] : kept)
    if (v.first != v.second)
      throw ConfigError(std::string(key) + ": the run started with " + std::to_string(v.first) + ", not " +
                        std::to_string(v.second) + "; a resumed run keeps its learning options");
  restore_tensors(ck, agent.tensors(), path);
  constexpr int64_t kMaxCount = int64_t(1) << 53;  // counts beyond any run, still exact in a double
  ls.step = metadata_int(ck, path, "step", 0, kMaxCount);
  ls.episode = metadata_int(ck, path, "episode", 0, kMaxCount);
  ls.updates = metadata_int(ck, path, "updates", 0, kMaxCount);
  ls.best = metadata_real(ck, path, "best", true);
  ls.recent_returns = metadata_reals(ck, path, "recent_returns");
  for (auto [key, dst] : {std::pair{"stat_sums", ls.stats.sum}, std::pair{"stat_counts", ls.stats.count}}) {
    const std::vector<double> v = metadata_reals(ck, path, key, StatMeans::kFields);
    std::copy(v.begin(), v.end(), dst);
  }
  // the buffer's counters index the arrays below: both within the capacity, and the position at
  // the size until the buffer is full (it wraps only then)
  const int64_t n = metadata_int(ck, path, "replay_size", 0, rb.capacity());
  const int64_t pos = metadata_int(ck, path, "replay_position", 0, std::max<int64_t>(0, rb.capacity() - 1));
  if (n < rb.capacity() && pos != n)
    throw InputError(path + ": checkpoint metadata 'replay_position' = " + std::to_string(pos) +
                     " does not match 'replay_size' = " + std::to_string(n) + " of a buffer that is not full");
  auto raw = [&](const char* name, void* dst, size_t bytes) {
    const auto it = ck.tensors.find(name);
    if (it == ck.tensors.end() || it->second.bytes.size() != bytes) throw InputError(path + ": bad tensor " + name);
    std::memcpy(dst, it->second.bytes.data(), bytes);
  };
  std::array<uint8_t, Rng::kBytes> st{};
  raw("rng", st.data(), st.size());
  rng.from_bytes(st.data());
  const int64_t od = rb.obs().rows(), ad = rb.act().rows();
  raw("replay.obs", rb.obs().data(), static_cast<size_t>(n * od) * 4);
  raw("replay.act", rb.act().data(), static_cast<size_t>(n * ad) * 4);
  raw("replay.next_obs", rb.next_obs().data(), static_cast<size_t>(n * od) * 4);
  raw("replay.reward", rb.rewards().data(), static_cast<size_t>(n) * 4);
  raw("replay.terminated", rb.terminated().data(), static_cast<size_t>(n));
  raw("replay.truncated", rb.truncated().data(), static_cast<size_t>(n));
  rb.set_counters(n, pos);
  ep_return = metadata_real(ck, path, "episode_return");
  const auto es = ck.tensors.find("env.state");
  const auto eo = ck.tensors.find("env.observation");
  if (es == ck.tensors.end() || eo == ck.tensors.end() ||
      eo->second.bytes.size() != static_cast<size_t>(obs.size()) * 8)
    throw InputError(path + ": checkpoint lacks the environment state");
  std::vector<double> state(es->second.bytes.size() / 8);
  std::memcpy(state.data(), es->second.bytes.data(), es->second.bytes.size());
  try {
    env.load_state(state);
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": " + e.what());
  }
  std::memcpy(obs.data(), eo->second.bytes.data(), eo->second.bytes.size());
  if (her) {
    const auto he = ck.tensors.find("her.episode");
    if (he == ck.tensors.end() || he->second.dtype != "F64")
      throw InputError(path + ": checkpoint lacks the episode that train.her_k relabels (tensor her.episode)");
    std::vector<double> rows(he->second.bytes.size() / 8);
    std::memcpy(rows.data(), he->second.bytes.data(), rows.size() * 8);
    try {
      her->restore(rows, agent.obs_dim(), agent.act_dim(), goal_size);
    } catch (const std::invalid_argument& e) {
      throw InputError(path + ": " + e.what());
    }
  }
}

const char* kProgressHeader =
    "env_steps,wall_time_s,eval_return_mean,eval_return_std,train_episode_return,final_L,success,success_step,"
    "success_rate,final_L_mean,critic_loss,actor_loss,q_mean,critic_grad_norm,actor_grad_norm,alpha,entropy,"
    "updates_per_s\n";

// keeps the scheduled rows of progress.csv up to `step` (for resume), and the extra last row of a
// run that had already ended there (steps not a multiple of the interval); `last_wall` gets the
// wall_time_s of the last row kept (0 without one), which a resumed run's clock goes on from
std::string progress_up_to(const std::string& path, int64_t step, int64_t interval, int64_t total,
                           double& last_wall) {
  last_wall = 0;
  std::string out = kProgressHeader;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return out;
  const CsvTable t = read_csv_table(path);
  // the rows are copied as text under the standard header: they must have been written under it
  std::string header;
  for (size_t i = 0; i < t.columns.size(); ++i) header += (i ? "," : "") + t.columns[i];
  if (header + "\n" != kProgressHeader)
    throw InputError(printable(path, 200) + ": its header is not the one train writes (" + printable(header, 80) +
                     "); not resumed");
  const size_t steps = t.column("env_steps", printable(path, 200));
  const size_t wall = t.column("wall_time_s", printable(path, 200));
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const double s = t.rows[i][steps];
    if (!(s >= 0 && s == std::floor(s)))
      throw InputError(printable(path, 200) + ": env_steps " + num(s) + " in data row " + std::to_string(i + 1) +
                       " is not a step count");
    const bool last = step == total && s == static_cast<double>(step);
    if (s <= static_cast<double>(step) && (static_cast<int64_t>(s) % interval == 0 || last)) {
      out += t.lines[i] + "\n";
      const double w = t.rows[i][wall];
      last_wall = std::isfinite(w) && w >= 0 ? w : last_wall;
    }
  }
  return out;
}

}  // namespace

// [SECTION] training

// Demonstrations: each episode's goal played by its own recipe (the actions of the sine that made
// it, then 0) on a training episode (demo_seed), stored with hindsight relabelling as the online
// transitions are. Made the same way on a fresh start and on resume (nothing of it is saved).
void make_demonstrations(const RunSpec& spec, ReplayBuffer& demos) {
  if (spec.seed >= kMaxDemoRunSeed)
    throw ConfigError("train.demo_episodes: demonstrations need run.seed below " + std::to_string(kMaxDemoRunSeed) +
                      " (their seeds are a range of the run's own, see demo_seed)");
  std::unique_ptr<Env> env = make_env(spec);
  WireEnv* wire = dynamic_cast<WireEnv*>(env.get());
  if (!wire || !wire->goal_conditioned() || wire->action_size() != 1)
    throw ConfigError("train.demo_episodes: demonstrations need the goal-conditioned wire with task.action = "
                      "\"linear\" (the goal's recipe commands the grip's speed)");
  Rng relabel(spec.seed ^ 0xde705ULL);
  for (int i = 0; i < spec.train.demo_episodes; ++i) {
    Eigen::VectorXd obs = env->reset(demo_seed(spec.seed, i));
    const std::vector<double> recipe = wire->episode().goal.actions;
    HerEpisode episode;
    for (int t = 0;; ++t) {
      Eigen::VectorXd a(1);
      a[0] = t < static_cast<int>(recipe.size()) ? std::clamp(recipe[t], -1.0, 1.0) : 0.0;
      const StepResult r = env->step(a);
      demos.add(obs.cast<float>(), a.cast<float>(), static_cast<float>(r.reward), r.observation.cast<float>(),
                r.terminated, r.truncated);
      episode.add({obs.cast<float>(), a.cast<float>(), r.observation.cast<float>(),
                   r.info.blowup ? wire->achieved() : r.info.achieved, r.info.motion, r.info.blowup, r.terminated,
                   r.truncated});
      obs = r.observation;
      if (r.terminated || r.truncated) break;
    }
    for (const HerTransition& h : episode.relabel(spec.train.her_k, wire->goal_offset(), wire->config().task, relabel))
      demos.add(h.obs, h.act, h.reward, h.next_obs, h.terminated, h.truncated);
  }
}

std::unique_ptr<Agent> make_run_agent(const RunSpec& spec, int obs_dim, int act_dim, uint64_t seed) {
  std::unique_ptr<Agent> agent = make_agent(spec.algo, spec.agents, obs_dim, act_dim, seed);
  if (spec.train.normalize_obs) agent = std::make_unique<NormalizedAgent>(std::move(agent));
  return agent;
}

int train(RunSpec spec, const TrainOptions& opt) {
  using clock = std::chrono::steady_clock;
  const auto t_start = clock::now();
  ensure_output_dir(opt.out_dir);
  const std::string dir = opt.out_dir;
  const DirLock lock(dir, "ductile train");
  if (!opt.resume) {
    const char* run_files[] = {"progress.csv", "latest.safetensors", "best.safetensors", "final.safetensors",
                               "config.toml"};
    for (const char* f : run_files)
      if (fs::exists(dir + "/" + f) && !opt.force)
        throw InputError(printable(dir, 200) + ": holds a run already (" + f + "); continue it with --resume " +
                         printable(dir, 200) + ", or start over with --force");
    if (opt.force) {
      for (const char* f : run_files) fs::remove(dir + "/" + f);
      fs::remove_all(dir + "/frames");
    }
  }
  std::unique_ptr<Env> env = make_env(spec), eval_env = make_env(spec);
  std::unique_ptr<Agent> agent = make_run_agent(spec, env->observation_size(), env->action_size(), spec.seed);
  ReplayBuffer rb(env->observation_size(), env->action_size(), spec.train.replay_capacity);
  // hindsight relabelling: the goal-conditioned wire's goal is the observation's last part
  const WireEnv* wire = dynamic_cast<const WireEnv*>(env.get());
  const bool her_on = spec.train.her_k > 0;
  if (spec.train.normalize_obs && spec.train.steps > ObsNormalizer::kMaxCount)
    throw ConfigError("train.normalize_obs: at most " + std::to_string(ObsNormalizer::kMaxCount) +
                      " steps (train.steps), which its float32 statistics count exactly");
  if (her_on && !(wire && wire->goal_conditioned()))
    throw ConfigError("train.her_k: hindsight relabelling needs the goal-conditioned wire (task.mode = "
                      "\"goal_conditioned\")");
  const int goal_size = her_on ? static_cast<int>(wire->goal().size()) : 0;
  const int her_width = HerEpisode::width(env->observation_size(), env->action_size(), goal_size);
  HerEpisode her;
  std::unique_ptr<ReplayBuffer> demos;
  if (spec.train.demo_episodes > 0) {
    const int64_t per = static_cast<int64_t>(spec.wire.task.episode_steps) * (1 + spec.train.her_k);
    demos = std::make_unique<ReplayBuffer>(env->observation_size(), env->action_size(),
                                           static_cast<int64_t>(spec.train.demo_episodes) * per);
    make_demonstrations(spec, *demos);
  }
  Rng rng(spec.seed ^ 0x5eedULL);
  LoopState ls;
  std::string progress = kProgressHeader;
  const uint64_t episode_seed = spec.seed * 1000003ULL;
  Eigen::VectorXd obs = env->reset(episode_seed);
  double ep_return = 0;
  double wall_before = 0;  // s, of the rows a resumed run keeps
  if (opt.resume) {
    if (!fs::exists(dir + "/latest.safetensors")) throw InputError(dir + ": no latest.safetensors to resume from");
    load_latest(dir + "/latest.safetensors", spec, *agent, rb, rng, ls, *env, obs, ep_return, her_on ? &her : nullptr,
                goal_size);
    progress = progress_up_to(dir + "/progress.csv", ls.step, spec.train.eval_interval, spec.train.steps, wall_before);
  }
  write_file_atomic(dir + "/config.toml", run_toml(spec));
  write_file_atomic(dir + "/progress.csv", progress);
  const int eval_episodes = spec.train.eval_episodes > 0 ? spec.train.eval_episodes : (env->deterministic() ? 1 : 10);
  UpdateStats last;
  Batch batch;
  int64_t updates_since = 0;
  auto t_eval = clock::now();
  const int64_t total = spec.train.steps;
  int status = 0;

  while (ls.step < total) {
    // act and store
    const bool pretrain = ls.step < agent->min_steps_learn();
    agent->observe(obs.cast<float>());  // observation normalisation's statistics (if on)
    const Eigen::VectorXf a = agent->act_explore(obs.cast<float>(), pretrain, rng);
    const StepResult r = env->step(a.cast<double>());
    rb.add(obs.cast<float>(), a, static_cast<float>(r.reward), r.observation.cast<float>(), r.terminated, r.truncated);
    if (her_on) {
      HerStep h{obs.cast<float>(), a, r.observation.cast<float>(), r.info.blowup ? wire->achieved() : r.info.achieved,
                r.info.motion, r.info.blowup, r.terminated, r.truncated};
      her.add(std::move(h));
      if (r.terminated || r.truncated) {
        for (const HerTransition& t : her.relabel(spec.train.her_k, wire->goal_offset(), wire->config().task, rng))
          rb.add(t.obs, t.act, t.reward, t.next_obs, t.terminated, t.truncated);
        her.clear();
      }
    }
    ep_return += r.reward;
    ++ls.step;
    if (r.terminated || r.truncated) {
      ls.recent_returns.push_back(ep_return);
      ep_return = 0;
      ++ls.episode;
      obs = env->reset(episode_seed + static_cast<uint64_t>(ls.episode));
    } else {
      obs = r.observation;
    }
    // learn: truncation bootstraps, only termination stops it (the buffer's terminated flag)
    if (ls.step >= agent->min_steps_learn()) {
      for (int u = 0; u < agent->updates_per_step(); ++u) {
        if (demos)
          sample_mixed(rb, *demos, agent->batch_size(), rng, batch);
        else
          rb.sample(agent->batch_size(), rng, batch);
        last = agent->update(batch, rng);
        ls.stats.add(last);
        ++ls.updates;
        ++updates_since;
      }
      bool finite = true;
      for (float v : StatMeans::values(last)) finite = finite && !std::isinf(v);
      if (!finite || !std::isfinite(last.critic_loss)) {
        std::fprintf(stderr,
                     "ductile: training stopped at step %lld: non-finite loss; the last good checkpoint is kept\n",
                     static_cast<long long>(ls.step));
        status = 1;
        break;
      }
    }
    // evaluate
    if (ls.step % spec.train.eval_interval == 0 || ls.step == total) {
      if (!all_finite(agent->tensors())) {
        std::fprintf(stderr,
                     "ductile: training stopped at step %lld: non-finite parameter; the last good checkpoint is kept\n",
                     static_cast<long long>(ls.step));
        status = 1;
        break;
      }
      const EvalResult ev = evaluate(*agent, *eval_env, eval_episodes, kEvalSeedBase, opt.on_eval_step);
      const double wall = wall_before + std::chrono::duration<double>(clock::now() - t_start).count();
      const double ups = updates_since / std::max(1e-9, std::chrono::duration<double>(clock::now() - t_eval).count());
      double train_ret = NAN;
      if (!ls.recent_returns.empty()) {
        train_ret = 0;
        for (double v : ls.recent_returns) train_ret += v;
        train_ret /= ls.recent_returns.size();
      }
      char row[512], tail[64];
      std::snprintf(row, sizeof row, "%lld,%.3f,%.6g,%.6g,%s,%s,%d,%d,%s,%s,", static_cast<long long>(ls.step), wall,
                    ev.mean, ev.stdev, cell(train_ret).c_str(), cell(ev.final_distance).c_str(), ev.success ? 1 : 0,
                    ev.success_step, cell(ev.success_rate).c_str(), cell(ev.final_distance_mean).c_str());
      std::snprintf(tail, sizeof tail, "%.1f\n", ups);
      progress += row + ls.stats.cells() + tail;
      write_file_atomic(dir + "/progress.csv", progress);
      // an extra evaluation at the end of a run that is not on the schedule leaves the training
      // statistics alone, so that a resumed run continues exactly like an uninterrupted one
      if (ls.step % spec.train.eval_interval == 0) {
        ls.recent_returns.clear();
        ls.stats.clear();
      }
      updates_since = 0;
      t_eval = clock::now();
      if (ev.mean > ls.best) {
        ls.best = ev.mean;
        save_checkpoint(dir + "/best.safetensors", policy_metadata(spec, *agent, ls.step), agent->tensors());
      }
      if (opt.progress_bar) {
        const double frac = static_cast<double>(ls.step) / total;
        const double eta = wall / frac * (1 - frac);
        std::fprintf(stderr, "\r[%-30s] %5.1f%%  step %lld  eval %.1f  best %.1f  ETA %.0f s   ",
                     std::string(static_cast<size_t>(30 * frac), '#').c_str(), 100 * frac,
                     static_cast<long long>(ls.step), ev.mean, ls.best, eta);
      } else if (!opt.quiet) {
        std::fprintf(stderr, "step %lld  eval return %.2f +/- %.2f  best %.2f  %.0f updates/s  %.0f s\n",
                     static_cast<long long>(ls.step), ev.mean, ev.stdev, ls.best, ups, wall);
      }
    }
    // a stop asked for by a signal: at this step boundary everything the next step needs goes into
    // latest, so --resume goes on exactly
    const bool stopping = opt.stop && *opt.stop && ls.step < total;
    if (stopping || ls.step % spec.train.checkpoint_interval == 0)
      save_latest(dir + "/latest.safetensors", spec, *agent, rb, rng, ls, *env, obs, ep_return, her_on ? &her : nullptr,
                  her_width);
    if (stopping) {
      if (opt.progress_bar) std::fprintf(stderr, "\n");
      std::fprintf(stderr, "ductile: train stopped by signal %d (%s) at step %lld of %lld; latest.safetensors "
                   "saved: continue with --resume %s\n", static_cast<int>(*opt.stop), strsignal(*opt.stop),
                   static_cast<long long>(ls.step), static_cast<long long>(total), printable(dir, 200).c_str());
      return kTrainStopped;
    }
  }
  if (opt.progress_bar) std::fprintf(stderr, "\n");
  if (status == 0) {
    save_latest(dir + "/latest.safetensors", spec, *agent, rb, rng, ls, *env, obs, ep_return, her_on ? &her : nullptr,
                her_width);
    save_checkpoint(dir + "/final.safetensors", policy_metadata(spec, *agent, ls.step), agent->tensors());
  }
  return status;
}

std::unique_ptr<Agent> load_policy(const std::string& path, RunSpec* spec_out, int expect_obs, int expect_act) {
  const CheckpointData ck = load_checkpoint(path);
  auto get = [&](const char* k) {
    const auto it = ck.metadata.find(k);
    if (it == ck.metadata.end()) throw InputError(path + ": checkpoint metadata lacks '" + k + "'");
    return it->second;
  };
  const int obs = static_cast<int>(metadata_int(ck, path, "obs_dim", 1, 1 << 20));
  const int act = static_cast<int>(metadata_int(ck, path, "act_dim", 1, 1 << 10));
  if (expect_obs >= 0 && obs != expect_obs)
    throw InputError(path + ": checkpoint observation size " + std::to_string(obs) +
                     " does not match the environment's " + std::to_string(expect_obs));
  if (expect_act >= 0 && act != expect_act)
    throw InputError(path + ": checkpoint action size " + std::to_string(act) + " does not match the environment's " +
                     std::to_string(expect_act));
  // the run's configuration rebuilds the same networks
  const RunSpec spec = parse_run_toml(get("config"), path + " (metadata config)");
  check_identity(ck, path, spec, obs, act);
  std::unique_ptr<Agent> agent = make_run_agent(spec, obs, act, 0);
  restore_tensors(ck, agent->tensors(), path);
  if (spec_out) *spec_out = spec;
  return agent;
}

}  // namespace ductile
