#include "render/draw_list.hpp"

#include "render_fixture.hpp"

using namespace ductile;
using namespace ductile::test;

TEST(DrawList, ShapesProduceIndexedTriangles) {
  DrawList dl(100, 100, &test_font());
  dl.rect_filled({10, 10}, {20, 20}, Color{255, 0, 0, 255});
  EXPECT_EQ(dl.vertices().size(), 4u);
  EXPECT_EQ(dl.indices().size(), 6u);
  dl.polyline({{0, 0}, {10, 0}, {10, 10}}, 2, Color{});
  EXPECT_EQ(dl.indices().size(), 18u);
  for (uint32_t i : dl.indices()) EXPECT_LT(i, dl.vertices().size());
}

TEST(DrawList, FilledRectangleCoversExactlyItsPixels) {
  OffscreenRenderer r(64, 48, test_font());
  DrawList dl(64, 48, &test_font());
  dl.background = {255, 255, 255, 255};
  const Color red{220, 20, 20, 255};
  dl.rect_filled({10, 8}, {30, 20}, red);
  const Image& img = r.render(dl);
  EXPECT_TRUE(is_color(img, 10, 8, red, 0));
  EXPECT_TRUE(is_color(img, 29, 19, red, 0));
  EXPECT_TRUE(is_color(img, 30, 20, dl.background, 0));
  EXPECT_TRUE(is_color(img, 9, 8, dl.background, 0));
  EXPECT_TRUE(is_color(img, 20, 7, dl.background, 0));  // y grows downwards from the top row
}

TEST(DrawList, TextAppearsWhereItWasPlaced) {
  OffscreenRenderer r(200, 60, test_font());
  DrawList dl(200, 60, &test_font());
  dl.background = {255, 255, 255, 255};
  const Eigen::Vector2f pos{40, 20};
  dl.text(pos, "HELLO", Color{0, 0, 0, 255});
  const Eigen::Vector2f size = dl.text_size("HELLO");
  EXPECT_GT(size.x(), 30);
  const Image& img = r.render(dl);
  int inside = 0, outside = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const bool dark = img.pixel(x, y)[0] < 128;
      const bool in =
          x >= pos.x() - 1 && x <= pos.x() + size.x() + 1 && y >= pos.y() - 1 && y <= pos.y() + size.y() + 1;
      (in ? inside : outside) += dark;
    }
  EXPECT_GT(inside, 60);
  EXPECT_EQ(outside, 0);
}

TEST(DrawList, MixBlendsColours) {
  const Color a{0, 0, 0, 255}, b{200, 100, 50, 255};
  EXPECT_EQ(mix(a, b, 0.5f), (Color{100, 50, 25, 255}));
  EXPECT_EQ(mix(a, b, 2.0f), b);
}
