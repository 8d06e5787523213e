// The GUI without a person: the same UI loop on OSMesa with scripted events.
#include "app/gui/gui.hpp"

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/task/goal.hpp"
#include "core/task/goal_family.hpp"
#include "render/offscreen.hpp"

using namespace ductile;

namespace {

const Font& font() {
  static const Font f = Font::load(find_asset("fonts/DejaVuSans.ttf"));
  return f;
}

constexpr int W = 1280, H = 800;

struct Harness {
  GuiApp app{Config{}, "", "", font()};
  OffscreenRenderer renderer{W, H, font()};
  Harness() { app.attach(renderer.backend()); }
  const Image& run(int frames, const std::vector<GuiEvent>& first = {}) {
    const Image* img = nullptr;
    for (int k = 0; k < frames; ++k)
      img = &renderer.render(app.frame(1.0 / 60.0, W, H, k == 0 ? first : std::vector<GuiEvent>{}));
    return *img;
  }
};

GuiEvent key(int code, bool down) { return {down ? GuiEvent::KeyDown : GuiEvent::KeyUp, 0, 0, code}; }
GuiEvent command(const std::string& c, const std::string& arg = "") {
  GuiEvent e;
  e.kind = GuiEvent::Command;
  e.command = c;
  e.argument = arg;
  return e;
}

int distance(const uint8_t* p, Color c) { return std::abs(p[0] - c.r) + std::abs(p[1] - c.g) + std::abs(p[2] - c.b); }

}  // namespace

TEST(Gui, ScreenshotShowsSceneAndPanels) {
  Harness h;
  const Image& img = h.run(3);
  ASSERT_EQ(img.width, W);
  // the scene area has the theme's background; the panel column ImGui's dark window background
  EXPECT_LT(distance(img.pixel(300, 420), Theme{}.background), 10);
  EXPECT_LT(img.pixel(W - 20, H - 20)[0], 60);
  EXPECT_LT(img.pixel(W - 20, H - 20)[1], 60);
  // the wire, drawn in the wire colour near the middle of the scene
  const Eigen::Vector2f mid = h.app.view.to_px(h.app.env->state().x[100], h.app.env->state().x[101]);
  EXPECT_LT(distance(img.pixel(static_cast<int>(mid.x()), static_cast<int>(mid.y())), Theme{}.wire), 40);
}

TEST(Gui, ScriptedJogMovesTheGripperByTheExpectedDistance) {
  Harness h;
  h.app.jog_fraction = 0.5f;
  const double x0 = h.app.env->state().x[2 * h.app.env->model().n];
  h.run(1, {key(GLFW_KEY_LEFT, true)});
  h.run(119);  // two seconds at 60 frames per second in all
  h.run(1, {key(GLFW_KEY_LEFT, false)});
  h.run(30);
  const double moved = x0 - h.app.env->state().x[2 * h.app.env->model().n];
  // 0.5 x 20 mm/s for 2 s, to one control step (0.4 mm at this speed)
  EXPECT_NEAR(moved, 0.02, 4.1e-4);
}

TEST(Gui, GoalPreviewLeavesTheLiveWireUnchanged) {
  Harness h;
  h.app.playing = false;
  h.run(2);
  const Eigen::VectorXd before = h.app.env->state().x;
  h.app.wait_for_work = true;  // as in headless runs: a frame waits for the worker
  h.run(2, {command("preview", "0.02,8,3")});
  EXPECT_TRUE(h.app.has_preview);
  EXPECT_EQ(h.app.env->state().x, before);
  EXPECT_GT(h.app.preview.wire.rows(), 2);
  h.run(1, {command("set_goal")});
  EXPECT_TRUE(h.app.has_goal);
  EXPECT_EQ(h.app.env->goal(), h.app.preview.curvature);
}

TEST(Gui, ALongPreviewDoesNotBlockTheFrameLoop) {
  Harness h;
  h.app.playing = false;
  h.run(1, {command("preview", "0.02,8,40")});  // 1,000 control steps on the worker
  EXPECT_TRUE(h.app.preview_pending());         // the frame returned without it
  EXPECT_FALSE(h.app.has_preview);
  h.run(1, {command("set_goal")});  // a script's set_goal waits for the preview it needs
  EXPECT_FALSE(h.app.preview_pending());
  EXPECT_TRUE(h.app.has_goal);
  EXPECT_EQ(h.app.preview.actions.size(), 1000u);
}

TEST(Gui, LongMessagesAreCutBeforeImGuiLimits) {
  // a 20,000-character message drawn whole would pass ImGui's 65,536 vertices of one draw list
  Harness h;
  h.app.set_error("bad: " + std::string(20000, 'x') + "\n\x01");
  EXPECT_LE(h.app.error.size(), 650u);
  EXPECT_EQ(h.app.error.find('\n'), std::string::npos);
  h.run(2);  // draws it without an assertion
  EXPECT_NE(h.app.error.find("(20007 bytes)"), std::string::npos) << h.app.error;
}

TEST(Gui, BadFilesShowAnErrorAndTheAppGoesOn) {
  Harness h;
  const auto bad = std::filesystem::temp_directory_path() / "ductile_gui_bad.json";
  std::ofstream(bad) << "{ not json";
  const Image& img = h.run(2, {command("load_goal", bad.string())});
  EXPECT_NE(h.app.error.find("not valid JSON"), std::string::npos) << h.app.error;
  // the error is written in red at the top of the panel column
  int red = 0;
  for (int y = 20; y < 60; ++y)
    for (int x = W - 395; x < W - 10; ++x) red += img.pixel(x, y)[0] > 180 && img.pixel(x, y)[1] < 140;
  EXPECT_GT(red, 20);
  h.run(2, {command("load_policy", "/nonexistent.safetensors")});
  EXPECT_NE(h.app.error.find("nonexistent"), std::string::npos);
  h.run(5);
  EXPECT_FALSE(h.app.env->state().blown_up);
}

TEST(Gui, KeysToggleThePlayStateHelpAndReset) {
  Harness h;
  EXPECT_TRUE(h.app.playing);
  h.run(1, {key(GLFW_KEY_SPACE, true), key(GLFW_KEY_SPACE, false)});
  EXPECT_FALSE(h.app.playing);
  h.run(1, {key(GLFW_KEY_F1, true)});
  EXPECT_TRUE(h.app.show_help);
  h.run(1, {key(GLFW_KEY_S, true)});
  EXPECT_TRUE(h.app.take_screenshot_request());
  h.app.playing = true;
  h.run(1, {key(GLFW_KEY_LEFT, true)});
  h.run(30);
  EXPECT_GT(h.app.env->steps(), 5);
  h.app.playing = false;
  h.run(1, {key(GLFW_KEY_LEFT, false), key(GLFW_KEY_R, true)});
  EXPECT_EQ(h.app.env->steps(), 0);
  EXPECT_NEAR(h.app.env->state().x[2 * h.app.env->model().n], 0.1, 1e-9);
}

TEST(Gui, ThousandFramesOfRandomInputDoNotCrash) {
  const auto script = std::filesystem::temp_directory_path() / "ductile_gui_random.txt";
  std::ofstream(script) << "0 random 1000\n";
  Harness h;
  const auto events = parse_gui_script(script.string());
  ASSERT_EQ(events.size(), 1u);
  const auto dir = std::filesystem::temp_directory_path() / "ductile_gui_random";
  EXPECT_EQ(run_gui_headless(h.app, events, 1000, dir.string(), 320, 240), 0);
  EXPECT_TRUE(h.app.env->state().x.allFinite());
  EXPECT_TRUE(std::filesystem::exists(dir / "gui_000000.png"));
}

TEST(Gui, ScriptErrorsNameTheLine) {
  const auto p = std::filesystem::temp_directory_path() / "ductile_gui_bad_script.txt";
  std::ofstream(p) << "0 key_down left\nfoo\n";
  try {
    parse_gui_script(p.string());
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(":2:"), std::string::npos) << e.what();
  }
  std::ofstream(p) << "3 key_down escape\n";
  EXPECT_THROW(parse_gui_script(p.string()), std::exception);
}

TEST(Gui, APinIsPlacedDraggedWithTheMouseIntoTheWireAndSavedWithTheGoal) {
  Harness h;
  const double L = h.app.cfg.wire.length;
  h.run(1, {command("add_pin", "0.05,-0.008,0.0015,0.3")});
  ASSERT_EQ(h.app.cfg.scene.pins.size(), 4u) << h.app.error;
  ASSERT_EQ(h.app.env->model().obstacles.size(), 1u);
  h.run(2);
  // press on the pin and drag it up through the wire's line to 5 mm above it
  auto px = [&](double x, double y) { return h.app.view.to_px(x, y); };
  const Eigen::Vector2f on = px(0.05, -0.008), to = px(0.05, 0.005);
  GuiEvent move{GuiEvent::MouseMove, on.x(), on.y()}, down{GuiEvent::MouseDown, on.x(), on.y()};
  h.run(1, {move});
  h.run(1, {down});
  ASSERT_EQ(h.app.dragged_pin, 0);
  h.run(1, {GuiEvent{GuiEvent::MouseMove, to.x(), to.y()}});
  h.run(240);  // 4 s: 100 control steps of at most 0.2 mm
  const int mid = h.app.env->model().n / 2;
  const WireState& s = h.app.env->state();
  EXPECT_GT(s.x[2 * mid + 1], 0.002) << "the pin pushed the wire up";
  ASSERT_EQ(s.contacts.size(), 1u);
  EXPECT_GT(s.contacts[0].pairs, 0);
  EXPECT_GT(s.contacts[0].gap, 0.0);
  h.run(1, {GuiEvent{GuiEvent::MouseUp, to.x(), to.y()}});
  EXPECT_EQ(h.app.dragged_pin, -1);
  EXPECT_NEAR(h.app.cfg.scene.pins[1], 0.005, 1e-4);  // dropped where the mouse let go (to a pixel)
  // a second drag starts where the pin is and follows the mouse there
  const Eigen::Vector2f on2 = px(0.05, h.app.cfg.scene.pins[1]), to2 = px(0.06, h.app.cfg.scene.pins[1]);
  h.run(1, {GuiEvent{GuiEvent::MouseMove, on2.x(), on2.y()}});
  h.run(1, {GuiEvent{GuiEvent::MouseDown, on2.x(), on2.y()}});
  ASSERT_EQ(h.app.dragged_pin, 0);
  h.run(1, {GuiEvent{GuiEvent::MouseMove, to2.x(), to2.y()}});
  h.run(240);
  h.run(1, {GuiEvent{GuiEvent::MouseUp, to2.x(), to2.y()}});
  EXPECT_NEAR(h.app.cfg.scene.pins[0], 0.06, 1e-4);
  const Eigen::Vector2d at = h.app.env->model().obstacles[0].center + h.app.env->solver().obstacle_offset(0);
  EXPECT_NEAR(at.x(), 0.06, 1e-4);
  EXPECT_GT(h.app.env->state().contacts[0].gap, 0.0);
  // the scene goes with a goal made on it, and comes back with it
  const auto dir = std::filesystem::temp_directory_path() / "ductile_gui_scene";
  std::filesystem::create_directories(dir);
  Goal g = make_sine_goal(h.app.cfg, {0.01, 8.0, 1.0});
  save_goal(g, (dir / "goal.json").string());
  h.run(1, {command("save_scene", (dir / "scene.toml").string())});
  EXPECT_TRUE(h.app.error.empty()) << h.app.error;
  Harness fresh;
  fresh.run(1, {command("load_goal", (dir / "goal.json").string())});
  EXPECT_TRUE(fresh.app.error.empty()) << fresh.app.error;
  EXPECT_TRUE(fresh.app.has_goal);
  EXPECT_EQ(fresh.app.cfg.scene.pins, h.app.cfg.scene.pins);
  EXPECT_EQ(fresh.app.env->model().obstacles.size(), 1u);
  Harness other;
  other.run(1, {command("load_scene", (dir / "scene.toml").string())});
  EXPECT_EQ(other.app.cfg.scene.pins, h.app.cfg.scene.pins);
  // a scene file with anything but [scene] is refused
  std::ofstream(dir / "bad.toml") << "[scene]\npins = []\n[wire]\nlength = 0.2\n";
  other.run(1, {command("load_scene", (dir / "bad.toml").string())});
  EXPECT_NE(other.app.error.find("wire"), std::string::npos) << other.app.error;
  (void)L;
}

// Load goal with an episode instance (of the robust preset: noise, factors, a bent start) brings its
// model, start and scene; the oracle baseline plays there without noise and reaches the goal; adding
// a pin away from the wire keeps the wire where it is, one across it starts the episode again
TEST(Gui, AnInstanceLoadsWithItsStartAndABaselinePlaysOnIt) {
  Config c = resolve_config(std::string(DUCTILE_SOURCE_DIR) + "/assets/tasks/robust.toml",
                            {"wire.segments_per_metre=300", "task.episode_steps=120"});
  const GoalFamily family(c);
  const EpisodeDraw d = family.draw(goal_set_seed(4, 0));
  const std::string path = (std::filesystem::temp_directory_path() / "ductile_gui_instance.json").string();
  save_goal(d.goal, path);
  Harness h;
  h.app.wait_for_work = true;
  h.run(2, {command("load_goal", path)});
  ASSERT_TRUE(h.app.error.empty()) << h.app.error;
  EXPECT_TRUE(h.app.has_instance);
  EXPECT_TRUE(h.app.cfg.task.signed_curvature);  // the instance's configuration
  EXPECT_EQ(h.app.env->instance().bent_depth, d.bent_depth);
  const double L = c.wire.length;
  EXPECT_NEAR(h.app.env->state().x[2 * h.app.env->model().n], L * (1 - d.bent_depth), 2e-3 * L);  // the bent start
  h.run(2, {command("run_baseline", "oracle")});
  ASSERT_TRUE(h.app.error.empty()) << h.app.error;
  EXPECT_TRUE(h.app.baseline_running);
  h.app.speed = 8;
  h.run(30);  // 4 s of simulation (100 control steps, within the episode's 120): the plan and its rest
  EXPECT_LT(h.app.env->distance(), c.task.threshold);
  // a pin far below the wire: the wire stays as it is
  const Eigen::VectorXd before = h.app.env->state().x;
  h.app.playing = false;
  h.run(1, {command("add_pin", "0.05,-0.04,0.002,0.3")});
  EXPECT_TRUE(h.app.error.empty()) << h.app.error;
  EXPECT_EQ(h.app.cfg.scene.pins.size(), 4u);
  EXPECT_EQ(h.app.env->state().x, before);
  // a pin where the wire is now: the episode starts again, and the window says why
  const int mid = h.app.env->model().n / 2;
  char spec[96];
  std::snprintf(spec, sizeof spec, "%.6f,%.6f,0.001,0.3", h.app.env->state().x[2 * mid],
                h.app.env->state().x[2 * mid + 1] + 0.0012);  // the pin overlaps the wire
  h.run(1, {command("add_pin", spec)});
  EXPECT_NE(h.app.error.find("touches the wire"), std::string::npos) << h.app.error;
  EXPECT_EQ(h.app.env->steps(), 0);
}
