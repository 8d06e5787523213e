// ductile — headless rendering: an OSMesa context (Mesa's CPU rasteriser, no display, no GPU)
// driving the same GL backend as the window, and an asynchronous PNG writer.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "render/draw_list.hpp"
#include "render/gl_backend.hpp"

namespace ductile {

/// An RGBA image, rows top to bottom.
struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;  ///< width * height * 4
  const uint8_t* pixel(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

/// Largest width or height the offscreen renderer accepts.
int max_offscreen_size();

/// Offscreen renderer of draw lists. One per thread.
class OffscreenRenderer {
public:
  /// Throws std::invalid_argument for a bad size and std::runtime_error if OSMesa fails.
  OffscreenRenderer(int width, int height, const Font& font);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  /// Draws the list and returns the pixels (the list must have this renderer's size).
  const Image& render(const DrawList& list);
  int width() const { return image_.width; }
  int height() const { return image_.height; }
  std::string description() const { return backend_->description(); }
  GlBackend& backend() { return *backend_; }

private:
  void* ctx_ = nullptr;
  Image image_;
  std::unique_ptr<GlBackend> backend_;
};

/// Encodes PNG in memory (stb_image_write).
std::vector<uint8_t> encode_png(const Image& img);

/// Writes PNG files on a worker thread so that encoding does not hold up the simulation.
/// Files are written atomically (temporary name, then rename). Errors are collected.
class PngWriter {
public:
  /// `threads` encoders (0: one per core); at most `max_queue` images wait.
  explicit PngWriter(unsigned threads = 0, size_t max_queue = 8);
  ~PngWriter();  ///< waits for the queue
  /// Queues an image; blocks while the queue is full.
  void write(const std::string& path, Image img);
  /// Waits until every queued image is written; returns the first error ("" if none).
  std::string finish();

private:
  void run();
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::pair<std::string, Image>> queue_;
  size_t max_queue_, busy_ = 0;
  bool stop_ = false;
  std::string error_;
  std::vector<std::thread> workers_;
};

}  // namespace ductile
