#pragma once
// The HTTP/1.1 request header the WebXR server reads (RFC 9112), parsed strictly and without I/O.
// Only what a browser sends for a page or a WebSocket upgrade is accepted: a GET-style request
// line, token header names, no obsolete line folding, no control characters, no request body.

#include <cstddef>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

namespace omnidp::xr::http {

inline constexpr size_t kMaxHeaderBytes = 16384;  // request line + header fields + blank line
inline constexpr size_t kMaxHeaderFields = 100;

/// A request the server refuses; `status` is the answer to send ("400 Bad Request", ...).
class HttpError : public std::runtime_error {
 public:
  HttpError(const char* status, const std::string& what)
      : std::runtime_error(what), status_(status) {}
  const char* status() const { return status_; }

 private:
  const char* status_;
};

struct Request {
  std::string method;   // "GET"
  std::string target;   // "/ws?token=..."
  std::string path;     // the target up to '?'
  std::string version;  // "HTTP/1.1"
  std::map<std::string, std::string>
      headers;  // names lower-cased; values without surrounding blanks
};

/// Bytes of the header in `data` (the blank line included), or 0 while it is not complete.
size_t header_size(std::string_view data);

/// Parses a complete header (as header_size() delimits it). Throws HttpError: 400 for a
/// malformed request line, header field or a body, 414 for a target over 8 KiB, 431 for too many
/// fields or a header over kMaxHeaderBytes, 505 for a version other than HTTP/1.0 or 1.1.
Request parse_request(std::string_view header);

/// The value of `name` in the target's query ("" when absent); no percent-decoding.
std::string query_param(std::string_view target, std::string_view name);

}  // namespace omnidp::xr::http
