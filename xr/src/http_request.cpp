#include "omnidp/xr/http_request.hpp"

namespace omnidp::xr::http {
namespace {

constexpr size_t kMaxTargetBytes = 8192;

// RFC 9110 tchar.
bool is_tchar(char c) {
  if ((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9')) return true;
  return std::string_view("!#$%&'*+-.^_`|~").find(c) != std::string_view::npos;
}

bool is_token(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!is_tchar(c)) return false;
  return true;
}

// Visible ASCII (a request target has no blanks or controls; bytes >= 0x80 are not allowed either).
bool is_visible(std::string_view s) {
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u <= 0x20 || u >= 0x7f) return false;
  }
  return true;
}

std::string lower(std::string_view s) {
  std::string out(s);
  for (char& c : out)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return out;
}

std::string printable(std::string_view s) {
  std::string out;
  for (char c : s.substr(0, 60)) {
    const auto u = static_cast<unsigned char>(c);
    out += (u >= 0x20 && u < 0x7f) ? c : '?';
  }
  return out;
}

}  // namespace

size_t header_size(std::string_view data) {
  const size_t end = data.find("\r\n\r\n");
  return end == std::string_view::npos ? 0 : end + 4;
}

Request parse_request(std::string_view header) {
  if (header.size() > kMaxHeaderBytes)
    throw HttpError("431 Request Header Fields Too Large", "HTTP request header over 16 KiB");
  if (header.size() < 4 || header.substr(header.size() - 4) != "\r\n\r\n")
    throw HttpError("400 Bad Request", "HTTP request header does not end with a blank line");
  const std::string_view body = header.substr(0, header.size() - 2);  // each line ends with CRLF
  size_t line_end = body.find("\r\n");
  const std::string_view line = body.substr(0, line_end);
  Request r;
  const size_t sp1 = line.find(' ');
  const size_t sp2 = sp1 == std::string_view::npos ? sp1 : line.find(' ', sp1 + 1);
  if (sp1 == std::string_view::npos || sp2 == std::string_view::npos ||
      line.find(' ', sp2 + 1) != std::string_view::npos)
    throw HttpError("400 Bad Request", "malformed HTTP request line \"" + printable(line) + "\"");
  const std::string_view method = line.substr(0, sp1), target = line.substr(sp1 + 1, sp2 - sp1 - 1),
                         version = line.substr(sp2 + 1);
  if (!is_token(method))
    throw HttpError("400 Bad Request", "malformed HTTP method \"" + printable(method) + "\"");
  if (target.size() > kMaxTargetBytes)
    throw HttpError("414 URI Too Long", "HTTP request target over 8 KiB");
  if (target.empty() || target[0] != '/' || !is_visible(target))
    throw HttpError("400 Bad Request",
                    "malformed HTTP request target \"" + printable(target) + "\"");
  if (version.size() != 8 || version.substr(0, 5) != "HTTP/" || version[6] != '.' ||
      version[5] < '0' || version[5] > '9' || version[7] < '0' || version[7] > '9')
    throw HttpError("400 Bad Request", "malformed HTTP version \"" + printable(version) + "\"");
  if (version != "HTTP/1.1" && version != "HTTP/1.0")
    throw HttpError("505 HTTP Version Not Supported",
                    "HTTP version " + printable(version) + " (1.1 only)");
  r.method = method;
  r.target = target;
  r.path = target.substr(0, target.find('?'));
  r.version = version;

  size_t pos = line_end + 2;
  size_t fields = 0;
  while (pos < body.size()) {
    const size_t e = body.find("\r\n", pos);
    const std::string_view field = body.substr(pos, e - pos);
    pos = e + 2;
    if (++fields > kMaxHeaderFields)
      throw HttpError("431 Request Header Fields Too Large", "more than 100 HTTP header fields");
    if (field.empty() || field[0] == ' ' || field[0] == '\t')
      throw HttpError("400 Bad Request", "HTTP header line folding (obsolete) or an empty field");
    const size_t colon = field.find(':');
    if (colon == std::string_view::npos)
      throw HttpError("400 Bad Request",
                      "HTTP header field without a colon: \"" + printable(field) + "\"");
    const std::string_view name = field.substr(0, colon);
    if (!is_token(name))  // also a blank before the colon (RFC 9112 5.1: must be refused)
      throw HttpError("400 Bad Request", "malformed HTTP header name \"" + printable(name) + "\"");
    std::string_view value = field.substr(colon + 1);
    for (char c : value) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && c != '\t') || u == 0x7f)
        throw HttpError("400 Bad Request", "control character in HTTP header " + std::string(name));
    }
    while (!value.empty() && (value.front() == ' ' || value.front() == '\t'))
      value.remove_prefix(1);
    while (!value.empty() && (value.back() == ' ' || value.back() == '\t')) value.remove_suffix(1);
    const std::string key = lower(name);
    if (key == "transfer-encoding" || (key == "content-length" && value != "0"))
      throw HttpError("400 Bad Request",
                      "HTTP request with a body (" + key + "): the server takes GET requests only");
    auto [it, fresh] = r.headers.emplace(key, std::string(value));
    if (!fresh) {
      if (key == "host" || key == "sec-websocket-key" || key == "content-length")
        throw HttpError("400 Bad Request", "HTTP header " + key + " given twice");
      it->second += ", ";  // RFC 9110 5.3: repeated fields are one comma-separated list
      it->second += value;
    }
  }
  return r;
}

std::string query_param(std::string_view target, std::string_view name) {
  const size_t q = target.find('?');
  if (q == std::string_view::npos) return "";
  std::string_view rest = target.substr(q + 1);
  while (true) {
    const size_t amp = rest.find('&');
    const std::string_view kv = rest.substr(0, amp);
    const size_t eq = kv.find('=');
    if (eq != std::string_view::npos && kv.substr(0, eq) == name)
      return std::string(kv.substr(eq + 1));
    if (amp == std::string_view::npos) return "";
    rest.remove_prefix(amp + 1);
  }
}

}  // namespace omnidp::xr::http
