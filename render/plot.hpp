// ductile — line plots with bands, axes, ticks, labels and a legend, into a DrawList.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "render/draw_list.hpp"

namespace ductile {

/// One line, optionally with a filled band lo..hi around it.
struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  std::vector<double> lo, hi;  ///< empty: no band
  Color color{31, 119, 180, 255};
  float width = 2.0f;  ///< px
  bool markers = false;
};

/// A horizontal reference line (e.g. a threshold).
struct PlotLine {
  double y = 0;
  std::string label;
  Color color{200, 60, 60, 255};
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  std::vector<PlotLine> hlines;
  double x_min = NAN, x_max = NAN, y_min = NAN, y_max = NAN;  ///< NAN: from the data
  bool legend = true;
  float text_scale = 1.0f;
};

/// Where a plot's data went: the data rectangle in pixels and the ranges it shows.
struct PlotArea {
  Eigen::Vector2f min{0, 0}, max{0, 0};  ///< px, the axes box
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  Eigen::Vector2f to_px(double x, double y) const;
};

/// Round tick positions covering [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 5);
/// Short tick label ("0.5", "2e+04" -> "20k").
std::string tick_label(double v, double step);

/// Draws the plot into the rectangle [min, max] (px) and returns its data area.
PlotArea draw_plot(DrawList& dl, const PlotSpec& spec, Eigen::Vector2f min, Eigen::Vector2f max);

}  // namespace ductile
