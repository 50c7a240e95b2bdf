// The WebSocket frame decoder and message reassembly (xr/websocket.hpp), as the server runs them
// on what a client sends: frames one after another, reassembled into messages.
#include "fuzz_support.hpp"
#include "omnidp/xr/websocket.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace omnidp::xr;
  constexpr size_t kMax = 4096;
  ws::MessageAssembler assembler(kMax);
  std::span<const uint8_t> in(data, size);
  try {
    while (true) {
      const auto frame = ws::parse_frame(in, kMax);
      if (!frame) break;
      FUZZ_CHECK(frame->size > 0 && frame->size <= in.size(), "frame size outside the input");
      FUZZ_CHECK(frame->payload.size() <= kMax, "payload over the limit");
      if (static_cast<uint8_t>(frame->opcode) >= 8)
        FUZZ_CHECK(frame->fin && frame->payload.size() <= 125,
                   "a control frame over 125 bytes or fragmented");
      in = in.subspan(frame->size);
      const auto ev = assembler.add(*frame);
      if (ev && ev->kind == ws::Event::Kind::kText) {
        FUZZ_CHECK(ws::valid_utf8(ev->payload), "a text message that is not UTF-8");
        FUZZ_CHECK(ev->payload.size() <= kMax, "a message over the limit");
      }
      if (ev && ev->kind == ws::Event::Kind::kClose) {
        const auto close = ws::encode_close(ev->close_code, ev->payload);
        FUZZ_CHECK(close.size() <= 127, "a close frame over 125 bytes of payload");
      }
    }
  } catch (const ws::ProtocolError& e) {
    const auto close = ws::encode_close(e.code(), e.what());
    const auto back = ws::parse_frame(close, kMax, false);
    FUZZ_CHECK(back && back->payload.size() <= 125 && ws::valid_utf8(back->payload.substr(2)),
               "our close frame does not parse back");
  }
  return 0;
}
