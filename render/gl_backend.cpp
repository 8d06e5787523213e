#include "render/gl_backend.hpp"

#include <GL/glcorearb.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace ductile {

// the GL 3.3 core entry points the backend uses
#define DUCTILE_GL_FUNCTIONS(X)                                                                                       \
  X(PFNGLVIEWPORTPROC, Viewport)                                                                                      \
  X(PFNGLCLEARCOLORPROC, ClearColor) X(PFNGLCLEARPROC, Clear) X(PFNGLENABLEPROC, Enable) X(PFNGLDISABLEPROC, Disable) \
      X(PFNGLBLENDFUNCSEPARATEPROC, BlendFuncSeparate) X(PFNGLBLENDEQUATIONPROC, BlendEquation)                       \
          X(PFNGLCREATESHADERPROC, CreateShader) X(PFNGLSHADERSOURCEPROC, ShaderSource)                               \
              X(PFNGLCOMPILESHADERPROC, CompileShader) X(PFNGLGETSHADERIVPROC, GetShaderiv) X(                        \
                  PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog) X(PFNGLCREATEPROGRAMPROC, CreateProgram)               \
                  X(PFNGLATTACHSHADERPROC, AttachShader) X(PFNGLLINKPROGRAMPROC, LinkProgram) X(                      \
                      PFNGLGETPROGRAMIVPROC, GetProgramiv) X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)           \
                      X(PFNGLDELETESHADERPROC, DeleteShader) X(PFNGLDELETEPROGRAMPROC, DeleteProgram) X(              \
                          PFNGLUSEPROGRAMPROC, UseProgram) X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)         \
                          X(PFNGLUNIFORM2FPROC, Uniform2f) X(PFNGLUNIFORM1IPROC, Uniform1i) X(                        \
                              PFNGLGENVERTEXARRAYSPROC, GenVertexArrays) X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray) \
                              X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays) X(PFNGLGENBUFFERSPROC, GenBuffers)   \
                                  X(PFNGLBINDBUFFERPROC, BindBuffer) X(PFNGLBUFFERDATAPROC, BufferData) X(            \
                                      PFNGLDELETEBUFFERSPROC, DeleteBuffers) X(PFNGLVERTEXATTRIBPOINTERPROC,          \
                                                                               VertexAttribPointer)                   \
                                      X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray) X(                 \
                                          PFNGLGENTEXTURESPROC, GenTextures) X(PFNGLBINDTEXTUREPROC, BindTexture)     \
                                          X(PFNGLTEXIMAGE2DPROC, TexImage2D) X(PFNGLTEXPARAMETERIPROC, TexParameteri) \
                                              X(PFNGLDELETETEXTURESPROC, DeleteTextures)                              \
                                                  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                            \
                                                      X(PFNGLPIXELSTOREIPROC, PixelStorei)                            \
                                                          X(PFNGLDRAWELEMENTSPROC, DrawElements)                      \
                                                              X(PFNGLFINISHPROC, Finish)                              \
                                                                  X(PFNGLGETSTRINGPROC, GetString)                    \
                                                                      X(PFNGLGETERRORPROC, GetError)                  \
                                                                          X(PFNGLSCISSORPROC, Scissor)                \
                                                                              X(PFNGLREADPIXELSPROC, ReadPixels)

struct GlBackend::Impl {
#define DUCTILE_DECLARE(type, name) type name = nullptr;
  DUCTILE_GL_FUNCTIONS(DUCTILE_DECLARE)
#undef DUCTILE_DECLARE
  GLuint program = 0, vao = 0, vbo = 0, ibo = 0, texture = 0;
  std::vector<GLuint> extra_textures;  ///< ids 1, 2, ... of DrawCommand::texture
  GLint u_size = -1, u_atlas = -1;
};

namespace {

const char* kVertexShader = R"(#version 330 core
layout(location = 0) in vec2 position;
layout(location = 1) in vec2 uv;
layout(location = 2) in vec4 color;
uniform vec2 viewport;
out vec2 frag_uv;
out vec4 frag_color;
void main() {
  frag_uv = uv;
  frag_color = color;
  gl_Position = vec4(2.0 * position.x / viewport.x - 1.0, 1.0 - 2.0 * position.y / viewport.y, 0.0, 1.0);
}
)";

const char* kFragmentShader = R"(#version 330 core
in vec2 frag_uv;
in vec4 frag_color;
uniform sampler2D atlas;
out vec4 out_color;
void main() { out_color = vec4(frag_color.rgb, frag_color.a * texture(atlas, frag_uv).r); }
)";

GLuint upload_alpha(GlBackend::Impl& g, int w, int h, const unsigned char* texels) {
  GLuint t = 0;
  g.GenTextures(1, &t);
  g.BindTexture(GL_TEXTURE_2D, t);
  g.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
  g.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, w, h, 0, GL_RED, GL_UNSIGNED_BYTE, texels);
  g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  g.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  return t;
}

}  // namespace

uint32_t GlBackend::add_alpha_texture(int w, int h, const unsigned char* texels) {
  impl_->extra_textures.push_back(upload_alpha(*impl_, w, h, texels));
  return static_cast<uint32_t>(impl_->extra_textures.size());
}

GlBackend::GlBackend(GlLoader loader, const Font& font) : impl_(std::make_unique<Impl>()) {
  Impl& g = *impl_;
#define DUCTILE_LOAD(type, name)                       \
  g.name = reinterpret_cast<type>(loader("gl" #name)); \
  if (!g.name) throw std::runtime_error("OpenGL function gl" #name " is not available");
  DUCTILE_GL_FUNCTIONS(DUCTILE_LOAD)
#undef DUCTILE_LOAD
  auto compile = [&](GLenum type, const char* src) {
    const GLuint s = g.CreateShader(type);
    g.ShaderSource(s, 1, &src, nullptr);
    g.CompileShader(s);
    GLint ok = 0;
    g.GetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
      char log[1024];
      g.GetShaderInfoLog(s, sizeof log, nullptr, log);
      throw std::runtime_error(std::string("shader compilation failed: ") + log);
    }
    return s;
  };
  const GLuint vs = compile(GL_VERTEX_SHADER, kVertexShader), fs = compile(GL_FRAGMENT_SHADER, kFragmentShader);
  g.program = g.CreateProgram();
  g.AttachShader(g.program, vs);
  g.AttachShader(g.program, fs);
  g.LinkProgram(g.program);
  g.DeleteShader(vs);
  g.DeleteShader(fs);
  GLint linked = 0;
  g.GetProgramiv(g.program, GL_LINK_STATUS, &linked);
  if (!linked) throw std::runtime_error("shader program did not link");
  g.u_size = g.GetUniformLocation(g.program, "viewport");
  g.u_atlas = g.GetUniformLocation(g.program, "atlas");

  g.GenVertexArrays(1, &g.vao);
  g.BindVertexArray(g.vao);
  g.GenBuffers(1, &g.vbo);
  g.GenBuffers(1, &g.ibo);
  g.BindBuffer(GL_ARRAY_BUFFER, g.vbo);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  const GLsizei stride = sizeof(DrawVertex);
  g.EnableVertexAttribArray(0);
  g.VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(DrawVertex, x)));
  g.EnableVertexAttribArray(1);
  g.VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(offsetof(DrawVertex, u)));
  g.EnableVertexAttribArray(2);
  g.VertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, stride, reinterpret_cast<void*>(offsetof(DrawVertex, rgba)));
  g.BindVertexArray(0);

  g.texture = upload_alpha(g, font.atlas_width(), font.atlas_height(), font.atlas().data());
  if (g.GetError() != GL_NO_ERROR) throw std::runtime_error("OpenGL error while setting up the renderer");
}

GlBackend::~GlBackend() {
  Impl& g = *impl_;
  if (g.DeleteTextures) {
    g.DeleteTextures(1, &g.texture);
    if (!g.extra_textures.empty())
      g.DeleteTextures(static_cast<GLsizei>(g.extra_textures.size()), g.extra_textures.data());
  }
  if (g.DeleteBuffers) {
    g.DeleteBuffers(1, &g.vbo);
    g.DeleteBuffers(1, &g.ibo);
  }
  if (g.DeleteVertexArrays) g.DeleteVertexArrays(1, &g.vao);
  if (g.DeleteProgram) g.DeleteProgram(g.program);
}

void GlBackend::render(const DrawList& list, int w, int h) {
  Impl& g = *impl_;
  g.Viewport(0, 0, w, h);
  const Color bg = list.background;
  g.ClearColor(bg.r / 255.0f, bg.g / 255.0f, bg.b / 255.0f, bg.a / 255.0f);
  g.Clear(GL_COLOR_BUFFER_BIT);
  if (list.indices().empty()) return;
  g.Enable(GL_BLEND);
  g.BlendEquation(GL_FUNC_ADD);
  g.BlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
  g.Disable(GL_DEPTH_TEST);
  g.Disable(GL_CULL_FACE);
  g.UseProgram(g.program);
  g.Uniform2f(g.u_size, static_cast<float>(list.width()), static_cast<float>(list.height()));
  g.Uniform1i(g.u_atlas, 0);
  g.ActiveTexture(GL_TEXTURE0);
  g.BindTexture(GL_TEXTURE_2D, g.texture);
  g.BindVertexArray(g.vao);
  g.BindBuffer(GL_ARRAY_BUFFER, g.vbo);
  g.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.vertices().size() * sizeof(DrawVertex)),
               list.vertices().data(), GL_STREAM_DRAW);
  g.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
  g.BufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(list.indices().size() * sizeof(uint32_t)),
               list.indices().data(), GL_STREAM_DRAW);
  g.Enable(GL_SCISSOR_TEST);
  for (const DrawCommand& c : list.commands()) {
    if (c.count == 0) continue;
    const GLuint tex =
        c.texture == 0 || c.texture > g.extra_textures.size() ? g.texture : g.extra_textures[c.texture - 1];
    g.BindTexture(GL_TEXTURE_2D, tex);
    // scissor in framebuffer pixels, origin bottom left
    const float sx = static_cast<float>(w) / list.width(), sy = static_cast<float>(h) / list.height();
    const int x0 = std::max(0, static_cast<int>(c.clip[0] * sx)), y0 = std::max(0, static_cast<int>(c.clip[1] * sy));
    const int x1 = std::min(w, static_cast<int>(c.clip[2] * sx + 0.999f)),
              y1 = std::min(h, static_cast<int>(c.clip[3] * sy + 0.999f));
    if (x1 <= x0 || y1 <= y0) continue;
    g.Scissor(x0, h - y1, x1 - x0, y1 - y0);
    g.DrawElements(GL_TRIANGLES, static_cast<GLsizei>(c.count), GL_UNSIGNED_INT,
                   reinterpret_cast<void*>(static_cast<uintptr_t>(c.first_index) * sizeof(uint32_t)));
  }
  g.Disable(GL_SCISSOR_TEST);
  g.BindVertexArray(0);
}

void GlBackend::finish() { impl_->Finish(); }

std::vector<unsigned char> GlBackend::read_pixels(int w, int h) {
  std::vector<unsigned char> px(static_cast<size_t>(w) * h * 4), out(px.size());
  impl_->PixelStorei(GL_PACK_ALIGNMENT, 1);
  impl_->ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, px.data());
  for (int y = 0; y < h; ++y)
    std::copy_n(&px[static_cast<size_t>(h - 1 - y) * w * 4], w * 4, &out[static_cast<size_t>(y) * w * 4]);
  return out;
}

std::string GlBackend::description() const {
  const auto* v = impl_->GetString(GL_VERSION);
  const auto* r = impl_->GetString(GL_RENDERER);
  return std::string(v ? reinterpret_cast<const char*>(v) : "?") + " / " + (r ? reinterpret_cast<const char*>(r) : "?");
}

}  // namespace ductile
