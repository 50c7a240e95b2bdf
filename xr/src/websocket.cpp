#include "omnidp/xr/websocket.hpp"

#include <openssl/evp.h>
#include <openssl/sha.h>

#include <stdexcept>

namespace omnidp::xr::ws {

std::string accept_key(std::string_view client_key) {
  const std::string s = std::string(client_key) + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";
  unsigned char digest[SHA_DIGEST_LENGTH];
  SHA1(reinterpret_cast<const unsigned char*>(s.data()), s.size(), digest);
  unsigned char b64[4 * ((SHA_DIGEST_LENGTH + 2) / 3) + 1];
  const int n = EVP_EncodeBlock(b64, digest, SHA_DIGEST_LENGTH);
  return std::string(reinterpret_cast<char*>(b64), n);
}

std::optional<Frame> parse_frame(std::span<const uint8_t> d, size_t max_payload,
                                 bool require_mask) {
  if (d.size() < 2) return std::nullopt;
  Frame f;
  f.fin = (d[0] & 0x80) != 0;
  if (d[0] & 0x70)
    throw ProtocolError(close_code::kProtocolError, "reserved bits set (no extension was agreed)");
  const uint8_t op = d[0] & 0x0f;
  if ((op >= 3 && op <= 7) || op >= 0xb)
    throw ProtocolError(close_code::kProtocolError, "reserved opcode " + std::to_string(op));
  f.opcode = static_cast<Opcode>(op);
  const bool control = op >= 8;
  const bool masked = (d[1] & 0x80) != 0;
  if (require_mask && !masked)
    throw ProtocolError(close_code::kProtocolError, "client frame not masked");
  uint64_t len = d[1] & 0x7f;
  if (control && !f.fin)
    throw ProtocolError(close_code::kProtocolError, "fragmented control frame");
  if (control && len > 125)
    throw ProtocolError(close_code::kProtocolError, "control frame payload over 125 bytes");
  size_t pos = 2;
  if (len == 126) {
    if (d.size() < 4) return std::nullopt;
    len = (uint64_t{d[2]} << 8) | d[3];
    pos = 4;
  } else if (len == 127) {
    if (d.size() < 10) return std::nullopt;
    len = 0;
    for (int i = 0; i < 8; ++i) len = (len << 8) | d[2 + i];
    if (len >> 63)
      throw ProtocolError(close_code::kProtocolError, "64-bit payload length with its top bit set");
    pos = 10;
  }
  if (len > max_payload)
    throw ProtocolError(
        close_code::kMessageTooBig,
        "message of " + std::to_string(len) + " bytes (limit " + std::to_string(max_payload) + ")");
  uint8_t mask[4] = {0, 0, 0, 0};
  if (masked) {
    if (d.size() < pos + 4) return std::nullopt;
    for (int i = 0; i < 4; ++i) mask[i] = d[pos + i];
    pos += 4;
  }
  if (d.size() - pos < len) return std::nullopt;
  f.payload.resize(len);
  for (uint64_t i = 0; i < len; ++i) f.payload[i] = static_cast<char>(d[pos + i] ^ mask[i % 4]);
  f.size = pos + len;
  return f;
}

bool valid_utf8(std::string_view s) {
  size_t i = 0;
  const size_t n = s.size();
  while (i < n) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    size_t more;
    uint32_t cp;
    if (c >= 0xc2 && c <= 0xdf) {
      more = 1;
      cp = c & 0x1f;
    } else if (c >= 0xe0 && c <= 0xef) {
      more = 2;
      cp = c & 0x0f;
    } else if (c >= 0xf0 && c <= 0xf4) {
      more = 3;
      cp = c & 0x07;
    } else {
      return false;  // a continuation byte, an overlong 2-byte lead (c0, c1) or > U+10FFFF (f5..ff)
    }
    if (n - i <= more) return false;
    for (size_t k = 1; k <= more; ++k) {
      const auto cc = static_cast<unsigned char>(s[i + k]);
      if ((cc & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (cc & 0x3f);
    }
    if ((more == 2 && cp < 0x800) || (more == 3 && (cp < 0x10000 || cp > 0x10ffff)) ||
        (cp >= 0xd800 && cp <= 0xdfff))
      return false;
    i += more + 1;
  }
  return true;
}

std::optional<Event> MessageAssembler::add(const Frame& frame) {
  switch (frame.opcode) {
    case Opcode::kPing:
      return Event{Event::Kind::kPing, frame.payload, 0};
    case Opcode::kPong:
      return Event{Event::Kind::kPong, frame.payload, 0};
    case Opcode::kClose: {
      if (frame.payload.empty()) return Event{Event::Kind::kClose, "", 1005};
      if (frame.payload.size() == 1)
        throw ProtocolError(close_code::kProtocolError, "close frame of 1 byte");
      const uint16_t code = static_cast<uint16_t>((static_cast<uint8_t>(frame.payload[0]) << 8) |
                                                  static_cast<uint8_t>(frame.payload[1]));
      const bool known = (code >= 1000 && code <= 1003) || (code >= 1007 && code <= 1014);
      if (!known && !(code >= 3000 && code <= 4999))
        throw ProtocolError(close_code::kProtocolError,
                            "close code " + std::to_string(code) + " is not allowed");
      std::string reason = frame.payload.substr(2);
      if (!valid_utf8(reason))
        throw ProtocolError(close_code::kInvalidPayload, "close reason is not UTF-8");
      return Event{Event::Kind::kClose, std::move(reason), code};
    }
    case Opcode::kBinary:
      throw ProtocolError(close_code::kUnsupportedData, "binary message (the page sends text)");
    case Opcode::kText:
      if (in_message_)
        throw ProtocolError(close_code::kProtocolError, "a new message inside a fragmented one");
      message_ = frame.payload;
      in_message_ = true;
      break;
    case Opcode::kContinuation:
      if (!in_message_)
        throw ProtocolError(close_code::kProtocolError, "continuation frame without a message");
      if (message_.size() + frame.payload.size() > max_message_bytes_)
        throw ProtocolError(
            close_code::kMessageTooBig,
            "fragmented message over " + std::to_string(max_message_bytes_) + " bytes");
      message_ += frame.payload;
      break;
  }
  if (!frame.fin) return std::nullopt;
  in_message_ = false;
  std::string text = std::move(message_);
  message_.clear();
  if (!valid_utf8(text))
    throw ProtocolError(close_code::kInvalidPayload, "text message is not UTF-8");
  return Event{Event::Kind::kText, std::move(text), 0};
}

namespace {
std::vector<uint8_t> encode(Opcode opcode, std::string_view payload, const uint8_t* mask,
                            bool fin = true) {
  std::vector<uint8_t> out;
  out.push_back(static_cast<uint8_t>((fin ? 0x80 : 0) | static_cast<uint8_t>(opcode)));
  const uint8_t m = mask ? 0x80 : 0;
  const uint64_t n = payload.size();
  if (n < 126) {
    out.push_back(static_cast<uint8_t>(m | n));
  } else if (n <= 0xffff) {
    out.push_back(m | 126);
    out.push_back(static_cast<uint8_t>(n >> 8));
    out.push_back(static_cast<uint8_t>(n));
  } else {
    out.push_back(m | 127);
    for (int s = 56; s >= 0; s -= 8) out.push_back(static_cast<uint8_t>(n >> s));
  }
  if (mask) out.insert(out.end(), mask, mask + 4);
  for (size_t i = 0; i < payload.size(); ++i)
    out.push_back(static_cast<uint8_t>(payload[i]) ^ (mask ? mask[i % 4] : 0));
  return out;
}
}  // namespace

std::vector<uint8_t> encode_frame(Opcode opcode, std::string_view payload) {
  return encode(opcode, payload, nullptr);
}

std::vector<uint8_t> encode_close(uint16_t code, std::string_view reason) {
  std::string payload;
  payload += static_cast<char>(code >> 8);
  payload += static_cast<char>(code & 0xff);
  reason = reason.substr(0, 123);
  // Cut at a character boundary: the reason must stay UTF-8.
  while (!reason.empty() && !valid_utf8(reason)) reason.remove_suffix(1);
  payload += reason;
  return encode_frame(Opcode::kClose, payload);
}

std::vector<uint8_t> encode_client_frame(Opcode opcode, std::string_view payload, uint32_t mask,
                                         bool fin) {
  const uint8_t m[4] = {static_cast<uint8_t>(mask >> 24), static_cast<uint8_t>(mask >> 16),
                        static_cast<uint8_t>(mask >> 8), static_cast<uint8_t>(mask)};
  return encode(opcode, payload, m, fin);
}

}  // namespace omnidp::xr::ws
