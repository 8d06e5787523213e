#include "render/draw_list.hpp"

#include <algorithm>
#include <cmath>

namespace ductile {

using Eigen::Vector2f;

Color mix(Color a, Color b, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  auto m = [t](uint8_t x, uint8_t y) { return static_cast<uint8_t>(std::lround(x + (y - x) * t)); };
  return {m(a.r, b.r), m(a.g, b.g), m(a.b, b.b), m(a.a, b.a)};
}

DrawList::DrawList(int width, int height, const Font* font) : width_(width), height_(height), font_(font) {
  if (font_) {
    wu_ = font_->white_u();
    wv_ = font_->white_v();
  }
}

uint32_t DrawList::vertex(Vector2f p, uint32_t rgba) {
  vtx_.push_back({p.x(), p.y(), wu_, wv_, rgba});
  return static_cast<uint32_t>(vtx_.size() - 1);
}

void DrawList::quad(Vector2f a, Vector2f b, Vector2f c, Vector2f d, Color ca, Color cb, Color cc, Color cd) {
  const uint32_t i = vertex(a, ca.packed());
  vertex(b, cb.packed());
  vertex(c, cc.packed());
  vertex(d, cd.packed());
  idx_.insert(idx_.end(), {i, i + 1, i + 2, i, i + 2, i + 3});
}

void DrawList::line(Vector2f a, Vector2f b, float width, Color c) { polyline({a, b}, width, c); }

void DrawList::polyline(const std::vector<Vector2f>& p, float width, Color c, const std::vector<Color>* colors) {
  const size_t n = p.size();
  if (n < 2) return;
  const float hw = 0.5f * width;
  // per-point offset along the mitre of the two adjacent segment normals
  std::vector<Vector2f> off(n);
  auto normal = [&](size_t i) {
    Vector2f d = p[i + 1] - p[i];
    const float len = d.norm();
    return len > 0 ? Vector2f(-d.y() / len, d.x() / len) : Vector2f(0, 0);
  };
  for (size_t i = 0; i < n; ++i) {
    const Vector2f na = i > 0 ? normal(i - 1) : normal(0);
    const Vector2f nb = i + 1 < n ? normal(i) : normal(n - 2);
    Vector2f m = na + nb;
    const float ml = m.norm();
    if (ml < 1e-6f) {
      off[i] = na * hw;
      continue;
    }
    m /= ml;
    const float cosang = std::max(0.25f, m.dot(nb));  // limit the mitre to 4 x the half width
    off[i] = m * (hw / cosang);
  }
  for (size_t i = 0; i + 1 < n; ++i) {
    const Color c0 = colors ? (*colors)[i] : c, c1 = colors ? (*colors)[i + 1] : c;
    quad(p[i] + off[i], p[i + 1] + off[i + 1], p[i + 1] - off[i + 1], p[i] - off[i], c0, c1, c1, c0);
  }
}

void DrawList::rect_filled(Vector2f a, Vector2f b, Color c) { quad(a, {b.x(), a.y()}, b, {a.x(), b.y()}, c, c, c, c); }

void DrawList::rect(Vector2f a, Vector2f b, float w, Color c) {
  polyline({a, {b.x(), a.y()}, b, {a.x(), b.y()}, a, {b.x(), a.y()}}, w, c);
}

void DrawList::circle_filled(Vector2f center, float r, Color c, int segments) {
  std::vector<Vector2f> pts(segments);
  for (int i = 0; i < segments; ++i) {
    const float a = 6.28318530718f * i / segments;
    pts[i] = center + r * Vector2f(std::cos(a), std::sin(a));
  }
  convex_filled(pts, c);
}

void DrawList::convex_filled(const std::vector<Vector2f>& p, Color c) {
  if (p.size() < 3) return;
  const uint32_t base = vertex(p[0], c.packed());
  for (size_t i = 1; i < p.size(); ++i) vertex(p[i], c.packed());
  for (uint32_t i = 1; i + 1 < p.size(); ++i) idx_.insert(idx_.end(), {base, base + i, base + i + 1});
}

void DrawList::band(const std::vector<float>& x, const std::vector<float>& lo, const std::vector<float>& hi, Color c) {
  for (size_t i = 0; i + 1 < x.size(); ++i)
    quad({x[i], hi[i]}, {x[i + 1], hi[i + 1]}, {x[i + 1], lo[i + 1]}, {x[i], lo[i]}, c, c, c, c);
}

Vector2f DrawList::text_size(const std::string& s, float scale) const {
  if (!font_) return {0, 0};
  float w = 0;
  for (char ch : s) w += font_->glyph(ch).advance;
  return {w * scale, font_->pixel_height() * scale};
}

void DrawList::text(Vector2f pos, const std::string& s, Color c, float scale, Align align) {
  if (!font_) return;
  const float width = text_size(s, scale).x();
  float x = pos.x() - (align == Align::Center ? 0.5f * width : align == Align::Right ? width : 0.0f);
  const float base = pos.y() + font_->ascent() * scale;
  const uint32_t rgba = c.packed();
  for (char ch : s) {
    const Font::Glyph& g = font_->glyph(ch);
    if (g.x1 > g.x0) {
      const float x0 = std::round(x + g.x0 * scale), y0 = std::round(base + g.y0 * scale);
      const float x1 = x0 + (g.x1 - g.x0) * scale, y1 = y0 + (g.y1 - g.y0) * scale;
      const uint32_t i = static_cast<uint32_t>(vtx_.size());
      vtx_.push_back({x0, y0, g.u0, g.v0, rgba});
      vtx_.push_back({x1, y0, g.u1, g.v0, rgba});
      vtx_.push_back({x1, y1, g.u1, g.v1, rgba});
      vtx_.push_back({x0, y1, g.u0, g.v1, rgba});
      idx_.insert(idx_.end(), {i, i + 1, i + 2, i, i + 2, i + 3});
    }
    x += g.advance * scale;
  }
}

uint32_t DrawList::add_raw_vertices(const DrawVertex* v, size_t n) {
  const uint32_t base = static_cast<uint32_t>(vtx_.size());
  vtx_.insert(vtx_.end(), v, v + n);
  return base;
}

void DrawList::add_raw_command(const uint32_t* ind, size_t n, uint32_t base, uint32_t texture, const float clip[4]) {
  DrawCommand cmd;
  cmd.texture = texture;
  cmd.first_index = static_cast<uint32_t>(idx_.size());
  cmd.count = static_cast<uint32_t>(n);
  for (int i = 0; i < 4; ++i) cmd.clip[i] = clip[i];
  for (size_t i = 0; i < n; ++i) idx_.push_back(base + ind[i]);
  raw_.push_back(cmd);
}

std::vector<DrawCommand> DrawList::commands() const {
  // the gaps between raw commands are plain shapes: texture 0, no clip
  std::vector<DrawCommand> out;
  uint32_t at = 0;
  auto plain_until = [&](uint32_t end) {
    if (end > at) {
      DrawCommand c;
      c.first_index = at;
      c.count = end - at;
      out.push_back(c);
    }
  };
  for (const auto& r : raw_) {
    plain_until(r.first_index);
    out.push_back(r);
    at = r.first_index + r.count;
  }
  plain_until(static_cast<uint32_t>(idx_.size()));
  return out;
}

}  // namespace ductile
