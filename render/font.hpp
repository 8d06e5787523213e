// ductile — a baked TrueType font (stb_truetype) for the draw list: one alpha atlas, ASCII glyphs.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace ductile {

/// Glyph atlas of printable ASCII at one pixel height. The atlas also holds a block of opaque
/// texels at `white_uv`, so that solid shapes and text share one texture (and one draw call).
class Font {
public:
  /// Loads and bakes a .ttf file. Throws std::runtime_error with the path if it cannot.
  static Font load(const std::string& path, float pixel_height = 16.0f);

  struct Glyph {
    float x0, y0, x1, y1;  ///< px, quad relative to the pen position on the baseline
    float u0, v0, u1, v1;  ///< atlas coordinates
    float advance;         ///< px
  };
  const Glyph& glyph(char c) const;
  float pixel_height() const { return height_; }
  float ascent() const { return ascent_; }
  int atlas_width() const { return w_; }
  int atlas_height() const { return h_; }
  const std::vector<unsigned char>& atlas() const { return atlas_; }  ///< w x h alpha, row-major
  float white_u() const { return white_u_; }
  float white_v() const { return white_v_; }

private:
  std::array<Glyph, 96> glyphs_{};
  std::vector<unsigned char> atlas_;
  int w_ = 0, h_ = 0;
  float height_ = 0, ascent_ = 0, white_u_ = 0, white_v_ = 0;
};

/// Finds a file under assets/: $DUCTILE_ASSETS, then the source tree, then next to the executable.
/// Returns an empty string if none exists.
std::string find_asset(const std::string& relative);

}  // namespace ductile
