#include <gtest/gtest.h>

#include "omnidp/xr/websocket.hpp"

using namespace omnidp::xr::ws;

TEST(WebSocket, AcceptKeyOfRfc6455Example) {
  EXPECT_EQ(accept_key("dGhlIHNhbXBsZSBub25jZQ=="), "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
}

TEST(WebSocket, MaskedClientFramesOfAllLengthEncodingsRoundTrip) {
  for (size_t n : {0u, 5u, 125u, 126u, 1000u, 70000u}) {
    const std::string payload(n, 'x');
    const auto bytes = encode_client_frame(Opcode::kText, payload, 0x37fa213d);
    // Incomplete input asks for more.
    EXPECT_FALSE(parse_frame(std::span(bytes).first(bytes.size() - 1), 1 << 20).has_value());
    const auto f = parse_frame(bytes, 1 << 20);
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->payload, payload);
    EXPECT_EQ(f->size, bytes.size());
    EXPECT_TRUE(f->fin);
    EXPECT_EQ(f->opcode, Opcode::kText);
  }
  // RFC 6455 5.7: a masked "Hello".
  const uint8_t hello[] = {0x81, 0x85, 0x37, 0xfa, 0x21, 0x3d, 0x7f, 0x9f, 0x4d, 0x51, 0x58};
  EXPECT_EQ(parse_frame(hello, 100)->payload, "Hello");
  EXPECT_EQ(encode_client_frame(Opcode::kText, "Hello", 0x37fa213d),
            std::vector<uint8_t>(std::begin(hello), std::end(hello)));
}

TEST(WebSocket, ProtocolErrors) {
  const auto unmasked = encode_frame(Opcode::kText, "hi");
  EXPECT_THROW(parse_frame(unmasked, 100), std::runtime_error);
  EXPECT_EQ(parse_frame(unmasked, 100, false)->payload, "hi");
  const auto big = encode_client_frame(Opcode::kText, std::string(200, 'a'), 1);
  EXPECT_THROW(parse_frame(big, 100), std::runtime_error);
  auto reserved = encode_client_frame(Opcode::kText, "x", 1);
  reserved[0] |= 0x40;
  EXPECT_THROW(parse_frame(reserved, 100), std::runtime_error);
}

namespace {
// The close code a sequence of client frames ends with (0: none, the frames are fine).
uint16_t close_code_of(const std::vector<std::vector<uint8_t>>& frames, size_t max = 1000) {
  MessageAssembler a(max);
  try {
    for (const auto& bytes : frames) {
      const auto f = parse_frame(bytes, max);
      if (!f) return 1;  // incomplete: a test error
      a.add(*f);
    }
  } catch (const ProtocolError& e) {
    return e.code();
  }
  return 0;
}
std::vector<uint8_t> client(Opcode op, std::string_view payload, bool fin = true) {
  return encode_client_frame(op, payload, 0x01020304, fin);
}
std::vector<uint8_t> raw_opcode(uint8_t op) {
  auto f = client(Opcode::kText, "x");
  f[0] = static_cast<uint8_t>(0x80 | op);
  return f;
}
std::string close_payload(uint16_t code, std::string_view reason = "") {
  std::string p{static_cast<char>(code >> 8), static_cast<char>(code & 0xff)};
  return p + std::string(reason);
}
}  // namespace

TEST(WebSocket, Rfc6455ViolationsCloseWithTheirCode) {
  EXPECT_EQ(close_code_of({client(Opcode::kText, "{}")}), 0);
  EXPECT_EQ(close_code_of({client(Opcode::kText, "{\"a\":", false), client(Opcode::kPing, "p"),
                           client(Opcode::kContinuation, "1}")}),
            0);  // a control frame between fragments is allowed
  EXPECT_EQ(close_code_of({raw_opcode(3)}), close_code::kProtocolError);
  EXPECT_EQ(close_code_of({raw_opcode(0xb)}), close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kContinuation, "x")}), close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kText, "a", false), client(Opcode::kText, "b")}),
            close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kPing, std::string(200, 'p'))}),
            close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kPing, "p", false)}), close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kText, "\xc3\x28")}), close_code::kInvalidPayload);
  EXPECT_EQ(close_code_of({client(Opcode::kText, "\xf0\x9f", false),
                           client(Opcode::kContinuation, "\x98\x80")}),
            0);  // a character split over two fragments
  EXPECT_EQ(close_code_of({client(Opcode::kBinary, "\x01")}), close_code::kUnsupportedData);
  EXPECT_EQ(close_code_of({client(Opcode::kText, std::string(600, 'a'), false),
                           client(Opcode::kContinuation, std::string(600, 'a'))}),
            close_code::kMessageTooBig);
  EXPECT_EQ(close_code_of({client(Opcode::kText, std::string(1001, 'a'))}),
            close_code::kMessageTooBig);
  EXPECT_EQ(close_code_of({client(Opcode::kClose, "x")}), close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kClose, close_payload(1005))}),
            close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kClose, close_payload(999))}),
            close_code::kProtocolError);
  EXPECT_EQ(close_code_of({client(Opcode::kClose, close_payload(1000, "\xff"))}),
            close_code::kInvalidPayload);
  EXPECT_EQ(close_code_of({client(Opcode::kClose, close_payload(4000, "bye"))}), 0);
}

TEST(WebSocket, Utf8IsCheckedStrictly) {
  EXPECT_TRUE(valid_utf8("plain ascii"));
  EXPECT_TRUE(valid_utf8("\xc3\xa9\xe2\x82\xac\xf0\x9f\x98\x80"));  // é € 😀
  EXPECT_FALSE(valid_utf8("\xc0\xaf"));                             // overlong '/'
  EXPECT_FALSE(valid_utf8("\xe0\x80\xaf"));                         // overlong, 3 bytes
  EXPECT_FALSE(valid_utf8("\xed\xa0\x80"));                         // surrogate U+D800
  EXPECT_FALSE(valid_utf8("\xf4\x90\x80\x80"));                     // U+110000
  EXPECT_FALSE(valid_utf8("\x80"));
  EXPECT_FALSE(valid_utf8("\xe2\x82"));  // cut short
}

TEST(WebSocket, CloseFramesWeSendFitAndStayUtf8) {
  const auto f = parse_frame(encode_close(1002, std::string(200, 'x')), 1000, false);
  ASSERT_TRUE(f);
  EXPECT_EQ(f->payload.size(), 125u);
  EXPECT_EQ(static_cast<uint8_t>(f->payload[0]) << 8 | static_cast<uint8_t>(f->payload[1]), 1002);
  std::string euros;
  for (int i = 0; i < 60; ++i) euros += "\xe2\x82\xac";
  const auto g = parse_frame(encode_close(1000, euros), 1000, false);
  EXPECT_TRUE(valid_utf8(g->payload.substr(2)));
  EXPECT_EQ(g->payload.size(), 2u + 123u / 3 * 3);
}
