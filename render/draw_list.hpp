// ductile — the GPU-free draw list: stage one of drawing.
//
// Scenes, panels and plots append triangles to a DrawList in pixel coordinates (origin top left,
// y down); a backend (render/gl_backend.hpp) draws the list in one call. Solid shapes sample the
// font atlas's white block, text samples glyphs, so one texture and one shader draw everything.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "render/font.hpp"

namespace ductile {

/// 8-bit RGBA colour.
struct Color {
  uint8_t r = 0, g = 0, b = 0, a = 255;
  uint32_t packed() const { return r | (g << 8) | (b << 16) | (static_cast<uint32_t>(a) << 24); }
  Color with_alpha(uint8_t alpha) const { return {r, g, b, alpha}; }
  bool operator==(const Color& o) const { return r == o.r && g == o.g && b == o.b && a == o.a; }
};
/// Linear blend of two colours, t in [0, 1].
Color mix(Color a, Color b, float t);

/// One vertex: position (px), atlas coordinates, colour.
struct DrawVertex {
  float x, y, u, v;
  uint32_t rgba;
};

/// A run of indices drawn with one texture and one clip rectangle.
struct DrawCommand {
  uint32_t texture = 0;  ///< 0: the font atlas; others registered with the backend
  uint32_t first_index = 0, count = 0;
  float clip[4] = {0, 0, 1e9f, 1e9f};  ///< px: x0, y0, x1, y1
};

/// Horizontal text alignment relative to the given position.
enum class Align { Left, Center, Right };

class DrawList {
public:
  /// `font` may be null: text is then skipped (and text_size() is zero).
  DrawList(int width, int height, const Font* font);

  int width() const { return width_; }
  int height() const { return height_; }
  const Font* font() const { return font_; }
  Color background{255, 255, 255, 255};

  void line(Eigen::Vector2f a, Eigen::Vector2f b, float width, Color c);
  /// Thick open polyline with mitred joins; `colors` per point (optional, else `c`).
  void polyline(const std::vector<Eigen::Vector2f>& pts, float width, Color c,
                const std::vector<Color>* colors = nullptr);
  void rect_filled(Eigen::Vector2f min, Eigen::Vector2f max, Color c);
  void rect(Eigen::Vector2f min, Eigen::Vector2f max, float width, Color c);
  void circle_filled(Eigen::Vector2f center, float radius, Color c, int segments = 24);
  /// Convex polygon (fan from the first point).
  void convex_filled(const std::vector<Eigen::Vector2f>& pts, Color c);
  /// Filled area between lo[i] and hi[i] over x[i] (a band), in pixels.
  void band(const std::vector<float>& x, const std::vector<float>& lo, const std::vector<float>& hi, Color c);
  /// Text with its top at pos.y; `scale` multiplies the font's pixel height.
  void text(Eigen::Vector2f pos, const std::string& s, Color c, float scale = 1.0f, Align align = Align::Left);
  /// Width and height of a text in pixels.
  Eigen::Vector2f text_size(const std::string& s, float scale = 1.0f) const;

  const std::vector<DrawVertex>& vertices() const { return vtx_; }
  const std::vector<uint32_t>& indices() const { return idx_; }
  /// Commands covering the indices in order; everything drawn through the shape functions above
  /// forms commands with texture 0 and no clip.
  std::vector<DrawCommand> commands() const;
  /// Raw triangles from elsewhere (a GUI library's output): first the vertices, whose base index
  /// is returned, then commands of indices relative to that base, each with a texture and clip.
  uint32_t add_raw_vertices(const DrawVertex* vertices, size_t n);
  void add_raw_command(const uint32_t* indices, size_t n, uint32_t base, uint32_t texture, const float clip[4]);
  void clear() {
    vtx_.clear();
    idx_.clear();
    raw_.clear();
  }

private:
  void quad(Eigen::Vector2f a, Eigen::Vector2f b, Eigen::Vector2f c, Eigen::Vector2f d, Color ca, Color cb, Color cc,
            Color cd);
  uint32_t vertex(Eigen::Vector2f p, uint32_t rgba);

  int width_, height_;
  const Font* font_;
  float wu_ = 0, wv_ = 0;  // white texel
  std::vector<DrawVertex> vtx_;
  std::vector<uint32_t> idx_;
  std::vector<DrawCommand> raw_;  ///< commands made by append_raw (the rest is texture 0, unclipped)
};

}  // namespace ductile
