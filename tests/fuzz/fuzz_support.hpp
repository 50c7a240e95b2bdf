#pragma once
// Shared by the fuzz_<parser> targets (tests/fuzz). Each target defines LLVMFuzzerTestOneInput:
// an input the parser refuses with its documented exception is fine; any other exception, a
// crash, a sanitizer report or a violated check (FUZZ_CHECK) is a finding.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>

#define FUZZ_CHECK(cond, what)                                                           \
  do {                                                                                   \
    if (!(cond)) {                                                                       \
      std::fprintf(stderr, "fuzz check failed: %s (%s:%d)\n", what, __FILE__, __LINE__); \
      std::abort();                                                                      \
    }                                                                                    \
  } while (0)

namespace omnidp::fuzz {

inline std::string_view as_text(const uint8_t* data, size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// A scratch directory of this process on tmpfs when there is one, emptied on each call.
inline std::filesystem::path scratch_dir(const char* name) {
  const std::filesystem::path base =
      std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
  const auto dir = base / (std::string("omnidp-") + name + "-" + std::to_string(::getpid()));
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir);
  return dir;
}

inline void write_bytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  FUZZ_CHECK(static_cast<bool>(f), "cannot write the scratch file");
}

/// Reads the input byte by byte: what the target derives from the input (sizes, options).
class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : rest_(data, size) {}
  uint8_t u8() {
    if (rest_.empty()) return 0;
    const uint8_t v = rest_[0];
    rest_ = rest_.subspan(1);
    return v;
  }
  uint16_t u16() { return static_cast<uint16_t>(u8() | (u8() << 8)); }
  uint32_t u32() { return static_cast<uint32_t>(u16()) | (static_cast<uint32_t>(u16()) << 16); }
  std::span<const uint8_t> rest() const { return rest_; }
  std::string_view text(size_t max) {
    const size_t n = std::min<size_t>(u8() % (max + 1), rest_.size());
    const std::string_view s(reinterpret_cast<const char*>(rest_.data()), n);
    rest_ = rest_.subspan(n);
    return s;
  }

 private:
  std::span<const uint8_t> rest_;
};

}  // namespace omnidp::fuzz
