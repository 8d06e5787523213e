// ductile — frame dumps of wire episodes (render, eval --frames, train --frames-every).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/task/env.hpp"
#include "render/offscreen.hpp"
#include "render/scene.hpp"

namespace ductile {

/// Parses WIDTHxHEIGHT, refusing zero, negative and oversized images. Throws InputError.
std::pair<int, int> parse_size(const std::string& s);
/// Loads the given font, or assets/fonts/DejaVuSans.ttf. Throws InputError.
Font load_font(const std::string& given);

/// Renders frames of one environment's episode into DIR/frame_000000.png, ...
class FrameDumper {
public:
  /// Throws InputError for a bad directory or font.
  FrameDumper(const std::string& dir, int width, int height, const std::string& font_path, Eigen::MatrixXd goal_wire);
  /// Draws the environment's current state.
  void frame(const WireEnv& env, const StepResult* last, double action);
  /// Records L for the distance panel (call once per step).
  void record(double distance) { history_.push_back(distance); }
  void new_episode() { history_.clear(); }
  /// Waits for the PNG writer; throws std::runtime_error on a write error.
  int finish();
  ColorBy color_by = ColorBy::Plastic;

private:
  std::string dir_;
  int w_, h_, count_ = 0;
  Font font_;
  Eigen::MatrixXd goal_wire_;
  std::vector<double> history_;
  std::unique_ptr<OffscreenRenderer> renderer_;
  std::unique_ptr<PngWriter> writer_;
};

}  // namespace ductile
