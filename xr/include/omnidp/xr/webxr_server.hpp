#pragma once
// The WebXR server: HTTPS page for the Quest 3 browser + WebSocket that streams its XR frames.
// TLS with a self-signed certificate made on first run (WebXR needs a secure context); a
// session token on the URL; loopback unless told otherwise. One thread per connection.
// Who drives: the page that streams XR frames; another page only watches (its frames are
// dropped) until the driver has stopped streaming or it takes over explicitly. Each page is told
// its role: {"type":"role","role":"driving"|"free"|"other"|"taken_over","by":PEER}.
// The operator's view goes the other way on the same connection (publish_view): the newest
// message of each channel, written without blocking the connection's reads (docs/teleop.md,
// "What the headset shows").

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "omnidp/xr/http_request.hpp"
#include "omnidp/xr/xr_trace.hpp"

namespace omnidp::xr {

/// An answer to a GET of another path than the server's own (the dataset viewer's API).
struct HttpAnswer {
  std::string status = "200 OK";
  std::string content_type = "application/json";
  std::string body;
};

struct WebXrServerOptions {
  std::string host = "127.0.0.1";  // 0.0.0.0 lets the headset in over the network
  uint16_t port = 8443;            // 0: any free port
  std::filesystem::path cert_dir;  // cert.pem + key.pem; made here if missing
  std::string token;               // empty: 128 random bits, hex; else >= 128 bits (check_token)
  size_t max_message_bytes = 65536;
  // Every connection has one deadline from accept to a complete request (TLS handshake + HTTP
  // header), however the peer trickles its bytes; then it is closed.
  int64_t handshake_timeout_ms = 5000;
  int64_t write_timeout_ms = 2000;  // a page that takes no bytes for this long is dropped
  int64_t ping_interval_ms = 1000;  // the server pings each page; the browser answers
  int64_t dead_link_ms = 3000;      // nothing heard (frames, pongs) for this long: dead link
  int64_t owner_idle_ms = 1000;  // the driving page silent this long: another streaming page drives
  size_t max_pending = 32;       // connections that have not shown the token yet; a new one
                            // closes the oldest of them (slow peers cannot lock out the headset)
  size_t max_sessions = 4;             // open pages (WebSocket sessions), kept apart from the above
  int64_t repeat_interval_ms = 10000;  // one terminal line per kind of repeated event this often
  // A page's kernel send buffer (SO_SNDBUF; Linux doubles it): at most about this much of the
  // view waits in the kernel for a slow page, ~0.25 s of the full scan; 0: the kernel's own
  // (autotuned up to megabytes: seconds of stale clouds).
  int send_buffer_bytes = 128 * 1024;
  // Another application on the same server code (omnidp view): the page served at / (empty: the
  // WebXR page) and the answers to other GET paths, asked only with the right token on a
  // connection thread (nullopt: 404). An exception from it answers 500 with its message.
  std::string page;
  std::function<std::optional<HttpAnswer>(const http::Request&)> handler;
};

struct WebXrStats {
  uint64_t connections = 0;   // TLS connections accepted
  uint64_t sessions = 0;      // WebSocket upgrades with the right token
  uint64_t refused = 0;       // wrong or missing token
  uint64_t messages = 0;      // XR frames received
  uint64_t bad_messages = 0;  // unparseable frames (the last error is kept)
  uint64_t bad_requests = 0;  // malformed HTTP requests (answered 400, 414, 431 or 505)
  uint64_t protocol_errors =
      0;  // WebSocket sessions closed for breaking RFC 6455 (1002, 1003, 1007, 1009)
  uint64_t timed_out = 0;    // closed at the handshake/request deadline part-way through
  uint64_t idle_closed = 0;  // closed at the deadline without a byte of a request (spare sockets)
  uint64_t evicted = 0;      // pending connections closed to make room for a newer one
  uint64_t take_overs = 0;   // explicit take-overs from a page
  uint64_t frames_not_driving = 0;  // frames from a page while another one drives (dropped)
  uint64_t view_messages = 0;       // operator-view messages written to pages, in full
  uint64_t view_bytes = 0;          // their bytes on the socket (WebSocket framing, before TLS)
  uint64_t view_replaced = 0;       // replaced by a newer one before a page could take it
  std::string last_error;
};

/// What publish_view() carries. Clouds are binary messages, the others JSON text.
enum class ViewChannel : uint8_t {
  kCloudFull,     // the whole scan, to pages that asked for "full" (the default)
  kCloudCropped,  // the cropped, downsampled cloud as episodes record it, to those asking "cropped"
  kRobot,         // wrists, IK targets, the LiDAR's pose over the floor, to every page
  kHud,           // recording and link state, to every page
};
inline constexpr size_t kViewChannels = 4;

/// Where the operator's view goes (the WebXR server; a test's recorder of messages).
class ViewSink {
 public:
  virtual ~ViewSink() = default;
  /// Hands over the newest message of `channel` (any thread, returns at once).
  virtual void publish_view(ViewChannel channel, std::string_view payload) = 0;
  /// Whether anyone wants `channel` now.
  virtual bool view_wanted(ViewChannel channel) const = 0;
};

/// Where the certificate lives by default: $XDG_CONFIG_HOME/omnidp/webxr or ~/.config/omnidp/webxr.
std::filesystem::path default_cert_dir();

struct CertificateResult {
  bool made = false;  // made now (first run, or remade: the old one lacked an address)
  std::string note;   // what happened, for the operator ("" when an existing pair was fine)
};

/// Makes cert.pem (self-signed, EC P-256, SAN localhost, 127.0.0.1 and `host`, or every IPv4
/// address of this host for 0.0.0.0) and key.pem (0600) in `dir` unless both exist. An existing
/// self-signed one of ours that lacks one of those addresses is remade; a certificate of the
/// user's is kept (the note says what it lacks). Throws std::runtime_error, also for a key.pem
/// that group or others may read.
CertificateResult ensure_self_signed_certificate(const std::filesystem::path& dir,
                                                 const std::string& host);

/// Estimated entropy of a token [bits]: its length times log2 of the alphabet its characters
/// come from (hex, digits, letters, '-' and '_').
double token_bits(std::string_view token);
inline constexpr double kMinTokenBits = 128;
/// Throws std::invalid_argument for characters other than letters, digits, '-', '_' or fewer
/// than kMinTokenBits bits.
void check_token(const std::string& token);

class WebXrServer final : public XrSource, public ViewSink {
 public:
  /// Binds and starts serving. Throws std::runtime_error naming the address or file.
  explicit WebXrServer(const WebXrServerOptions& options);
  ~WebXrServer() override;
  WebXrServer(const WebXrServer&) = delete;
  WebXrServer& operator=(const WebXrServer&) = delete;

  std::optional<xr::XrFrame> latest(int64_t now_ns) override;
  bool finished(int64_t) const override { return false; }
  /// Wakes as the driving page's frame is received (on its connection thread).
  bool wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns) override;

  /// The page to open in the headset's browser, token included.
  std::string url() const;
  uint16_t port() const;
  const std::string& token() const;
  /// Whether the certificate was made or remade at start, and why.
  const CertificateResult& certificate() const;
  WebXrStats stats() const;
  /// Called on a connection thread for events worth telling the operator (connects, errors).
  /// Repeated events of one kind come once per repeat_interval_ms, then a count of those left out.
  /// The callback runs with no lock of the server held. Events from before it was set (up to 100)
  /// are told to it at once.
  void on_event(std::function<void(const std::string&)> callback);
  /// Says now how many repeated events were left out (before a summary).
  void flush_events();

  /// Hands `payload` to every page that wants `channel`: each page's connection thread writes
  /// it when its socket has room, between the XR frames it reads. Per page and channel only the
  /// newest is kept: one not yet begun is replaced (counted in view_replaced), never queued.
  /// Any thread; returns at once (encodes one WebSocket frame, shared by the pages).
  void publish_view(ViewChannel channel, std::string_view payload) override;
  /// Whether any page wants `channel` now (a publisher may skip making the message).
  bool view_wanted(ViewChannel channel) const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The page served at / (HTML + JavaScript, WebXR + WebSocket).
std::string_view webxr_page();

}  // namespace omnidp::xr
