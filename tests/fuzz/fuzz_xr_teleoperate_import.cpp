// xr_teleoperate's data.json (converters/import.hpp): an episode directory holding the input as
// its data.json, imported into a scratch directory.
#include "fuzz_support.hpp"
#include "omnidp/converters/import.hpp"
#include "omnidp/dataset/errors.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  static const auto dir = fuzz::scratch_dir("import");
  const auto in = dir / "episode_0001", out = dir / "out";
  std::error_code ec;
  std::filesystem::remove_all(out, ec);
  std::filesystem::create_directories(in);
  fuzz::write_bytes(in / "data.json", data, size);
  try {
    const auto r = converters::import_xr_teleoperate(in, out);
    FUZZ_CHECK(r.frames > 0 && std::filesystem::exists(r.episode),
               "an import succeeded without an episode");
  } catch (const std::runtime_error&) {  // names data.json, the frame and the field
  }
  return 0;
}
