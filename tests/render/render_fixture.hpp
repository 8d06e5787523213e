// shared helpers of the render tests: the font, an offscreen renderer, pixel predicates
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>

#include "render/font.hpp"
#include "render/offscreen.hpp"

namespace ductile::test {

inline const Font& test_font() {
  static const Font f = Font::load(find_asset("fonts/DejaVuSans.ttf"));
  return f;
}

inline int color_distance(const Image& img, int x, int y, Color c) {
  const uint8_t* p = img.pixel(x, y);
  return std::abs(p[0] - c.r) + std::abs(p[1] - c.g) + std::abs(p[2] - c.b);
}

inline bool is_color(const Image& img, int x, int y, Color c, int tol = 12) {
  return color_distance(img, x, y, c) <= tol;
}

}  // namespace ductile::test
