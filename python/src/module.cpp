// ductile — the compiled half of the Python package (`ductile._ductile`): the wire environment and
// its vector, checkpoints and goal files. The Gymnasium-facing classes are in python/ductile/.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <cstring>
#include <optional>

#include "agents/checkpoint.hpp"
#include "agents/trainer.hpp"
#include "core/task/goal.hpp"
#include "core/util/io.hpp"
#include "core/util/stats.hpp"
#include "core/model/wire.hpp"
#include "python/src/gym_env.hpp"

namespace py = pybind11;
using namespace ductile;

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// Refuses a second Python thread into an environment while the first has released the GIL.
class Busy {
public:
  explicit Busy(std::atomic<bool>& flag) : flag_(flag) {
    if (flag_.exchange(true))
      throw std::runtime_error("the environment is in use by another thread (one call at a time per environment)");
  }
  ~Busy() { flag_ = false; }
  Busy(const Busy&) = delete;
  Busy& operator=(const Busy&) = delete;

private:
  std::atomic<bool>& flag_;
};

GymSpec make_spec(const std::vector<std::string>& config_files, const std::string& config_text,
                  const std::vector<std::string>& overrides, const std::string& goal,
                  const std::vector<double>& goal_curvature, const std::string& font, int width, int height) {
  GymSpec s;
  s.config_files = config_files;
  s.config_text = config_text;
  s.overrides = overrides;
  s.goal_path = goal;
  s.goal_curvature = goal_curvature;
  s.font_path = font;
  s.width = width;
  s.height = height;
  return s;
}

py::array_t<double> to_array(const double* p, py::ssize_t n) {
  py::array_t<double> a(n);
  std::memcpy(a.mutable_data(), p, static_cast<size_t>(n) * sizeof(double));
  return a;
}

py::array_t<double> to_array(const Eigen::MatrixXd& m) {
  py::array_t<double> a({static_cast<py::ssize_t>(m.rows()), static_cast<py::ssize_t>(m.cols())});
  auto v = a.mutable_unchecked<2>();
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) v(i, j) = m(i, j);
  return a;
}

py::dict step_info(const GymStep& s) {
  py::dict d;
  d["distance"] = s.info.distance;
  d["is_success"] = s.success;
  d["gripper_position"] = s.info.gripper_position;
  d["max_plastic_rotation"] = s.info.max_plastic_rotation;
  d["motor_force"] = s.info.motor_force;
  d["blowup"] = s.info.blowup;
  d["blowup_kind"] = blowup_name(s.info.blowup_kind);
  d["solver_iterations"] = s.info.solver_iterations;
  d["motion"] = s.info.motion;  // the |a| of the reward inside the threshold (compute_reward needs it)
  // the wire on itself: its smallest gap (m; inf with scene.self_contact off) and normal force (N)
  d["min_self_gap"] = s.info.self_contact.gap;
  d["self_contact_force"] = s.info.self_contact.force;
  d["peak_strain"] = s.info.peak_strain;    // the largest outer-fibre strain reached so far
  d["strain_limit"] = s.info.strain_limit;  // past material.strain_limit
  if (!s.info.contacts.empty()) {  // with obstacles (scene.*): the force of the wire on each, and its gap
    const auto k = static_cast<py::ssize_t>(s.info.contacts.size());
    py::array_t<double> force({k, static_cast<py::ssize_t>(2)}), gap(k);
    for (py::ssize_t i = 0; i < k; ++i) {
      const ContactForce& c = s.info.contacts[static_cast<size_t>(i)];
      force.mutable_at(i, 0) = c.total().x();
      force.mutable_at(i, 1) = c.total().y();
      gap.mutable_at(i) = c.gap;
    }
    d["contact_forces"] = force;
    d["contact_gaps"] = gap;
  }
  return d;
}

std::vector<double> goal_vector(const std::optional<DoubleArray>& goal, int expect) {
  if (!goal) return {};
  if (goal->ndim() != 1 || goal->shape(0) != expect)
    throw std::invalid_argument("options[\"goal\"]: a goal curvature of " + std::to_string(expect) +
                                " values is expected");
  std::vector<double> g(goal->data(), goal->data() + goal->shape(0));
  for (double v : g)
    if (!std::isfinite(v)) throw std::invalid_argument("options[\"goal\"]: the goal curvature is not finite");
  return g;
}

void check_matrix(const py::array& a, py::ssize_t rows, py::ssize_t cols, const char* what) {
  if (a.ndim() != 2 || a.shape(0) != rows || a.shape(1) != cols)
    throw std::invalid_argument(std::string(what) + ": an array of shape (" + std::to_string(rows) + ", " +
                                std::to_string(cols) + ") is expected");
}

/// A vector of environments and its per-step outputs, kept between calls.
struct PyVector {
  std::unique_ptr<GymVector> vec;
  std::vector<double> reward;
  std::vector<uint8_t> terminated, truncated, autoreset, ended;
  std::vector<GymStep> steps;
  std::vector<uint64_t> seeds;
  int n_obs = 0, n_act = 0;
  std::atomic<bool> busy{false};

  PyVector(const GymSpec& spec, int n, int threads) {
    // Ctrl-C stops the construction between two environments (a KeyboardInterrupt)
    vec = std::make_unique<GymVector>(spec, n, threads, [] {
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    });
    reward.resize(n);
    terminated.resize(n);
    truncated.resize(n);
    autoreset.resize(n);
    ended.resize(n);
    steps.resize(n);
    seeds.resize(n);
    n_obs = vec->env(0).observation_size();
    n_act = vec->env(0).action_size();
  }
  GymVector::Outputs outputs(py::array_t<double>& obs) {
    return {obs.mutable_data(),
            reward.data(),
            terminated.data(),
            truncated.data(),
            autoreset.data(),
            ended.data(),
            &steps,
            &seeds};
  }
  py::tuple results() {
    const py::ssize_t n = vec->size();
    py::array_t<double> r(n);
    py::array_t<bool> term(n), trunc(n), reset(n), end(n), success(n), blowup(n);
    py::array_t<double> dist(n), grip(n), rot(n), force(n);
    py::array_t<int32_t> iters(n);
    py::array_t<uint64_t> seed(n);
    py::array_t<double> ep_return(n);
    py::array_t<int32_t> ep_length(n);
    for (py::ssize_t i = 0; i < n; ++i) {
      ep_return.mutable_at(i) = vec->env(static_cast<int>(i)).env().episode_return();
      ep_length.mutable_at(i) = vec->env(static_cast<int>(i)).env().steps();
      const GymStep& s = steps[i];
      r.mutable_at(i) = reward[i];
      term.mutable_at(i) = terminated[i];
      trunc.mutable_at(i) = truncated[i];
      reset.mutable_at(i) = autoreset[i];
      end.mutable_at(i) = ended[i];
      success.mutable_at(i) = s.success;
      blowup.mutable_at(i) = s.info.blowup;
      dist.mutable_at(i) = s.info.distance;
      grip.mutable_at(i) = s.info.gripper_position;
      rot.mutable_at(i) = s.info.max_plastic_rotation;
      force.mutable_at(i) = s.info.motor_force;
      iters.mutable_at(i) = s.info.solver_iterations;
      seed.mutable_at(i) = seeds[i];
    }
    py::dict info;
    info["distance"] = dist;
    info["is_success"] = success;
    info["gripper_position"] = grip;
    info["max_plastic_rotation"] = rot;
    info["motor_force"] = force;
    info["blowup"] = blowup;
    info["solver_iterations"] = iters;
    info["episode_return"] = ep_return;
    info["episode_length"] = ep_length;
    return py::make_tuple(r, term, trunc, reset, end, info, seed);
  }
};

/// The current frame of an environment as a height x width x 3 array.
py::array_t<uint8_t> frame(GymWire& e) {
  const std::vector<uint8_t>& rgb = e.render();
  py::array_t<uint8_t> img({e.height(), e.width(), 3});
  std::memcpy(img.mutable_data(), rgb.data(), rgb.size());
  return img;
}

/// The observation buffer Python passes to a vector's reset and step.
void check_obs_buffer(const py::array& obs, const PyVector& v) {
  check_matrix(obs, v.vec->size(), v.n_obs, "observation buffer");
  if (!(obs.flags() & py::array::c_style)) throw std::invalid_argument("observation buffer: not C-contiguous");
}

py::dict goal_dict(const Goal& g) {
  py::dict d;
  d["curvature"] = to_array(g.curvature.data(), static_cast<py::ssize_t>(g.curvature.size()));
  d["tracked_points"] = to_array(g.points);
  d["wire"] = to_array(g.wire);
  d["sine"] = py::dict(py::arg("amplitude") = g.sine.amplitude, py::arg("period") = g.sine.period,
                       py::arg("duration") = g.sine.duration);
  d["actions"] = to_array(g.actions.data(), static_cast<py::ssize_t>(g.actions.size()));
  d["config"] = to_toml(g.config);
  return d;
}

}  // namespace

PYBIND11_MODULE(_ductile, m) {
  m.doc() = "ductile's compiled core: the elastoplastic wire, its vector, checkpoints and goal files";
  // -march=native or not: results are bit for bit the executable's only for builds alike
  m.attr("native_build") = static_cast<bool>(DUCTILE_NATIVE_BUILD);
  // ValueError subclasses: a bad key or a bad file is a bad argument
  py::register_exception<ConfigError>(m, "ConfigError", PyExc_ValueError);
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  py::class_<GymWire>(m, "Env")
      .def(py::init([](const std::vector<std::string>& config_files, const std::string& config_text,
                       const std::vector<std::string>& overrides, const std::string& goal,
                       const std::vector<double>& goal_curvature, const std::string& font, int width, int height) {
             return std::make_unique<GymWire>(
                 make_spec(config_files, config_text, overrides, goal, goal_curvature, font, width, height));
           }),
           py::arg("config_files"), py::arg("config_text"), py::arg("overrides"), py::arg("goal"),
           py::arg("goal_curvature"), py::arg("font"), py::arg("width"), py::arg("height"))
      .def_property_readonly("observation_size", &GymWire::observation_size)
      .def_property_readonly("action_size", &GymWire::action_size)
      .def_property_readonly("goal_conditioned", [](const GymWire& e) { return e.env().goal_conditioned(); })
      .def_property_readonly("goal_offset", [](const GymWire& e) { return e.env().goal_offset(); })
      .def_property_readonly("episode_steps", [](const GymWire& e) { return e.config().task.episode_steps; })
      .def_property_readonly("threshold", [](const GymWire& e) { return e.config().task.threshold; })
      .def_property_readonly("control_dt",
                             [](const GymWire& e) { return e.config().sim.dt * e.config().sim.action_repeat; })
      .def_property_readonly("goal",
                             [](const GymWire& e) {
                               const auto& g = e.env().goal();
                               return to_array(g.data(), static_cast<py::ssize_t>(g.size()));
                             })
      .def_property_readonly("steps", [](const GymWire& e) { return e.env().steps(); })
      .def_property_readonly("episode_return", [](const GymWire& e) { return e.env().episode_return(); })
      // the configuration as given, not the episode's (whose factors a randomised task changes)
      .def("config_toml", [](const GymWire& e) { return to_toml(e.env().base_config()); })
      .def("get", [](const GymWire& e, const std::string& key) { return get_text(e.env().base_config(), key); })
      .def(
          "reset",
          [](GymWire& e, std::optional<uint64_t> seed, std::optional<DoubleArray> goal) {
            Busy guard(e.busy);
            const std::vector<double> g = goal_vector(goal, static_cast<int>(e.env().goal().size()));
            py::array_t<double> obs(e.observation_size());
            double* out = obs.mutable_data();
            uint64_t episode;
            {
              py::gil_scoped_release release;
              episode = e.reset(seed, goal ? &g : nullptr, out);
            }
            return py::make_tuple(obs, episode);
          },
          py::arg("seed"), py::arg("goal"))
      .def(
          "step",
          [](GymWire& e, const DoubleArray& action) {
            Busy guard(e.busy);
            if (action.ndim() != 1 || action.shape(0) != e.action_size())
              throw std::invalid_argument("action: an array of shape (" + std::to_string(e.action_size()) +
                                          ",) is expected");
            py::array_t<double> obs(e.observation_size());
            double* out = obs.mutable_data();
            const double* a = action.data();
            GymStep s;
            {
              py::gil_scoped_release release;
              s = e.step(a, out);
            }
            return py::make_tuple(obs, s.reward, s.terminated, s.truncated, step_info(s));
          },
          py::arg("action"))
      .def(
          "step_loop",
          [](GymWire& e, const DoubleArray& actions) {
            Busy guard(e.busy);
            // the C++ baseline of the Python step benchmark: the same steps without Python between
            check_matrix(actions, actions.shape(0), e.action_size(), "actions");
            std::vector<double> obs(e.observation_size());
            const double* a = actions.data();
            const py::ssize_t n = actions.shape(0);
            double total = 0;
            py::ssize_t done = 0;
            {
              py::gil_scoped_release release;
              for (; done < n && !e.needs_reset(); ++done)
                total += e.step(a + done * e.action_size(), obs.data()).reward;
            }
            return py::make_tuple(done, total);
          },
          py::arg("actions"))
      .def("render", [](GymWire& e) {
        Busy guard(e.busy);
        return frame(e);
      })
      .def("close_renderer", [](GymWire& e) {
        Busy guard(e.busy);
        e.close_renderer();
      })
      .def_property_readonly("achieved",
                             [](GymWire& e) {
                               Busy guard(e.busy);
                               const std::vector<double> a = e.env().achieved();
                               return to_array(a.data(), static_cast<py::ssize_t>(a.size()));
                             })
      .def(
          "compute_reward",
          [](GymWire& e, const DoubleArray& achieved, const DoubleArray& desired, const DoubleArray& motion,
             const py::array_t<bool, py::array::c_style | py::array::forcecast>& blowup) {
            Busy guard(e.busy);
            // the task's reward (task_reward) of B transitions, each with its own goal
            const py::ssize_t n = static_cast<py::ssize_t>(e.env().goal().size());
            const py::ssize_t b = achieved.ndim() == 2 ? achieved.shape(0) : -1;
            check_matrix(achieved, b, n, "achieved_goal");
            check_matrix(desired, b, n, "desired_goal");
            if (motion.ndim() != 1 || motion.shape(0) != b || blowup.ndim() != 1 || blowup.shape(0) != b)
              throw std::invalid_argument("info: 'motion' and 'blowup' need one value per transition (" +
                                          std::to_string(b) + ")");
            py::array_t<double> out(b);
            const TaskDef& task = e.config().task;
            for (py::ssize_t i = 0; i < b; ++i) {
              const std::vector<double> a(achieved.data(i, 0), achieved.data(i, 0) + n);
              const std::vector<double> g(desired.data(i, 0), desired.data(i, 0) + n);
              for (py::ssize_t j = 0; j < n; ++j)
                if (!std::isfinite(a[j]) || !std::isfinite(g[j]))
                  throw std::invalid_argument("compute_reward: transition " + std::to_string(i) +
                                              " has a non-finite goal value");
              const double m = motion.at(i);
              if (!std::isfinite(m) || m < 0 || m > 1)
                throw std::invalid_argument("info['motion'] = " + std::to_string(m) + " is not in [0, 1]");
              out.mutable_at(i) = task_reward(a, g, m, blowup.at(i), task);
            }
            return out;
          },
          py::arg("achieved_goal"), py::arg("desired_goal"), py::arg("motion"), py::arg("blowup"))
      .def("get_state",
           [](GymWire& e) {
             Busy guard(e.busy);
             const GymWire::Saved s = e.save();
             return py::make_tuple(s.env, s.stream, s.seeded, s.started, s.needs_reset, s.custom_goal);
           })
      .def(
          "set_state",
          [](GymWire& e, const std::vector<double>& env, uint64_t stream, bool seeded, bool started, bool needs_reset,
             bool custom_goal) {
            Busy guard(e.busy);
            e.load(GymWire::Saved{env, stream, seeded, started, needs_reset, custom_goal});
          },
          py::arg("env"), py::arg("stream"), py::arg("seeded"), py::arg("started"), py::arg("needs_reset"),
          py::arg("custom_goal"));

  py::class_<PyVector>(m, "VectorEnv")
      .def(py::init([](const std::vector<std::string>& config_files, const std::string& config_text,
                       const std::vector<std::string>& overrides, const std::string& goal,
                       const std::vector<double>& goal_curvature, const std::string& font, int width, int height,
                       int num_envs, int threads) {
             return std::make_unique<PyVector>(
                 make_spec(config_files, config_text, overrides, goal, goal_curvature, font, width, height), num_envs,
                 threads);
           }),
           py::arg("config_files"), py::arg("config_text"), py::arg("overrides"), py::arg("goal"),
           py::arg("goal_curvature"), py::arg("font"), py::arg("width"), py::arg("height"), py::arg("num_envs"),
           py::arg("num_threads"))
      .def_property_readonly("num_envs", [](const PyVector& v) { return v.vec->size(); })
      .def_property_readonly("num_threads", [](const PyVector& v) { return v.vec->threads(); })
      .def_property_readonly("observation_size", [](const PyVector& v) { return v.n_obs; })
      .def_property_readonly("action_size", [](const PyVector& v) { return v.n_act; })
      .def(
          "reset",
          [](PyVector& v, py::array_t<double>& obs, std::vector<std::optional<uint64_t>> seeds,
             std::optional<DoubleArray> goal, std::vector<uint8_t> mask) {
            Busy guard(v.busy);
            check_obs_buffer(obs, v);
            const std::vector<double> g = goal_vector(goal, static_cast<int>(v.vec->env(0).env().goal().size()));
            const GymVector::Outputs out = v.outputs(obs);
            {
              py::gil_scoped_release release;
              v.vec->reset(seeds, goal ? &g : nullptr, out, mask);
            }
            return v.results();
          },
          py::arg("obs"), py::arg("seeds"), py::arg("goal"), py::arg("mask"))
      .def(
          "step",
          [](PyVector& v, py::array_t<double>& obs, const DoubleArray& actions) {
            Busy guard(v.busy);
            check_obs_buffer(obs, v);
            check_matrix(actions, v.vec->size(), v.n_act, "actions");
            const GymVector::Outputs out = v.outputs(obs);
            const double* a = actions.data();
            {
              py::gil_scoped_release release;
              v.vec->step(a, out);
            }
            return v.results();
          },
          py::arg("obs"), py::arg("actions"))
      .def("render", [](PyVector& v, int i) {
        Busy guard(v.busy);
        if (i < 0 || i >= v.vec->size())
          throw py::index_error("environment " + std::to_string(i) + " of " + std::to_string(v.vec->size()));
        GymWire& e = v.vec->env(i);
        return frame(e);
      });

  // [SECTION] checkpoints
  struct PyPolicy {
    std::shared_ptr<Agent> agent;
    int obs = 0, act = 0;
  };
  py::class_<PyPolicy>(m, "Policy")
      .def_readonly("observation_size", &PyPolicy::obs)
      .def_readonly("action_size", &PyPolicy::act)
      .def("__call__", [](PyPolicy& p, const py::array_t<float, py::array::c_style | py::array::forcecast>& obs) {
        const bool batch = obs.ndim() == 2;
        if (!(obs.ndim() == 1 || batch) || obs.shape(obs.ndim() - 1) != p.obs)
          throw std::invalid_argument("observation: an array of shape (" + std::to_string(p.obs) + ",) or (N, " +
                                      std::to_string(p.obs) + ") is expected");
        const py::ssize_t rows = batch ? obs.shape(0) : 1;
        py::array_t<float> out =
            batch ? py::array_t<float>({rows, static_cast<py::ssize_t>(p.act)}) : py::array_t<float>(p.act);
        for (py::ssize_t r = 0; r < rows; ++r) {
          Eigen::Map<const Eigen::VectorXf> o(obs.data() + r * p.obs, p.obs);
          if (!o.allFinite()) throw std::invalid_argument("observation: not finite");
          const Eigen::VectorXf a = p.agent->act_deterministic(o);
          std::memcpy(out.mutable_data() + r * p.act, a.data(), sizeof(float) * p.act);
        }
        return out;
      });

  m.def(
      "load_checkpoint",
      [](const std::string& path) {
        const CheckpointData ck = load_checkpoint(path);
        py::dict tensors;
        for (const auto& [name, t] : ck.tensors) {
          std::vector<py::ssize_t> shape(t.shape.begin(), t.shape.end());
          py::array a = t.dtype == "F64"   ? py::array(py::dtype::of<double>(), shape)
                        : t.dtype == "F32" ? py::array(py::dtype::of<float>(), shape)
                                           : py::array(py::dtype::of<uint8_t>(), shape);
          if (static_cast<size_t>(a.nbytes()) != t.bytes.size())
            throw InputError(path + ": tensor '" + name + "' holds " + std::to_string(t.bytes.size()) +
                             " bytes, its shape needs " + std::to_string(a.nbytes()));
          std::memcpy(a.mutable_data(), t.bytes.data(), t.bytes.size());
          tensors[py::str(name)] = a;
        }
        py::dict meta;
        for (const auto& [k, v] : ck.metadata) meta[py::str(k)] = v;
        return py::make_tuple(meta, tensors);
      },
      py::arg("path"));
  m.def(
      "load_policy",
      [](const std::string& path) {
        RunSpec spec;
        PyPolicy p;
        p.agent = load_policy(path, &spec);
        p.obs = p.agent->obs_dim();
        p.act = p.agent->act_dim();
        py::dict run;
        run["toml"] = run_toml(spec);
        run["env"] = spec.env;
        run["wire"] = to_toml(spec.wire);
        run["mode"] = spec.wire.task.mode;
        run["goal"] = to_array(spec.goal.data(), static_cast<py::ssize_t>(spec.goal.size()));
        return py::make_tuple(p, run);
      },
      py::arg("path"));

  // [SECTION] goal files
  m.def(
      "load_goal",
      [](const std::string& path, const std::vector<std::string>& config_files, const std::string& config_text,
         const std::vector<std::string>& overrides) {
        std::vector<std::pair<std::string, std::string>> docs;
        if (!config_text.empty()) docs.emplace_back("config_text", config_text);
        return goal_dict(load_goal(path, resolve_wire_config(config_files, overrides, docs)));
      },
      py::arg("path"), py::arg("config_files"), py::arg("config_text"), py::arg("overrides"));
  m.def(
      "sine_goal",
      [](const std::string& sine, const std::vector<std::string>& config_files,
         const std::vector<std::string>& overrides) {
        return goal_dict(make_sine_goal(resolve_wire_config(config_files, overrides), parse_sine(sine)));
      },
      py::arg("sine"), py::arg("config_files"), py::arg("overrides"));
  m.def(
      "resolve_config",
      [](const std::vector<std::string>& config_files, const std::vector<std::string>& overrides) {
        return to_toml(resolve_wire_config(config_files, overrides));
      },
      py::arg("config_files"), py::arg("overrides"));

  // [SECTION] statistics (the aggregate scores of `ductile experiment`, checked against rliable)
  m.def(
      "aggregate_scores",
      [](const ScoreMatrix& scores, const std::string& stat, int reps, uint64_t seed, bool resample_tasks) {
        if (stat != "mean" && stat != "iqm") throw InputError("stat: '" + stat + "' is not mean or iqm");
        const auto f = stat == "mean" ? aggregate_mean : aggregate_iqm;
        try {
          const Interval i = stratified_bootstrap(scores, f, reps, seed, resample_tasks);
          return py::make_tuple(i.point, i.lo, i.hi);
        } catch (const std::invalid_argument& e) {
          throw InputError(e.what());
        }
      },
      py::arg("scores"), py::arg("stat"), py::arg("reps"), py::arg("seed"), py::arg("resample_tasks"));
}
