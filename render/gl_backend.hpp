// ductile — stage two of drawing: an OpenGL 3.3 core backend for DrawList.
//
// The same backend draws into the GLFW window and into the OSMesa offscreen buffer; it loads its
// GL entry points through the context's own lookup function, so it links no GL library itself.
#pragma once

#include <memory>
#include <string>

#include "render/draw_list.hpp"

namespace ductile {

/// Looks up a GL function by name in the current context (glfwGetProcAddress, OSMesaGetProcAddress).
using GlLoader = void* (*)(const char* name);

class GlBackend {
public:
  /// Needs a current OpenGL 3.3 core context. Throws std::runtime_error naming what failed.
  GlBackend(GlLoader loader, const Font& font);
  ~GlBackend();
  GlBackend(const GlBackend&) = delete;
  GlBackend& operator=(const GlBackend&) = delete;

  /// Clears the framebuffer to the list's background and draws the list at width x height px.
  void render(const DrawList& list, int framebuffer_width, int framebuffer_height);
  /// Registers an alpha texture (w x h, one byte per texel) and returns its DrawCommand id (>= 1).
  uint32_t add_alpha_texture(int width, int height, const unsigned char* texels);
  /// Reads the framebuffer (rows top to bottom, RGBA) after drawing; for window screenshots.
  std::vector<unsigned char> read_pixels(int width, int height);
  /// Blocks until drawing has finished.
  void finish();
  /// GL_VERSION and GL_RENDERER of the context.
  std::string description() const;

  struct Impl;  ///< the loaded entry points and GL objects (gl_backend.cpp)

private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ductile
