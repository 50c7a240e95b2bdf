// The HTTP request header the WebXR server reads (xr/http_request.hpp).
#include "fuzz_support.hpp"
#include "omnidp/xr/http_request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp::xr;
  const auto text = omnidp::fuzz::as_text(data, size);
  const size_t head = http::header_size(text);
  if (head == 0) return 0;
  try {
    const auto r = http::parse_request(text.substr(0, head));
    FUZZ_CHECK(!r.method.empty() && !r.target.empty() && r.target[0] == '/',
               "an accepted request line is empty");
    FUZZ_CHECK(r.path.size() <= r.target.size(), "path longer than the target");
    for (const auto& [name, value] : r.headers) {
      FUZZ_CHECK(!name.empty(), "an empty header name");
      for (char c : name)
        FUZZ_CHECK(c > 0x20 && c < 0x7f && !(c >= 'A' && c <= 'Z'),
                   "a header name with blanks or capitals");
      for (char c : value) FUZZ_CHECK(c != '\r' && c != '\n', "a header value with a line break");
    }
    (void)http::query_param(r.target, "token");
  } catch (const http::HttpError& e) {
    const std::string_view status = e.status();
    FUZZ_CHECK(status.size() > 4 && (status[0] == '4' || status[0] == '5'),
               "a refusal without a 4xx/5xx status");
  }
  return 0;
}
