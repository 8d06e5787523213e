#include "render/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace ductile {

using Eigen::Vector2f;

namespace {
const Color kAxis{60, 60, 60, 255}, kGrid{225, 225, 225, 255}, kText{30, 30, 30, 255};
}

Vector2f PlotArea::to_px(double x, double y) const {
  const double fx = (x - x0) / (x1 - x0), fy = (y - y0) / (y1 - y0);
  return {static_cast<float>(min.x() + fx * (max.x() - min.x())),
          static_cast<float>(max.y() - fy * (max.y() - min.y()))};
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double f = raw / mag;
  const double step = (f < 1.5 ? 1 : f < 3 ? 2 : f < 7 ? 5 : 10) * mag;
  std::vector<double> t;
  if (!std::isfinite(step) || !(step > 0)) return {lo};
  const double first = std::ceil(lo / step - 1e-9);
  // by index, not by adding: a step below the values' precision would never advance
  for (int k = 0; k <= 4 * std::max(1, target) + 2; ++k) {
    const double v = (first + k) * step;
    if (v > hi + 1e-9 * step) break;
    if (!t.empty() && v <= t.back()) break;
    t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  }
  return t.empty() ? std::vector<double>{lo} : t;
}

std::string tick_label(double v, double step) {
  char buf[32];
  const double a = std::abs(v);
  if (a >= 1e6 && std::fmod(a, 1e5) == 0)
    std::snprintf(buf, sizeof buf, "%gM", v / 1e6);
  else if (a >= 1e4 && std::fmod(a, 100) == 0)
    std::snprintf(buf, sizeof buf, "%gk", v / 1e3);
  else {
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    std::snprintf(buf, sizeof buf, "%.*f", std::min(decimals, 6), v);
  }
  return buf;
}

PlotArea draw_plot(DrawList& dl, const PlotSpec& spec, Vector2f min, Vector2f max) {
  const float s = spec.text_scale;
  const float th = dl.font() ? dl.font()->pixel_height() * s : 12.0f;
  // data ranges
  double x0 = spec.x_min, x1 = spec.x_max, y0 = spec.y_min, y1 = spec.y_max;
  double dx0 = INFINITY, dx1 = -INFINITY, dy0 = INFINITY, dy1 = -INFINITY;
  for (const auto& se : spec.series)
    for (size_t i = 0; i < se.x.size(); ++i) {
      if (!std::isfinite(se.x[i]) || !std::isfinite(se.y[i])) continue;
      dx0 = std::min(dx0, se.x[i]);
      dx1 = std::max(dx1, se.x[i]);
      const double lo = se.lo.empty() ? se.y[i] : se.lo[i], hi = se.hi.empty() ? se.y[i] : se.hi[i];
      dy0 = std::min({dy0, se.y[i], lo});
      dy1 = std::max({dy1, se.y[i], hi});
    }
  for (const auto& h : spec.hlines) {
    dy0 = std::min(dy0, h.y);
    dy1 = std::max(dy1, h.y);
  }
  if (!std::isfinite(dx0)) dx0 = 0, dx1 = 1;
  if (!std::isfinite(dy0)) dy0 = 0, dy1 = 1;
  if (std::isnan(x0)) x0 = dx0;
  if (std::isnan(x1)) x1 = dx1;
  if (std::isnan(y0)) y0 = dy0 - 0.05 * (dy1 - dy0);
  if (std::isnan(y1)) y1 = dy1 + 0.05 * (dy1 - dy0);
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y0 -= 0.5, y1 += 0.5;

  // layout: title on top, y label on the left, tick labels, x label at the bottom
  const auto yt = nice_ticks(y0, y1, 5), xt = nice_ticks(x0, x1, 6);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : 1, xstep = xt.size() > 1 ? xt[1] - xt[0] : 1;
  float ytw = 0;
  for (double v : yt) ytw = std::max(ytw, dl.text_size(tick_label(v, ystep), s).x());
  PlotArea a;
  a.min = {min.x() + ytw + 14, min.y() + (spec.title.empty() && spec.y_label.empty() ? 6 : th + 10)};
  a.max = {max.x() - 8, max.y() - th - 8 - (spec.x_label.empty() ? 0 : th + 4)};
  a.x0 = x0;
  a.x1 = x1;
  a.y0 = y0;
  a.y1 = y1;

  // grid and ticks
  for (double v : yt) {
    if (v < y0 || v > y1) continue;
    const Vector2f p = a.to_px(x0, v);
    dl.line({a.min.x(), p.y()}, {a.max.x(), p.y()}, 1, kGrid);
    dl.line({a.min.x() - 4, p.y()}, {a.min.x(), p.y()}, 1, kAxis);
    dl.text({a.min.x() - 7, p.y() - 0.5f * th}, tick_label(v, ystep), kText, s, Align::Right);
  }
  for (double v : xt) {
    if (v < x0 || v > x1) continue;
    const Vector2f p = a.to_px(v, y0);
    dl.line({p.x(), a.min.y()}, {p.x(), a.max.y()}, 1, kGrid);
    dl.line({p.x(), a.max.y()}, {p.x(), a.max.y() + 4}, 1, kAxis);
    dl.text({p.x(), a.max.y() + 6}, tick_label(v, xstep), kText, s, Align::Center);
  }
  // bands, then lines, then reference lines
  auto clampy = [&](double v) { return std::clamp(v, y0, y1); };
  for (const auto& se : spec.series) {
    if (se.lo.empty() || se.hi.empty()) continue;
    std::vector<float> px, lo, hi;
    for (size_t i = 0; i < se.x.size(); ++i) {
      px.push_back(a.to_px(se.x[i], 0).x());
      lo.push_back(a.to_px(0, clampy(se.lo[i])).y());
      hi.push_back(a.to_px(0, clampy(se.hi[i])).y());
    }
    dl.band(px, lo, hi, se.color.with_alpha(60));
  }
  for (const auto& se : spec.series) {
    std::vector<Vector2f> pts;
    for (size_t i = 0; i < se.x.size(); ++i)
      if (std::isfinite(se.y[i])) pts.push_back(a.to_px(se.x[i], clampy(se.y[i])));
    dl.polyline(pts, se.width, se.color);
    if (se.markers)
      for (const auto& p : pts) dl.circle_filled(p, se.width + 1.5f, se.color, 12);
  }
  for (const auto& h : spec.hlines) {
    if (h.y < y0 || h.y > y1) continue;
    const Vector2f p = a.to_px(x0, h.y);
    for (float x = a.min.x(); x < a.max.x(); x += 10)
      dl.line({x, p.y()}, {std::min(x + 6, a.max.x()), p.y()}, 1.5f, h.color);
    if (!h.label.empty()) dl.text({a.max.x() - 4, p.y() - th - 1}, h.label, h.color, s, Align::Right);
  }
  // axes box, title, labels
  dl.rect(a.min, a.max, 1, kAxis);
  if (!spec.title.empty()) dl.text({0.5f * (a.min.x() + a.max.x()), min.y() + 3}, spec.title, kText, s, Align::Center);
  if (!spec.x_label.empty())
    dl.text({0.5f * (a.min.x() + a.max.x()), a.max.y() + th + 10}, spec.x_label, kText, s, Align::Center);
  // the font path draws horizontal text only: the y label sits above the axis, left of the title
  if (!spec.y_label.empty()) dl.text({min.x() + 2, min.y() + 3}, spec.y_label, kText, s);
  // legend
  if (spec.legend) {
    float lw = 0;
    int rows = 0;
    for (const auto& se : spec.series)
      if (!se.label.empty()) {
        lw = std::max(lw, dl.text_size(se.label, s).x());
        ++rows;
      }
    if (rows > 0) {
      const Vector2f lmin{a.max.x() - lw - 40, a.min.y() + 6};
      const Vector2f lmax{a.max.x() - 6, lmin.y() + rows * (th + 4) + 6};
      dl.rect_filled(lmin, lmax, Color{255, 255, 255, 230});
      dl.rect(lmin, lmax, 1, kGrid);
      float y = lmin.y() + 4;
      for (const auto& se : spec.series) {
        if (se.label.empty()) continue;
        dl.line({lmin.x() + 6, y + 0.5f * th}, {lmin.x() + 26, y + 0.5f * th}, 3, se.color);
        dl.text({lmin.x() + 30, y}, se.label, kText, s);
        y += th + 4;
      }
    }
  }
  return a;
}

}  // namespace ductile
