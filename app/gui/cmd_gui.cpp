// ductile — `ductile gui`: the desktop application, or its headless twin for tests.
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "app/cli/cli_common.hpp"
#include "app/frames.hpp"
#include "app/gui/gui.hpp"
#include "core/util/io.hpp"

namespace ductile {

void register_gui_commands(CLI::App& app) {
  struct Opts {
    cli::ConfigOptions cfg;
    std::string goal, policy, out, script, screenshot, size = "1280x800";
    int headless_frames = 0, frames = 0;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand("gui", "open the desktop GUI (or run it headless with scripted input)");
  cmd->add_option("--goal", o->goal, "goal file to start with");
  cmd->add_option("--policy", o->policy, "checkpoint for the policy panel");
  o->cfg.add_to(cmd);
  cmd->add_option("--headless-frames", o->headless_frames, "run N frames on OSMesa without a window")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--out", o->out, "screenshot directory (headless: required)");
  cmd->add_option("--script", o->script, "scripted input events (see docs/gui.md)");
  cmd->add_option("--size", o->size, "headless frame size WIDTHxHEIGHT (default 1280x800)");
  cmd->add_option("--frames", o->frames, "window: close after N frames")->check(CLI::PositiveNumber);
  cmd->add_option("--screenshot", o->screenshot, "window: write the last frame (with --frames) to this PNG");
  cmd->callback([o] {
    cli::exit_code() = cli::guarded([&] {
      const Config cfg = o->cfg.resolve();
      std::vector<std::pair<int, GuiEvent>> script;
      if (!o->script.empty()) script = parse_gui_script(o->script);
      const Font font = load_font("");
      GuiApp gui(cfg, o->goal, o->policy, font);
      if (!gui.error.empty()) std::fprintf(stderr, "ductile: %s (shown in the window)\n", gui.error.c_str());
      if (o->headless_frames > 0) {
        if (o->out.empty()) throw InputError("--headless-frames needs --out DIR");
        const auto [w, h] = parse_size(o->size);
        return run_gui_headless(gui, script, o->headless_frames, o->out, w, h);
      }
      if (!std::getenv("DISPLAY") && !std::getenv("WAYLAND_DISPLAY")) {
        std::fprintf(stderr, "ductile: no display (DISPLAY is not set); use --headless-frames N --out DIR\n");
        return 1;
      }
      if (!o->out.empty()) ensure_output_dir(o->out);
      return run_gui_window(gui, script, o->frames, o->screenshot, o->out);
    });
  });
}

}  // namespace ductile
