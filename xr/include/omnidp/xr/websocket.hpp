#pragma once
// The parts of RFC 6455 the WebXR server needs (pure, no I/O): the handshake answer and frames.

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace omnidp::xr::ws {

enum class Opcode : uint8_t {
  kContinuation = 0,
  kText = 1,
  kBinary = 2,
  kClose = 8,
  kPing = 9,
  kPong = 10
};

/// Sec-WebSocket-Accept for a client's Sec-WebSocket-Key.
std::string accept_key(std::string_view client_key);

struct Frame {
  bool fin = true;
  Opcode opcode = Opcode::kText;
  std::string payload;  // unmasked
  size_t size = 0;      // bytes the frame took in the input
};

/// Close status codes (RFC 6455 7.4.1).
namespace close_code {
inline constexpr uint16_t kNormal = 1000;
inline constexpr uint16_t kGoingAway = 1001;
inline constexpr uint16_t kProtocolError = 1002;
inline constexpr uint16_t kUnsupportedData = 1003;
inline constexpr uint16_t kInvalidPayload = 1007;  // e.g. a text message that is not UTF-8
inline constexpr uint16_t kPolicyViolation = 1008;
inline constexpr uint16_t kMessageTooBig = 1009;
}  // namespace close_code

/// A violation of RFC 6455 by the peer: the connection is closed with `code`.
class ProtocolError : public std::runtime_error {
 public:
  ProtocolError(uint16_t code, const std::string& what)
      : std::runtime_error("WebSocket: " + what), code_(code) {}
  uint16_t code() const { return code_; }

 private:
  uint16_t code_;
};

/// Parses one frame from the start of `data`; nullopt if more bytes are needed. Throws
/// ProtocolError (1002) for an unmasked client frame (when `require_mask`), a reserved bit or
/// opcode, a 64-bit length with its top bit set, a fragmented control frame or one over 125
/// bytes; (1009) for a payload over `max_payload` bytes. The payload is checked before any of it
/// needs to arrive.
std::optional<Frame> parse_frame(std::span<const uint8_t> data, size_t max_payload,
                                 bool require_mask = true);

/// True if `s` is well-formed UTF-8 (no overlong forms, surrogates or code points > U+10FFFF).
bool valid_utf8(std::string_view s);

/// What a sequence of frames means to the endpoint.
struct Event {
  enum class Kind { kText, kPing, kPong, kClose };
  Kind kind = Kind::kText;
  std::string payload;      // text message, ping/pong data, close reason
  uint16_t close_code = 0;  // kClose: the peer's code (1005: none given)
};

/// Reassembles fragmented messages and checks what RFC 6455 asks of a receiver (5.4, 5.5, 7.4,
/// 8.1): continuation only inside a message, no new message inside one, text that is UTF-8, a
/// close frame's code and reason. Binary messages are refused (1003): the page sends text.
/// Throws ProtocolError with the code to close with.
class MessageAssembler {
 public:
  explicit MessageAssembler(size_t max_message_bytes) : max_message_bytes_(max_message_bytes) {}
  /// nullopt while a fragmented message is incomplete.
  std::optional<Event> add(const Frame& frame);

 private:
  size_t max_message_bytes_;
  bool in_message_ = false;
  std::string message_;
};

/// A close frame (server side, unmasked) with `code` and a reason cut to fit 125 bytes.
std::vector<uint8_t> encode_close(uint16_t code, std::string_view reason);

/// A server frame (unmasked), FIN set.
std::vector<uint8_t> encode_frame(Opcode opcode, std::string_view payload);
/// A client frame (masked with `mask`): what browsers send (tests). `fin` false: a fragment.
std::vector<uint8_t> encode_client_frame(Opcode opcode, std::string_view payload, uint32_t mask,
                                         bool fin = true);

}  // namespace omnidp::xr::ws
