#include "omnidp/validation/image.hpp"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace omnidp::validation {

Image::Image(int w, int h, Rgb bg) : width(w), height(h), rgb(static_cast<size_t>(w) * h * 3) {
  if (w <= 0 || h <= 0) throw std::invalid_argument("image size must be positive");
  for (size_t i = 0; i < rgb.size(); i += 3) {
    rgb[i] = bg.r;
    rgb[i + 1] = bg.g;
    rgb[i + 2] = bg.b;
  }
}

void Image::set(int x, int y, Rgb c) {
  if (x < 0 || y < 0 || x >= width || y >= height) return;
  uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  p[0] = c.r;
  p[1] = c.g;
  p[2] = c.b;
}

Rgb Image::at(int x, int y) const {
  const uint8_t* p = &rgb[(static_cast<size_t>(y) * width + x) * 3];
  return {p[0], p[1], p[2]};
}

void Image::line(double x0, double y0, double x1, double y1, Rgb c) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1)) return;
  const int n = static_cast<int>(std::ceil(std::max(std::abs(x1 - x0), std::abs(y1 - y0)))) + 1;
  if (n > 100000) return;
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    set(static_cast<int>(std::lround(x0 + t * (x1 - x0))),
        static_cast<int>(std::lround(y0 + t * (y1 - y0))), c);
  }
}

void Image::dot(double x, double y, int radius, Rgb c) {
  const int cx = static_cast<int>(std::lround(x)), cy = static_cast<int>(std::lround(y));
  for (int dy = -radius; dy <= radius; ++dy)
    for (int dx = -radius; dx <= radius; ++dx)
      if (dx * dx + dy * dy <= radius * radius) set(cx + dx, cy + dy, c);
}

void Image::rect(int x0, int y0, int x1, int y1, Rgb c) {
  line(x0, y0, x1, y0, c);
  line(x1, y0, x1, y1, c);
  line(x1, y1, x0, y1, c);
  line(x0, y1, x0, y0, c);
}

namespace {
void put_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<uint8_t>(v >> s));
}

void chunk(std::vector<uint8_t>& out, const char* type, const std::vector<uint8_t>& data) {
  put_u32(out, static_cast<uint32_t>(data.size()));
  const size_t start = out.size();
  out.insert(out.end(), type, type + 4);
  out.insert(out.end(), data.begin(), data.end());
  const uLong crc = crc32(0L, out.data() + start, static_cast<uInt>(out.size() - start));
  put_u32(out, static_cast<uint32_t>(crc));
}
}  // namespace

std::vector<uint8_t> encode_png(const Image& img) {
  std::vector<uint8_t> out = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::vector<uint8_t> ihdr;
  put_u32(ihdr, static_cast<uint32_t>(img.width));
  put_u32(ihdr, static_cast<uint32_t>(img.height));
  ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bit, RGB, deflate, no filter method, no interlace
  chunk(out, "IHDR", ihdr);
  // Scanlines, each with filter type 0.
  std::vector<uint8_t> raw;
  raw.reserve(static_cast<size_t>(img.height) * (img.width * 3 + 1));
  for (int y = 0; y < img.height; ++y) {
    raw.push_back(0);
    const uint8_t* row = &img.rgb[static_cast<size_t>(y) * img.width * 3];
    raw.insert(raw.end(), row, row + img.width * 3);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::vector<uint8_t> z(size);
  if (compress2(z.data(), &size, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw std::runtime_error("PNG: zlib compression failed");
  z.resize(size);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", {});
  return out;
}

struct Font::Impl {
  FT_Library lib = nullptr;
  FT_Face face = nullptr;
  std::string error;
};

Font::Font(const std::filesystem::path& ttf) : impl_(std::make_unique<Impl>()) {
  if (FT_Init_FreeType(&impl_->lib) != 0) {
    impl_->error = "FreeType could not start";
    return;
  }
  if (FT_New_Face(impl_->lib, ttf.c_str(), 0, &impl_->face) != 0) {
    impl_->face = nullptr;
    impl_->error = ttf.string() + ": cannot load the font (Debian: fonts-dejavu-core)";
  }
}

Font::~Font() {
  if (impl_->face) FT_Done_Face(impl_->face);
  if (impl_->lib) FT_Done_FreeType(impl_->lib);
}

bool Font::ok() const { return impl_->face != nullptr; }
const std::string& Font::error() const { return impl_->error; }

int Font::draw(Image& img, int x, int y, std::string_view text, int px, Rgb c) const {
  if (!ok()) return 0;
  FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(px));
  int pen = x;
  for (unsigned char ch : text) {
    if (FT_Load_Char(impl_->face, ch, FT_LOAD_RENDER) != 0) continue;
    const FT_GlyphSlot g = impl_->face->glyph;
    const FT_Bitmap& b = g->bitmap;
    for (unsigned r = 0; r < b.rows; ++r)
      for (unsigned col = 0; col < b.width; ++col) {
        const int a = b.buffer[r * static_cast<unsigned>(b.pitch) + col];
        if (a == 0) continue;
        const int X = pen + g->bitmap_left + static_cast<int>(col);
        const int Y = y - g->bitmap_top + static_cast<int>(r);
        if (X < 0 || Y < 0 || X >= img.width || Y >= img.height) continue;
        const Rgb under = img.at(X, Y);
        auto mix = [a](uint8_t fg, uint8_t bg) {
          return static_cast<uint8_t>((fg * a + bg * (255 - a)) / 255);
        };
        img.set(X, Y, {mix(c.r, under.r), mix(c.g, under.g), mix(c.b, under.b)});
      }
    pen += static_cast<int>(g->advance.x >> 6);
  }
  return pen - x;
}

int Font::width(std::string_view text, int px) const {
  if (!ok()) return 0;
  FT_Set_Pixel_Sizes(impl_->face, 0, static_cast<FT_UInt>(px));
  int w = 0;
  for (unsigned char ch : text)
    if (FT_Load_Char(impl_->face, ch, FT_LOAD_DEFAULT) == 0)
      w += static_cast<int>(impl_->face->glyph->advance.x >> 6);
  return w;
}

void write_png(const Image& image, const std::filesystem::path& path) {
  const auto bytes = encode_png(image);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw std::runtime_error(path.string() + ": cannot create the PNG");
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw std::runtime_error(path.string() + ": write failed (disk full?)");
}

}  // namespace omnidp::validation
