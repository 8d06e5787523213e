#include "render/offscreen.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>

#include <stb/stb_image.h>

#include "render_fixture.hpp"

using namespace ductile;
using namespace ductile::test;

TEST(Offscreen, RefusesBadSizes) {
  for (auto [w, h] : {std::pair{0, 10}, std::pair{10, -1}, std::pair{max_offscreen_size() + 1, 10}})
    EXPECT_THROW(OffscreenRenderer(w, h, test_font()), std::invalid_argument) << w << "x" << h;
}

TEST(Offscreen, DescribesACoreContext) {
  OffscreenRenderer r(8, 8, test_font());
  EXPECT_NE(r.description().find("Core"), std::string::npos) << r.description();
}

TEST(Offscreen, PngRoundTripThroughTheWorker) {
  OffscreenRenderer r(40, 30, test_font());
  DrawList dl(40, 30, &test_font());
  dl.background = {10, 20, 30, 255};
  dl.rect_filled({5, 5}, {15, 25}, Color{250, 200, 100, 255});
  const Image img = r.render(dl);
  const auto dir = std::filesystem::temp_directory_path() / "ductile_png_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "a.png").string();
  PngWriter w(2);
  w.write(path, img);
  EXPECT_EQ(w.finish(), "");
  int x, y, c;
  unsigned char* data = stbi_load(path.c_str(), &x, &y, &c, 4);
  ASSERT_NE(data, nullptr);
  EXPECT_EQ(x, 40);
  EXPECT_EQ(y, 30);
  EXPECT_EQ(0, std::memcmp(data, img.rgba.data(), img.rgba.size()));
  stbi_image_free(data);
}

TEST(Offscreen, UnwritablePathIsReportedNotCrashed) {
  Image img;
  img.width = img.height = 4;
  img.rgba.assign(64, 255);
  PngWriter w(1);
  w.write("/nonexistent-dir/x.png", img);
  EXPECT_NE(w.finish().find("/nonexistent-dir/x.png"), std::string::npos);
}

TEST(Offscreen, FontErrors) {
  EXPECT_THROW(Font::load("/nonexistent/font.ttf"), std::runtime_error);
  const auto p = std::filesystem::temp_directory_path() / "not_a_font.ttf";
  { std::ofstream(p) << "hello"; }
  EXPECT_THROW(Font::load(p.string()), std::runtime_error);
}
