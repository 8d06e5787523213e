#include "render/scene.hpp"

#include "core/task/goal.hpp"
#include "render_fixture.hpp"

using namespace ductile;
using namespace ductile::test;

namespace {

struct Rendered {
  Config cfg;
  Goal goal;
  std::unique_ptr<WireEnv> env;
  SceneView view;
  Image image;
};

// a known state: the 20 mm goal as ghost, the wire pushed in part of the way
Rendered render_known_state(int w = 640, int h = 480) {
  Rendered r;
  r.goal = make_sine_goal(r.cfg, {0.02, 8.0, 3.0});
  r.env = std::make_unique<WireEnv>(r.cfg, r.goal.curvature);
  r.env->reset(0);
  Eigen::VectorXd a(1);
  a << -1.0;
  std::vector<double> hist;
  for (int k = 0; k < 6; ++k) hist.push_back(r.env->step(a).info.distance);
  DrawList dl(w, h, &test_font());
  r.view = build_frame(dl, frame_from_env(*r.env, r.goal.wire, hist, nullptr, -1.0));
  OffscreenRenderer ren(w, h, test_font());
  r.image = ren.render(dl);
  return r;
}

}  // namespace

TEST(Scene, FrameHasTheRequestedSize) {
  const Rendered r = render_known_state(320, 240);
  EXPECT_EQ(r.image.width, 320);
  EXPECT_EQ(r.image.height, 240);
  EXPECT_EQ(r.image.rgba.size(), 320u * 240u * 4u);
}

TEST(Scene, GoalGhostAndWireAreWhereTheyProject) {
  const Rendered r = render_known_state();
  const Theme t;
  const WireState& s = r.env->state();
  const int n = r.env->model().n;
  int goal_hits = 0, goal_samples = 0, wire_hits = 0;
  for (int i = 5; i < n - 5; i += 3) {
    // goal nodes far from the current wire
    const Eigen::Vector2f g = r.view.to_px(r.goal.wire(i, 0), r.goal.wire(i, 1));
    double nearest = 1e9;
    for (int j = 0; j <= n; ++j)
      nearest = std::min<double>(nearest, (r.view.to_px(s.x[2 * j], s.x[2 * j + 1]) - g).norm());
    if (nearest > 12) {
      ++goal_samples;
      goal_hits += is_color(r.image, static_cast<int>(g.x()), static_cast<int>(g.y()), t.goal, 20);
    }
    const Eigen::Vector2f p = r.view.to_px(s.x[2 * i], s.x[2 * i + 1]);
    // the wire's colour runs from `wire` (elastic) to `plastic` (permanently bent): either is a hit
    const int px = static_cast<int>(p.x()), py = static_cast<int>(p.y());
    const double bg = color_distance(r.image, px, py, t.background);
    wire_hits +=
        std::min(color_distance(r.image, px, py, t.wire), color_distance(r.image, px, py, t.plastic)) < bg / 2 ||
        bg > 150;
  }
  ASSERT_GT(goal_samples, 10);
  EXPECT_GE(goal_hits, goal_samples * 9 / 10);
  EXPECT_GE(wire_hits, 28);
}

TEST(Scene, BackgroundElsewhere) {
  const Rendered r = render_known_state();
  const Theme t;
  // above the axis, between the grips, nothing is drawn
  for (double x : {0.03, 0.05, 0.07}) {
    const Eigen::Vector2f p = r.view.to_px(x, 0.012);
    EXPECT_TRUE(is_color(r.image, static_cast<int>(p.x()), static_cast<int>(p.y()), t.background, 0)) << x;
  }
}

TEST(Scene, SameInputGivesIdenticalBytes) {
  const Rendered a = render_known_state(), b = render_known_state();
  EXPECT_EQ(a.image.rgba, b.image.rgba);
}

TEST(Scene, HudLineShowsTheState) {
  FrameContent f;
  f.time = 1.5;
  f.step = 37;
  f.distance = 0.25;
  const std::string s = hud_text(f);
  EXPECT_NE(s.find("t 1.50 s"), std::string::npos);
  EXPECT_NE(s.find("step 37"), std::string::npos);
  EXPECT_NE(s.find("L 0.2500"), std::string::npos);
}
