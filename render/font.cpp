#include "render/font.hpp"

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <unistd.h>

#include <stb/stb_truetype.h>

namespace ductile {

Font Font::load(const std::string& path, float pixel_height) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read font file '" + path + "'");
  const std::vector<unsigned char> ttf((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  stbtt_fontinfo info;
  const int offset = ttf.size() < 12 ? -1 : stbtt_GetFontOffsetForIndex(ttf.data(), 0);
  if (offset < 0 || !stbtt_InitFont(&info, ttf.data(), offset))
    throw std::runtime_error("'" + path + "' is not a TrueType font");
  Font f;
  f.height_ = pixel_height;
  f.w_ = 512;
  f.h_ = 256;
  f.atlas_.assign(static_cast<size_t>(f.w_) * f.h_, 0);
  stbtt_bakedchar baked[96];
  // the last 4 rows are kept for the white block
  const int rows = stbtt_BakeFontBitmap(ttf.data(), 0, pixel_height, f.atlas_.data(), f.w_, f.h_ - 4, 32, 96, baked);
  if (rows == 0) throw std::runtime_error("font '" + path + "' has no printable ASCII glyphs");
  for (int y = f.h_ - 4; y < f.h_; ++y)
    for (int x = 0; x < 4; ++x) f.atlas_[static_cast<size_t>(y) * f.w_ + x] = 255;
  f.white_u_ = 2.0f / f.w_;
  f.white_v_ = (f.h_ - 2.0f) / f.h_;
  int ascent, descent, gap;
  stbtt_GetFontVMetrics(&info, &ascent, &descent, &gap);
  f.ascent_ = ascent * stbtt_ScaleForPixelHeight(&info, pixel_height);
  for (int i = 0; i < 96; ++i) {
    const stbtt_bakedchar& b = baked[i];
    f.glyphs_[i] = {b.xoff,
                    b.yoff,
                    b.xoff + (b.x1 - b.x0),
                    b.yoff + (b.y1 - b.y0),
                    b.x0 / static_cast<float>(f.w_),
                    b.y0 / static_cast<float>(f.h_),
                    b.x1 / static_cast<float>(f.w_),
                    b.y1 / static_cast<float>(f.h_),
                    b.xadvance};
  }
  return f;
}

const Font::Glyph& Font::glyph(char c) const {
  const int i = static_cast<unsigned char>(c) - 32;
  return glyphs_[(i >= 0 && i < 96) ? i : ('?' - 32)];
}

std::string find_asset(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("DUCTILE_ASSETS")) roots.emplace_back(env);
#ifdef DUCTILE_SOURCE_DIR
  roots.emplace_back(fs::path(DUCTILE_SOURCE_DIR) / "assets");
#endif
  char exe[4096];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    roots.push_back(fs::path(exe).parent_path() / "assets");
    roots.push_back(fs::path(exe).parent_path().parent_path() / "assets");
    roots.push_back(fs::path(exe).parent_path().parent_path() / "share" / "ductile" / "assets");
  }
  std::error_code ec;
  for (const auto& r : roots)
    if (fs::is_regular_file(r / relative, ec)) return (r / relative).string();
  return "";
}

}  // namespace ductile
