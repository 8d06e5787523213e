#include "render/plot.hpp"

#include "render_fixture.hpp"

using namespace ductile;
using namespace ductile::test;

TEST(Plot, NiceTicksAreRoundAndCoverTheRange) {
  const auto t = nice_ticks(0.0, 1.0, 5);
  ASSERT_EQ(t.size(), 6u);
  EXPECT_DOUBLE_EQ(t[1], 0.2);
  const auto big = nice_ticks(0, 100000, 5);
  EXPECT_DOUBLE_EQ(big[1] - big[0], 20000);
  EXPECT_EQ(tick_label(20000, 20000), "20k");
  EXPECT_EQ(tick_label(0.25, 0.05), "0.25");
  EXPECT_EQ(tick_label(-1500, 500), "-1500");
}

TEST(Plot, LinePixelsAreWhereTheAxesSay) {
  const int W = 400, H = 300;
  OffscreenRenderer r(W, H, test_font());
  DrawList dl(W, H, &test_font());
  dl.background = {255, 255, 255, 255};
  PlotSpec p;
  p.title = "test";
  p.x_label = "x";
  p.y_label = "y";
  PlotSeries s{"rising"};
  s.color = {200, 30, 30, 255};
  s.width = 3;
  s.x = {0, 10};
  s.y = {0, 10};
  s.lo = {-2, 8};
  s.hi = {2, 12};
  p.series.push_back(s);
  p.x_min = 0;
  p.x_max = 10;
  p.y_min = -5;
  p.y_max = 15;
  const PlotArea a = draw_plot(dl, p, {0, 0}, {W, H});
  const Image& img = r.render(dl);
  for (double x : {2.0, 4.0, 5.0}) {
    const Eigen::Vector2f px = a.to_px(x, x);
    EXPECT_TRUE(is_color(img, static_cast<int>(px.x()), static_cast<int>(px.y()), s.color, 30)) << x;
    // inside the band but off the line: the band's translucent tint
    const Eigen::Vector2f band = a.to_px(x, x + 1.5);
    const uint8_t* b = img.pixel(static_cast<int>(band.x()), static_cast<int>(band.y()));
    EXPECT_GT(b[0], b[1] + 20) << "band tinted red at x = " << x;
    EXPECT_GT(b[1], 150);
    // far outside the band: background or grid
    const Eigen::Vector2f off = a.to_px(x, x + 4.5);
    EXPECT_GT(img.pixel(static_cast<int>(off.x()), static_cast<int>(off.y()))[1], 200);
  }
  // the axes box is inside the rectangle and leaves room for labels
  EXPECT_GT(a.min.x(), 10);
  EXPECT_LT(a.max.y(), H - 20);
}
