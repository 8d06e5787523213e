// ductile — headless frames: `ductile render` and `ductile bench render`.
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "app/cli/cli_common.hpp"
#include "app/cli/process.hpp"
#include "app/frames.hpp"
#include "app/script.hpp"
#include "core/util/io.hpp"
#include "render/offscreen.hpp"
#include "render/scene.hpp"

namespace ductile {
namespace {

// an output name ffmpeg cannot take for an option
std::string video_name(const std::string& name) { return !name.empty() && name[0] == '-' ? "./" + name : name; }

std::string frame_name(const std::string& dir, int index) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "/frame_%06d.png", index);
  return dir + buf;
}

void register_render(CLI::App& app) {
  struct Opts {
    cli::ConfigOptions cfg;
    ActionScriptOptions script;
    std::string goal, out, size = "640x480", video, font, color = "plastic";
    int every = 1, steps = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("render", "run an episode headless and write PNG frames");
  o->script.add_to(cmd);
  cmd->add_option("--goal", o->goal, "goal file to show as a ghost and measure L against");
  cmd->add_option("--size", o->size, "frame size WIDTHxHEIGHT in pixels (default 640x480)");
  cmd->add_option("--every", o->every, "write a frame every K control steps (default 1)")->check(CLI::PositiveNumber);
  cmd->add_option("--steps", o->steps,
                  "control steps, at most task.episode_steps (default: task.episode_steps for --sine and --policy, the "
                  "rows of --actions)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--color-by", o->color,
                  "colour the wire by its 'plastic' permanent bend, its 'curvature' or its peak fibre 'strain'")
      ->check(CLI::IsMember({"plastic", "curvature", "strain"}));
  cmd->add_option("--font", o->font, "TrueType font (default assets/fonts/DejaVuSans.ttf)");
  cmd->add_option("--video", o->video, "also encode the frames to this MP4 file with ffmpeg");
  o->cfg.add_to(cmd);
  cmd->add_option("--out", o->out, "output directory for frame_000000.png, ...")->required();
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const Config cfg = o->cfg.resolve();
      const ActionScript script = o->script.parse(cfg);
      const auto [w, h] = parse_size(o->size);
      Goal goal;
      if (!o->goal.empty()) goal = load_goal(o->goal, cfg);
      FrameDumper dump(o->out, w, h, o->font, goal.wire);
      dump.color_by = o->color == "curvature" ? ColorBy::Curvature
                      : o->color == "strain"  ? ColorBy::Strain
                                              : ColorBy::Plastic;
      WireEnv env(cfg, goal.curvature);
      env.reset(0);
      const int steps = script.steps(cfg, o->steps);
      dump.frame(env, nullptr, 0.0);
      for (int k = 0; k < steps; ++k) {
        const Eigen::VectorXd a = script.action(env, k);
        const StepResult r = env.step(a);
        dump.record(r.info.distance);
        const bool end = r.truncated || r.terminated;
        if ((k + 1) % o->every == 0 || end || k + 1 == steps) dump.frame(env, &r, a[0]);
        if (end) break;
      }
      const int frames = dump.finish();
      std::printf("wrote %d frames of %dx%d to %s/\n", frames, w, h, o->out.c_str());
      if (!o->video.empty()) {
        // ffmpeg run directly with its arguments, no shell in between: the names reach it as they are
        const double fps = 1.0 / (cfg.sim.dt * cfg.sim.action_repeat * o->every);
        const std::vector<std::string> args = {"ffmpeg",   "-loglevel", "error",    "-y",
                                               "-framerate", num(fps),  "-i",       o->out + "/frame_%06d.png",
                                               "-pix_fmt", "yuv420p",   "-vf",      "pad=ceil(iw/2)*2:ceil(ih/2)*2",
                                               video_name(o->video)};
        const int status = cli::run_program(args);
        if (status == 127) {
          std::fprintf(stderr, "ductile: ffmpeg is not installed, no video written (the frames are in %s/)\n",
                       printable(o->out, 200).c_str());
          return 1;
        }
        if (status != 0) throw std::runtime_error("ffmpeg failed to encode " + printable(o->video, 200));
        std::printf("wrote %s\n", o->video.c_str());
      }
      return 0;
    });
  });
}

void register_bench_render(CLI::App& app) {
  struct Opts {
    bool json = false;
    int frames = 600;
  };
  auto o = std::make_shared<Opts>();
  CLI::App* bench = app.get_subcommand("bench");
  auto* cmd = bench->add_subcommand("render", "offscreen frames per second at 640x480, without and with PNG");
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--frames", o->frames, "frames per measurement")->check(CLI::PositiveNumber);
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const int w = 640, h = 480;
      const Font font = load_font("");
      const Config cfg;
      const Goal goal = make_sine_goal(cfg, {0.02, 8.0, 3.0});
      WireEnv env(cfg, goal.curvature);
      env.reset(0);
      std::vector<double> history;
      Eigen::VectorXd a(1);
      a << -0.5;
      for (int k = 0; k < 40; ++k) history.push_back(env.step(a).info.distance);
      OffscreenRenderer renderer(w, h, font);
      using clk = std::chrono::steady_clock;
      auto frame = [&] {
        DrawList dl(w, h, &font);
        build_frame(dl, frame_from_env(env, goal.wire, history, nullptr, a[0]));
        return &renderer.render(dl);
      };
      frame();  // warm up
      auto t0 = clk::now();
      for (int i = 0; i < o->frames; ++i) frame();
      const double fps = o->frames / std::chrono::duration<double>(clk::now() - t0).count();
      const auto dir = std::filesystem::temp_directory_path() / ("ductile_bench_render_" + std::to_string(::getpid()));
      std::filesystem::create_directories(dir);
      double fps_png;
      {
        PngWriter writer;
        t0 = clk::now();
        for (int i = 0; i < o->frames; ++i) writer.write(frame_name(dir.string(), i), *frame());
        const std::string err = writer.finish();
        fps_png = o->frames / std::chrono::duration<double>(clk::now() - t0).count();
        if (!err.empty()) throw std::runtime_error(err);
      }
      std::filesystem::remove_all(dir);
      if (o->json)
        std::printf("%s\n",
                    nlohmann::json({{"frames_per_s", fps}, {"frames_per_s_with_png", fps_png}}).dump(2).c_str());
      else
        std::printf("640x480 offscreen (%s)\n  frames per second: %.0f\n  with PNG encoding (worker thread): %.0f\n",
                    renderer.description().c_str(), fps, fps_png);
      return 0;
    });
  });
}

}  // namespace

std::pair<int, int> parse_size(const std::string& s) {
  int w = 0, h = 0;
  const size_t x = s.find_first_of("xX");
  const char* end = s.data() + s.size();
  const auto rw = std::from_chars(s.data(), s.data() + std::min(x, s.size()), w);
  const auto rh = x == std::string::npos ? rw : std::from_chars(s.data() + x + 1, end, h);
  if (x == std::string::npos || rw.ec != std::errc() || rw.ptr != s.data() + x || rh.ec != std::errc() || rh.ptr != end)
    throw InputError("--size expects WIDTHxHEIGHT (whole numbers of pixels), got '" + printable(s, 40) + "'");
  const int m = max_offscreen_size();
  if (w <= 0 || h <= 0 || w > m || h > m)
    throw InputError("--size " + s + " is outside 1x1 .. " + std::to_string(m) + "x" + std::to_string(m));
  return {w, h};
}

Font load_font(const std::string& given) {
  const std::string path = given.empty() ? find_asset("fonts/DejaVuSans.ttf") : given;
  if (path.empty()) throw InputError("font file assets/fonts/DejaVuSans.ttf not found (set DUCTILE_ASSETS or --font)");
  try {
    return Font::load(path);
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

FrameDumper::FrameDumper(const std::string& dir, int width, int height, const std::string& font_path,
                         Eigen::MatrixXd goal_wire)
    : dir_(dir), w_(width), h_(height), font_(load_font(font_path)), goal_wire_(std::move(goal_wire)) {
  ensure_output_dir(dir);
  renderer_ = std::make_unique<OffscreenRenderer>(w_, h_, font_);
  writer_ = std::make_unique<PngWriter>();
}

void FrameDumper::frame(const WireEnv& env, const StepResult* last, double action) {
  DrawList dl(w_, h_, &font_);
  FrameContent f = frame_from_env(env, goal_wire_, history_, last, action);
  f.color_by = color_by;
  build_frame(dl, f);
  writer_->write(frame_name(dir_, count_++), renderer_->render(dl));
}

int FrameDumper::finish() {
  const std::string err = writer_->finish();
  if (!err.empty()) throw std::runtime_error(err);
  return count_;
}

void register_render_commands(CLI::App& app) {
  register_render(app);
  register_bench_render(app);
}

}  // namespace ductile
