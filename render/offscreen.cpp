#include "render/offscreen.hpp"

#include <GL/osmesa.h>

#include <algorithm>
#include <stdexcept>

#include "core/util/io.hpp"

#include <stb/stb_image_write.h>

namespace ductile {

namespace {
void* osmesa_lookup(const char* name) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); }
}  // namespace

int max_offscreen_size() { return 8192; }

OffscreenRenderer::OffscreenRenderer(int width, int height, const Font& font) {
  if (width <= 0 || height <= 0 || width > max_offscreen_size() || height > max_offscreen_size())
    throw std::invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                                " is outside 1x1 .. " + std::to_string(max_offscreen_size()) + "x" +
                                std::to_string(max_offscreen_size()));
  const int attribs[] = {OSMESA_FORMAT,
                         OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,
                         0,
                         OSMESA_STENCIL_BITS,
                         0,
                         OSMESA_PROFILE,
                         OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION,
                         3,
                         OSMESA_CONTEXT_MINOR_VERSION,
                         3,
                         0};
  OSMesaContext ctx = OSMesaCreateContextAttribs(attribs, nullptr);
  if (!ctx) throw std::runtime_error("OSMesa could not create an OpenGL 3.3 core context");
  ctx_ = ctx;
  image_.width = width;
  image_.height = height;
  image_.rgba.assign(static_cast<size_t>(width) * height * 4, 0);
  if (!OSMesaMakeCurrent(ctx, image_.rgba.data(), GL_UNSIGNED_BYTE, width, height)) {
    OSMesaDestroyContext(ctx);
    throw std::runtime_error("OSMesa could not make its context current");
  }
  OSMesaPixelStore(OSMESA_Y_UP, 0);  // rows top to bottom, as PNG wants them
  backend_ = std::make_unique<GlBackend>(&osmesa_lookup, font);
}

OffscreenRenderer::~OffscreenRenderer() {
  backend_.reset();
  if (ctx_) OSMesaDestroyContext(static_cast<OSMesaContext>(ctx_));
}

const Image& OffscreenRenderer::render(const DrawList& list) {
  OSMesaMakeCurrent(static_cast<OSMesaContext>(ctx_), image_.rgba.data(), GL_UNSIGNED_BYTE, image_.width,
                    image_.height);
  backend_->render(list, image_.width, image_.height);
  backend_->finish();
  return image_;
}

std::vector<uint8_t> encode_png(const Image& img) {
  // 3x faster than stb's default level 8 for files about 10 % larger; set once, thread-safely
  static const bool level_set = (stbi_write_png_compression_level = 4, true);
  (void)level_set;
  std::vector<uint8_t> out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* v = static_cast<std::vector<uint8_t>*>(ctx);
        v->insert(v->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &out, img.width, img.height, 4, img.rgba.data(), img.width * 4);
  return out;
}

PngWriter::PngWriter(unsigned threads, size_t max_queue) : max_queue_(max_queue) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  for (unsigned i = 0; i < threads; ++i) workers_.emplace_back([this] { run(); });
}

PngWriter::~PngWriter() {
  {
    std::unique_lock<std::mutex> lk(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  for (auto& w : workers_) w.join();
}

void PngWriter::write(const std::string& path, Image img) {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait(lk, [this] { return queue_.size() < max_queue_; });
  queue_.emplace_back(path, std::move(img));
  cv_.notify_all();
}

std::string PngWriter::finish() {
  std::unique_lock<std::mutex> lk(mu_);
  cv_.wait(lk, [this] { return queue_.empty() && busy_ == 0; });
  return error_;
}

void PngWriter::run() {
  for (;;) {
    std::pair<std::string, Image> job;
    {
      std::unique_lock<std::mutex> lk(mu_);
      cv_.wait(lk, [this] { return stop_ || !queue_.empty(); });
      if (queue_.empty()) return;
      job = std::move(queue_.front());
      queue_.pop_front();
      ++busy_;
    }
    cv_.notify_all();
    std::string err;
    try {
      const std::vector<uint8_t> png = encode_png(job.second);
      write_file_atomic(job.first, std::string(png.begin(), png.end()));
    } catch (const std::exception& e) {
      err = e.what();
    }
    {
      std::unique_lock<std::mutex> lk(mu_);
      --busy_;
      if (!err.empty() && error_.empty()) error_ = err;
    }
    cv_.notify_all();
  }
}

}  // namespace ductile
