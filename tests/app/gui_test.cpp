// The GUI without a person: the same UI loop on OSMesa with scripted events.
#include "app/gui.hpp"

#include <GLFW/glfw3.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/goal.hpp"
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
