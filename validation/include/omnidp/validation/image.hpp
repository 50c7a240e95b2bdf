#pragma once
// A small RGB canvas and a PNG writer (zlib), enough for episode previews.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace omnidp::validation {

struct Rgb {
  uint8_t r = 0, g = 0, b = 0;
};

struct Image {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;  // row-major, 3 bytes per pixel

  Image(int w, int h, Rgb background = {255, 255, 255});
  void set(int x, int y, Rgb c);  // ignores pixels outside
  Rgb at(int x, int y) const;
  void line(double x0, double y0, double x1, double y1, Rgb c);
  void dot(double x, double y, int radius, Rgb c);
  void rect(int x0, int y0, int x1, int y1, Rgb c);  // outline
};

/// A TrueType font for labels (FreeType), DejaVu Sans from Debian's fonts-dejavu-core by default.
/// A font that cannot be loaded draws nothing (ok() says so): a picture without labels, not none.
class Font {
 public:
  static constexpr const char* kDefaultPath = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  explicit Font(const std::filesystem::path& ttf = kDefaultPath);
  ~Font();
  Font(const Font&) = delete;
  Font& operator=(const Font&) = delete;
  bool ok() const;
  const std::string& error() const;  // why it is not ok
  /// Draws `text` (ASCII and Latin-1) with its baseline at y, `px` pixels high, anti-aliased.
  /// Returns the advance [px].
  int draw(Image& image, int x, int y, std::string_view text, int px, Rgb colour) const;
  int width(std::string_view text, int px) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Writes an 8-bit RGB PNG. Throws std::runtime_error naming the file on failure.
void write_png(const Image& image, const std::filesystem::path& path);
/// The PNG bytes (for tests).
std::vector<uint8_t> encode_png(const Image& image);

}  // namespace omnidp::validation
