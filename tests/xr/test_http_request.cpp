#include <gtest/gtest.h>

#include "omnidp/xr/http_request.hpp"

using namespace omnidp::xr::http;

namespace {
std::string status_of(const std::string& header) {
  try {
    parse_request(header);
  } catch (const HttpError& e) {
    return e.status();
  }
  return "accepted";
}
}  // namespace

TEST(HttpRequest, ABrowsersUpgradeRequest) {
  const std::string h =
      "GET /ws?x=1&token=abc HTTP/1.1\r\nHost: 127.0.0.1:8443\r\nUpgrade: websocket\r\nConnection: "
      "Upgrade\r\n"
      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nAccept-Encoding: gzip\r\naccept-encoding:  "
      "br \r\n\r\nTRAILING";
  EXPECT_EQ(header_size(h), h.size() - 8);
  EXPECT_EQ(header_size("GET / HTTP/1.1\r\nHost: a\r\n"), 0u);
  const auto r = parse_request(std::string_view(h).substr(0, header_size(h)));
  EXPECT_EQ(r.method, "GET");
  EXPECT_EQ(r.target, "/ws?x=1&token=abc");
  EXPECT_EQ(r.path, "/ws");
  EXPECT_EQ(r.version, "HTTP/1.1");
  EXPECT_EQ(r.headers.at("upgrade"), "websocket");
  EXPECT_EQ(r.headers.at("accept-encoding"), "gzip, br");  // repeated fields join, blanks trimmed
  EXPECT_EQ(query_param(r.target, "token"), "abc");
  EXPECT_EQ(query_param(r.target, "x"), "1");
  EXPECT_EQ(query_param(r.target, "tok"), "");
  EXPECT_EQ(query_param("/", "token"), "");
}

TEST(HttpRequest, MalformedRequestsAreRefusedWithTheirStatus) {
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\n\r\n"), "accepted");
  EXPECT_EQ(status_of("GET /\r\n\r\n"), "400 Bad Request");            // HTTP/0.9 style
  EXPECT_EQ(status_of("GET  / HTTP/1.1\r\n\r\n"), "400 Bad Request");  // two blanks
  EXPECT_EQ(status_of("GET / HTTP/1.1 x\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("G(T / HTTP/1.1\r\n\r\n"), "400 Bad Request");           // method not a token
  EXPECT_EQ(status_of("GET index.html HTTP/1.1\r\n\r\n"), "400 Bad Request");  // not origin-form
  EXPECT_EQ(status_of("GET /\x01 HTTP/1.1\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/2.0\r\n\r\n"), "505 HTTP Version Not Supported");
  EXPECT_EQ(status_of("GET / HTTX/1.1\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nHost : a\r\n\r\n"),
            "400 Bad Request");  // blank before colon
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nHost: a\r\n b\r\n\r\n"), "400 Bad Request");  // folding
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nNoColon\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nX: a\rb\r\n\r\n"), "400 Bad Request");  // bare CR
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nX: a\nb\r\n\r\n"), "400 Bad Request");  // bare LF
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nHost: a\r\nHost: b\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nContent-Length: 5\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\n"), "400 Bad Request");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nContent-Length: 0\r\n\r\n"), "accepted");
  EXPECT_EQ(status_of("GET /" + std::string(9000, 'a') + " HTTP/1.1\r\n\r\n"), "414 URI Too Long");
  std::string many = "GET / HTTP/1.1\r\n";
  for (int i = 0; i < 101; ++i) many += "X-" + std::to_string(i) + ": 1\r\n";
  EXPECT_EQ(status_of(many + "\r\n"), "431 Request Header Fields Too Large");
  EXPECT_EQ(status_of("GET / HTTP/1.1\r\nX: " + std::string(17000, 'a') + "\r\n\r\n"),
            "431 Request Header Fields Too Large");
  try {
    parse_request("GET / HTTP/1.1\r\nHost : a\r\n\r\n");
  } catch (const HttpError& e) {
    EXPECT_NE(std::string(e.what()).find("header name \"Host \""), std::string::npos) << e.what();
  }
}
