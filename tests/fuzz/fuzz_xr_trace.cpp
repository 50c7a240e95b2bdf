// XR trace files (xr/xr_trace.hpp): a header line, then one message per line.
#include "fuzz_support.hpp"
#include "omnidp/xr/xr_message.hpp"
#include "omnidp/xr/xr_trace.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp;
  try {
    const auto trace = xr::parse_xr_trace(fuzz::as_text(data, size), "fuzz.xrtrace");
    for (size_t i = 1; i < trace.frames.size(); ++i)
      FUZZ_CHECK(trace.frames[i].t_ns >= trace.frames[i - 1].t_ns, "trace times decrease");
  } catch (const xr::XrError&) {
  }
  return 0;
}
