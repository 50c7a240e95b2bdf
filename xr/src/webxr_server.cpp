#include "omnidp/xr/webxr_server.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/rand.h>
#include <openssl/ssl.h>
#include <openssl/x509v3.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <list>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/robot/net_interfaces.hpp"
#include "omnidp/xr/http_request.hpp"
#include "omnidp/xr/websocket.hpp"
#include "omnidp/xr/xr_message.hpp"

namespace omnidp::xr {

namespace {

std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  if (e == 0) return "unknown OpenSSL error";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return buf;
}

template <typename T, void (*Free)(T*)>
struct Owned {
  T* p = nullptr;
  explicit Owned(T* ptr) : p(ptr) {}
  ~Owned() {
    if (p) Free(p);
  }
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  T* get() const { return p; }
};

FILE* open_for_write(const std::filesystem::path& path, mode_t mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, mode);
  if (fd < 0)
    throw std::runtime_error(path.string() + ": cannot create (" + std::strerror(errno) + ")");
  FILE* f = ::fdopen(fd, "w");
  if (!f) {
    ::close(fd);
    throw std::runtime_error(path.string() + ": cannot open for writing");
  }
  return f;
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

std::filesystem::path default_cert_dir() {
  if (const char* x = std::getenv("XDG_CONFIG_HOME"); x && *x)
    return std::filesystem::path(x) / "omnidp" / "webxr";
  if (const char* h = std::getenv("HOME"); h && *h)
    return std::filesystem::path(h) / ".config" / "omnidp" / "webxr";
  return std::filesystem::path(".omnidp-webxr");
}

namespace {

constexpr const char* kSelfSignedCn = "omnidp WebXR (self-signed)";

// The addresses a certificate for `host` must name: localhost, 127.0.0.1 and the listen address
// (for 0.0.0.0: every IPv4 address of this host).
std::set<std::string> certificate_addresses(const std::string& host) {
  std::set<std::string> out{"localhost", "127.0.0.1"};
  if (host == "0.0.0.0") {
    for (const auto& i : robot::list_interfaces())
      if (!i.loopback && !i.ipv4.empty()) out.insert(i.ipv4);
  } else {
    out.insert(host);
  }
  return out;
}

struct ExistingCertificate {
  bool ours = false;                // made by us (self-signed, our CN)
  std::set<std::string> addresses;  // its subjectAltName DNS names and IPv4 addresses
};

ExistingCertificate read_certificate(const std::filesystem::path& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (!f) throw std::runtime_error(path.string() + ": cannot read (" + std::strerror(errno) + ")");
  Owned<X509, X509_free> x(PEM_read_X509(f, nullptr, nullptr, nullptr));
  std::fclose(f);
  if (!x.get())
    throw std::runtime_error(
        path.string() + ": not a PEM certificate; delete cert.pem and key.pem to make a new pair");
  ExistingCertificate out;
  char cn[256] = "";
  X509_NAME_get_text_by_NID(X509_get_subject_name(x.get()), NID_commonName, cn, sizeof cn);
  out.ours = std::string(cn) == kSelfSignedCn;
  auto* names = static_cast<GENERAL_NAMES*>(
      X509_get_ext_d2i(x.get(), NID_subject_alt_name, nullptr, nullptr));
  for (int i = 0; names && i < sk_GENERAL_NAME_num(names); ++i) {
    const GENERAL_NAME* g = sk_GENERAL_NAME_value(names, i);
    if (g->type == GEN_DNS) {
      out.addresses.insert(
          std::string(reinterpret_cast<const char*>(ASN1_STRING_get0_data(g->d.dNSName)),
                      static_cast<size_t>(ASN1_STRING_length(g->d.dNSName))));
    } else if (g->type == GEN_IPADD && ASN1_STRING_length(g->d.iPAddress) == 4) {
      char ip[INET_ADDRSTRLEN];
      inet_ntop(AF_INET, ASN1_STRING_get0_data(g->d.iPAddress), ip, sizeof ip);
      out.addresses.insert(ip);
    }
  }
  GENERAL_NAMES_free(names);
  return out;
}

}  // namespace

CertificateResult ensure_self_signed_certificate(const std::filesystem::path& dir,
                                                 const std::string& host) {
  const auto cert_path = dir / "cert.pem", key_path = dir / "key.pem";
  const auto wanted = certificate_addresses(host);
  CertificateResult result;
  if (std::filesystem::exists(cert_path) && std::filesystem::exists(key_path)) {
    struct stat st {};
    if (::stat(key_path.c_str(), &st) != 0)
      throw std::runtime_error(key_path.string() + ": cannot read (" + std::strerror(errno) + ")");
    if (st.st_mode & 077) {
      char mode[8];
      std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
      throw std::runtime_error(
          key_path.string() + ": the private key is readable by others (mode " + mode +
          "): anyone who reads it can pose as this server; chmod 600 it, or delete cert.pem and "
          "key.pem to make a new pair");
    }
    const auto existing = read_certificate(cert_path);
    std::vector<std::string> missing;
    for (const auto& a : wanted)
      if (!existing.addresses.count(a)) missing.push_back(a);
    if (missing.empty()) return result;
    std::string list;
    for (const auto& a : missing) list += (list.empty() ? "" : ", ") + a;
    if (!existing.ours) {
      result.note =
          cert_path.string() + " does not name " + list +
          ": the headset's browser will refuse it on that address (it is not ours, so it is kept)";
      return result;
    }
    result.note = "remade the self-signed TLS certificate in " + dir.string() +
                  ": the old one did not name " + list +
                  " (the headset asks once more to accept it)";
  } else {
    result.note = "made a self-signed TLS certificate in " + dir.string();
  }
  result.made = true;
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw std::runtime_error(dir.string() +
                             ": cannot create the certificate directory: " + ec.message());
  Owned<EVP_PKEY, EVP_PKEY_free> key(EVP_EC_gen("P-256"));
  if (!key.get()) throw std::runtime_error("TLS key generation failed: " + openssl_error());
  Owned<X509, X509_free> x(X509_new());
  X509_set_version(x.get(), 2);
  unsigned char serial[16];
  RAND_bytes(serial, sizeof serial);
  serial[0] &= 0x7f;
  Owned<BIGNUM, BN_free> bn(BN_bin2bn(serial, sizeof serial, nullptr));
  BN_to_ASN1_INTEGER(bn.get(), X509_get_serialNumber(x.get()));
  X509_gmtime_adj(X509_getm_notBefore(x.get()), -3600);
  X509_gmtime_adj(X509_getm_notAfter(x.get()), 825L * 24 * 3600);  // what browsers accept
  X509_set_pubkey(x.get(), key.get());
  X509_NAME* name = X509_get_subject_name(x.get());
  X509_NAME_add_entry_by_txt(name, "CN", MBSTRING_ASC,
                             reinterpret_cast<const unsigned char*>(kSelfSignedCn), -1, -1, 0);
  X509_set_issuer_name(x.get(), name);
  std::string san;
  for (const auto& a : wanted) {
    in_addr ip{};
    san += (san.empty() ? "" : ",") +
           std::string(inet_pton(AF_INET, a.c_str(), &ip) == 1 ? "IP:" : "DNS:") + a;
  }
  X509V3_CTX ctx;
  X509V3_set_ctx_nodb(&ctx);
  X509V3_set_ctx(&ctx, x.get(), x.get(), nullptr, nullptr, 0);
  for (const auto& [nid, value] : {std::pair<int, std::string>{NID_subject_alt_name, san},
                                   {NID_basic_constraints, "critical,CA:FALSE"},
                                   {NID_ext_key_usage, "serverAuth"}}) {
    X509_EXTENSION* ext = X509V3_EXT_conf_nid(nullptr, &ctx, nid, value.c_str());
    if (!ext) throw std::runtime_error("TLS certificate extension failed: " + openssl_error());
    X509_add_ext(x.get(), ext, -1);
    X509_EXTENSION_free(ext);
  }
  if (X509_sign(x.get(), key.get(), EVP_sha256()) == 0)
    throw std::runtime_error("TLS certificate signing failed: " + openssl_error());
  FILE* kf = open_for_write(key_path, 0600);
  ::fchmod(::fileno(kf), 0600);  // also when an older key.pem had wider permissions
  const bool key_ok =
      PEM_write_PrivateKey(kf, key.get(), nullptr, nullptr, 0, nullptr, nullptr) == 1;
  std::fclose(kf);
  FILE* cf = open_for_write(cert_path, 0644);
  const bool cert_ok = PEM_write_X509(cf, x.get()) == 1;
  std::fclose(cf);
  if (!key_ok || !cert_ok)
    throw std::runtime_error(dir.string() + ": writing the certificate failed");
  return result;
}

namespace {

constexpr int64_t kMsNs = 1'000'000;

}  // namespace

// Threads: one accept thread, one thread per connection. Every connection's socket is
// non-blocking and each wait is a poll() bounded by that phase's deadline, so a peer that
// trickles bytes cannot hold a thread or a slot past it. Only a connection's own thread touches
// its SSL object; what other threads have for it (role changes, eviction, shutdown) goes
// through its outbox and its eventfd. `mutex` guards the shared state below; it is never held
// across I/O or while the event callback runs.
double token_bits(std::string_view token) {
  bool digit = false, lower = false, upper = false, other = false, hex_only = true;
  for (char c : token) {
    const auto u = static_cast<unsigned char>(c);
    digit |= std::isdigit(u) != 0;
    lower |= std::islower(u) != 0;
    upper |= std::isupper(u) != 0;
    other |= !std::isalnum(u);
    hex_only &= std::isxdigit(u) != 0;
  }
  const bool one_case_hex = hex_only && !(lower && upper);
  const double alphabet =
      one_case_hex ? 16 : 10.0 * digit + 26.0 * lower + 26.0 * upper + 2.0 * other;
  return alphabet < 2 ? 0 : static_cast<double>(token.size()) * std::log2(alphabet);
}

void check_token(const std::string& token) {
  for (char c : token)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_')
      throw std::invalid_argument("WebXR token: use letters, digits, '-' and '_' only");
  const double bits = token_bits(token);
  if (bits < kMinTokenBits)
    throw std::invalid_argument(
        "WebXR token: " + std::to_string(token.size()) + " characters give about " +
        std::to_string(static_cast<int>(bits)) +
        " bits; at least 128 are needed (e.g. 32 hex digits: openssl rand -hex 16)");
}

struct WebXrServer::Impl {
  CertificateResult certificate;
  WebXrServerOptions options;
  SSL_CTX* ctx = nullptr;
  int listen_fd = -1;
  uint16_t port = 0;
  std::atomic<bool> quit{false};
  std::thread accept_thread;

  struct Connection {
    int id = 0, fd = -1;
    int wake_fd = -1;  // eventfd: the outbox has messages, or the thread must end
    std::string peer;
    int64_t accepted_ns = 0;  // steady clock
    std::thread thread;
    std::atomic<bool> done{false};
    std::atomic<bool> evict{false};  // an older pending connection made room for a newer one
    // Guarded by mutex:
    bool authenticated = false;      // showed the token: no longer a pending connection
    bool upgraded = false;           // a WebSocket session (or its slot, reserved)
    int64_t last_frame_ns = 0;       // steady clock of its last XR frame; 0: never streamed
    std::string role;                // the last role told to its page
    std::deque<std::string> outbox;  // text messages for its page
    std::string cloud = "full";      // the LiDAR cloud its page wants: full, cropped, off
    std::array<std::shared_ptr<const std::string>, kViewChannels> view;  // newest unsent frames
  };

  mutable std::mutex mutex;
  std::optional<xr::XrFrame> latest;
  std::condition_variable frame_arrived;  // notified as `latest` takes a frame
  WebXrStats stats;
  std::function<void(const std::string&)> event_cb;
  std::vector<std::string> early_events;  // told before a callback was set
  std::list<Connection> connections;
  int next_id = 0, active_session = -1;
  struct Limited {
    int64_t last_ns = INT64_MIN / 2;  // when a line of this kind was last printed
    uint64_t suppressed = 0;          // left out since
    std::string last_text;
  };
  std::map<std::string, Limited> limited;  // rate-limited event kinds

  // Takes the finished connections out of the list (mutex held); the caller joins them after
  // releasing it: no thread is joined under the lock.
  std::list<Connection> take_finished() {
    std::list<Connection> finished;
    for (auto it = connections.begin(); it != connections.end();) {
      auto next = std::next(it);
      if (it->done) finished.splice(finished.end(), connections, it);
      it = next;
    }
    return finished;
  }

  static void join_all(std::list<Connection>& finished) {
    for (auto& c : finished) {
      if (c.thread.joinable()) c.thread.join();
      ::close(c.wake_fd);
    }
    finished.clear();
  }

  static void wake(const Connection& c) {
    const uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(c.wake_fd, &one, sizeof one);
  }

  // Tells the operator. Never called with `mutex` held.
  void event(const std::string& text) {
    std::function<void(const std::string&)> cb;
    {
      std::lock_guard lock(mutex);
      cb = event_cb;
      // Before on_event() (a page may connect while the program still starts up): kept for it.
      if (!cb) {
        if (early_events.size() < 100) early_events.push_back(text);
        return;
      }
    }
    cb(text);
  }

  // The same, at most once per options.repeat_interval_ms for one `kind` (a page retrying
  // every second with a stale token, a stream of bad messages); how many were left out is said
  // once the interval is over (flush_limited, from the accept thread) or at the end.
  void limited_event(const std::string& kind, const std::string& text) {
    {
      std::lock_guard lock(mutex);
      Limited& l = limited[kind];
      const int64_t now = monotonic_ns();
      if (now - l.last_ns < options.repeat_interval_ms * kMsNs) {
        ++l.suppressed;
        l.last_text = text;
        return;
      }
      l.last_ns = now;
    }
    event(text);
  }

  // Says how many lines of each kind were left out, for the kinds whose interval is over
  // (`all`: every kind, at the end).
  void flush_limited(bool all) {
    std::vector<std::string> lines;
    {
      std::lock_guard lock(mutex);
      const int64_t now = monotonic_ns();
      for (auto& [kind, l] : limited) {
        if (l.suppressed == 0 || (!all && now - l.last_ns < options.repeat_interval_ms * kMsNs))
          continue;
        lines.push_back(std::to_string(l.suppressed) + " more like this in the last " +
                        std::to_string((now - l.last_ns) / 1'000'000'000) +
                        " s, the last: " + l.last_text);
        l.suppressed = 0;
        l.last_ns = now;
      }
    }
    for (const auto& line : lines) event(line);
  }

  bool token_ok(const std::string& given) const {
    return given.size() == options.token.size() &&
           CRYPTO_memcmp(given.data(), options.token.data(), given.size()) == 0;
  }

  // --- I/O on one connection (its own thread only) -------------------------------------------

  enum class Ready { kIo, kWoken, kTimeout, kClosed };

  // Waits until `fd` is ready for `events`, the connection is woken, or `deadline_ns` passes.
  Ready wait(Connection& c, short events, int64_t deadline_ns) {
    for (;;) {
      if (quit || c.evict) return Ready::kClosed;
      const int64_t left_ms = (deadline_ns - monotonic_ns() + kMsNs - 1) / kMsNs;
      if (left_ms <= 0) return Ready::kTimeout;
      pollfd p[2] = {{c.fd, events, 0}, {c.wake_fd, POLLIN, 0}};
      const int n = ::poll(p, 2, static_cast<int>(std::min<int64_t>(left_ms, 200)));
      if (n < 0 && errno != EINTR) return Ready::kClosed;
      if (n <= 0) continue;
      if (p[1].revents & POLLIN) {
        uint64_t count;
        [[maybe_unused]] const ssize_t r = ::read(c.wake_fd, &count, sizeof count);
        if (quit || c.evict) return Ready::kClosed;
        return Ready::kWoken;
      }
      if (p[0].revents & (events | POLLERR | POLLHUP)) return Ready::kIo;
    }
  }

  // Runs one SSL call until it completes or `deadline_ns` passes; returns its result (> 0), or
  // 0 for a clean close / timeout / error (`why` says which).
  template <typename Call>
  int ssl_call(Connection& c, SSL* ssl, int64_t deadline_ns, Call call, std::string& why) {
    for (;;) {
      ERR_clear_error();
      const int r = call();
      if (r > 0) return r;
      const int e = SSL_get_error(ssl, r);
      short want = 0;
      if (e == SSL_ERROR_WANT_READ)
        want = POLLIN;
      else if (e == SSL_ERROR_WANT_WRITE)
        want = POLLOUT;
      else {
        why = e == SSL_ERROR_ZERO_RETURN ? "closed"
              : e == SSL_ERROR_SYSCALL   ? "connection reset"
                                         : openssl_error();
        return 0;
      }
      Ready w;
      do {
        w = wait(c, want, deadline_ns);
      } while (w == Ready::kWoken);  // the outbox waits for the next read loop
      if (w == Ready::kTimeout) {
        why = "timeout";
        return 0;
      }
      if (w == Ready::kClosed) {
        why = "closed";
        return 0;
      }
    }
  }

  bool write_all(Connection& c, SSL* ssl, const void* data, size_t n, int64_t deadline_ns) {
    const char* p = static_cast<const char*>(data);
    std::string why;
    while (n > 0) {
      const int chunk = static_cast<int>(std::min<size_t>(n, 1 << 20));
      const int w = ssl_call(
          c, ssl, deadline_ns, [&] { return SSL_write(ssl, p, chunk); }, why);
      if (w <= 0) return false;
      p += w;
      n -= static_cast<size_t>(w);
    }
    return true;
  }

  // Before the upgrade every write also keeps to the connection's one deadline.
  int64_t pre_upgrade_write_deadline(const Connection& c) const {
    return std::min(c.accepted_ns + options.handshake_timeout_ms * kMsNs,
                    monotonic_ns() + options.write_timeout_ms * kMsNs);
  }

  // `deadline_ns` 0: the connection's (pre_upgrade_write_deadline).
  bool respond(Connection& c, SSL* ssl, const char* status, const char* type, std::string_view body,
               int64_t deadline_ns = 0) {
    const std::string head = std::string("HTTP/1.1 ") + status + "\r\nContent-Type: " + type +
                             "\r\nContent-Length: " + std::to_string(body.size()) +
                             "\r\nCache-Control: no-store\r\nConnection: close\r\n\r\n";
    const int64_t deadline = deadline_ns ? deadline_ns : pre_upgrade_write_deadline(c);
    return write_all(c, ssl, head.data(), head.size(), deadline) &&
           write_all(c, ssl, body.data(), body.size(), deadline);
  }

  // --- Who drives -----------------------------------------------------------------------------

  static std::string role_message(const std::string& role, const std::string& by) {
    std::string m = "{\"type\":\"role\",\"role\":\"" + role + "\"";
    if (!by.empty()) m += ",\"by\":\"" + by + "\"";
    return m + "}";
  }

  // Tells every page its role after the driver changed (mutex held). `taken_from`: the page
  // that lost the robot to an explicit take-over.
  void announce_roles(int taken_from) {
    const Connection* driver = nullptr;
    for (auto& c : connections)
      if (c.id == active_session) driver = &c;
    for (auto& c : connections) {
      if (!c.upgraded || c.done) continue;
      std::string role;
      if (c.id == active_session)
        role = "driving";
      else if (!driver)
        role = "free";
      // Lost to a take-over stays so while anyone drives: such a page retakes only explicitly.
      else
        role = c.id == taken_from || c.role == "taken_over" ? "taken_over" : "other";
      const std::string m =
          role_message(role, driver && c.id != active_session ? driver->peer : "");
      if (role == c.role && role != "taken_over") continue;
      c.role = role;
      c.outbox.push_back(m);
      wake(c);
    }
  }

  Connection* find(int id) {  // mutex held
    for (auto& c : connections)
      if (c.id == id) return &c;
    return nullptr;
  }

  // An XR frame from connection `c`. The page that streams owns the robot: a frame from another
  // page is dropped while the driver streams; it takes over only when the driver has been silent
  // for options.owner_idle_ms (unless it lost the robot to an explicit take-over), or on its
  // page's explicit take-over.
  void receive_frame(Connection& c, xr::XrFrame&& f) {
    std::string told;
    {
      std::lock_guard lock(mutex);
      const int64_t now = monotonic_ns();
      Connection* driver = find(active_session);
      if (driver != &c) {
        const bool driver_idle = !driver || driver->last_frame_ns == 0 ||
                                 now - driver->last_frame_ns > options.owner_idle_ms * kMsNs;
        // A page whose robot was taken over explicitly takes it back only explicitly.
        if (!driver_idle || c.role == "taken_over") {
          c.last_frame_ns = now;
          ++stats.frames_not_driving;
          return;
        }
        told = c.peer + " now drives the robot" +
               (driver ? " (" + driver->peer + " had stopped streaming)" : std::string());
        active_session = c.id;
        announce_roles(-1);
      }
      c.last_frame_ns = now;
      latest = std::move(f);
      ++stats.messages;
    }
    frame_arrived.notify_all();
    if (!told.empty()) event(told);
  }

  void take_over(Connection& c) {
    std::string told;
    {
      std::lock_guard lock(mutex);
      if (active_session == c.id) return;
      Connection* driver = find(active_session);
      const int from = active_session;
      active_session = c.id;
      c.last_frame_ns = monotonic_ns();  // a grace of owner_idle_ms to start streaming
      latest.reset();                    // the old driver's last frame steers no more
      ++stats.take_overs;
      announce_roles(from);
      told = c.peer + " took the robot over" + (driver ? " from " + driver->peer : std::string()) +
             " (on its page)";
    }
    event(told);
  }

  void leave(Connection& c) {  // mutex held
    if (active_session == c.id) {
      active_session = -1;
      latest.reset();
      announce_roles(-1);
    }
  }

  // --- Serving --------------------------------------------------------------------------------

  struct Request : http::Request {
    std::string rest;  // bytes after the header (the first WebSocket frames)
  };

  // Reads the request header; throws naming what went wrong (http::HttpError: answer it).
  Request read_request(Connection& c, SSL* ssl, int64_t deadline_ns) {
    std::string req;
    char buf[4096];
    size_t head = 0;
    while ((head = http::header_size(req)) == 0) {
      if (req.size() > http::kMaxHeaderBytes)
        throw http::HttpError("431 Request Header Fields Too Large",
                              "HTTP request header over 16 KiB");
      std::string why;
      const int n = ssl_call(
          c, ssl, deadline_ns, [&] { return SSL_read(ssl, buf, sizeof buf); }, why);
      if (n <= 0) {
        if (why == "timeout" && req.empty())
          throw IdleError();  // a browser's spare (preconnected) socket
        if (why == "timeout")
          throw DeadlineError("no complete HTTP request within " +
                              std::to_string(options.handshake_timeout_ms) + " ms");
        throw std::runtime_error("connection " + why + " before a full HTTP request");
      }
      req.append(buf, static_cast<size_t>(n));
    }
    Request r;
    static_cast<http::Request&>(r) = http::parse_request(std::string_view(req).substr(0, head));
    r.rest = req.substr(head);
    return r;
  }

  struct DeadlineError : std::runtime_error {
    using std::runtime_error::runtime_error;
  };
  // Closed at the deadline without having sent a byte of a request: browsers open such spare
  // connections ahead of need. Counted, not told.
  struct IdleError {};

  void refuse(Connection& c, const std::string& what) {
    {
      std::lock_guard lock(mutex);
      ++stats.refused;
    }
    limited_event("refused", "refused " + what + " from " + c.peer +
                                 ": wrong or missing session token (a page from before a restart? "
                                 "it is told to reload)");
  }

  // The connection thread's body: nothing leaves it (an exception here would end the process).
  void serve_guarded(Connection& c) {
    try {
      serve(c);
    } catch (...) {
      if (!c.done) release(c);
    }
  }

  // The end of a connection: it drives no more, its socket closes, the accept thread may join it.
  void release(Connection& c) {
    int fd;
    {
      std::lock_guard lock(mutex);
      leave(c);
      c.upgraded = false;
      fd = c.fd;
      c.fd = -1;
    }
    if (fd >= 0) ::close(fd);
    c.done = true;  // the last touch of `c`: the accept thread may join and free it now
  }

  void serve(Connection& c) {
    SSL* ssl = SSL_new(ctx);
    if (!ssl) return release(c);
    SSL_set_fd(ssl, c.fd);
    SSL_set_mode(ssl, SSL_MODE_ACCEPT_MOVING_WRITE_BUFFER | SSL_MODE_ENABLE_PARTIAL_WRITE);
    // One deadline from accept to a complete request: the TLS handshake and the header share it.
    const int64_t deadline = c.accepted_ns + options.handshake_timeout_ms * kMsNs;
    bool session = false, tls = false;
    try {
      std::string why;
      if (ssl_call(
              c, ssl, deadline, [&] { return SSL_accept(ssl); }, why) <= 0) {
        if (why == "timeout" && BIO_number_read(SSL_get_rbio(ssl)) == 0)
          throw IdleError();  // not a byte came
        if (why == "timeout")
          throw DeadlineError("no TLS handshake within " +
                              std::to_string(options.handshake_timeout_ms) + " ms");
        throw std::runtime_error("TLS handshake failed (" + why + ")");
      }
      tls = true;
      {
        std::lock_guard lock(mutex);
        ++stats.connections;
      }
      Request r = read_request(c, ssl, deadline);
      const bool token = token_ok(http::query_param(r.target, "token"));
      if (token) {
        std::lock_guard lock(mutex);
        if (c.evict) throw std::runtime_error("evicted");
        c.authenticated = true;  // the token holder's request is never evicted
      }
      if (r.method != "GET") {
        respond(c, ssl, "405 Method Not Allowed", "text/plain", "omnidp: GET only\n");
      } else if (r.path == "/favicon.ico") {
        respond(c, ssl, "204 No Content", "image/x-icon", "");
      } else if (r.path == "/" || r.path == "/index.html") {
        if (!token) {
          refuse(c, "the page");
          respond(c, ssl, "403 Forbidden", "text/plain",
                  "omnidp: missing or wrong session token: open the URL omnidp teleop printed\n");
        } else {
          respond(c, ssl, "200 OK", "text/html; charset=utf-8",
                  options.page.empty() ? webxr_page() : std::string_view(options.page));
        }
      } else if (r.path == "/session") {
        // The page asks after a lost WebSocket whether its token still holds (a browser does
        // not show a script why an upgrade was refused).
        if (!token) {
          refuse(c, "a page's session check");
          respond(c, ssl, "403 Forbidden", "application/json",
                  "{\"ok\":false,\"error\":\"this page's session token is no longer valid: omnidp "
                  "teleop was "
                  "restarted. Open the URL it printed (or reload with the new token).\"}\n");
        } else {
          respond(c, ssl, "200 OK", "application/json", "{\"ok\":true}\n");
        }
      } else if (r.path == "/ws") {
        const auto key = r.headers.find("sec-websocket-key");
        if (lower(r.headers["upgrade"]) != "websocket" || key == r.headers.end()) {
          respond(c, ssl, "400 Bad Request", "text/plain", "expected a WebSocket upgrade\n");
        } else if (!token) {
          refuse(c, "a WebSocket");
          respond(c, ssl, "403 Forbidden", "text/plain", "missing or wrong session token\n");
        } else {
          // The slot is counted and reserved at once: concurrent upgrades cannot overfill it.
          bool reserved = false;
          std::string driver;
          {
            std::lock_guard lock(mutex);
            size_t open_sessions = 0;
            for (const auto& o : connections) open_sessions += o.upgraded && !o.done;
            if (open_sessions < options.max_sessions) {
              reserved = true;
              c.upgraded = true;
              const Connection* d = find(active_session);
              c.role = d ? "other" : "free";
              driver = d ? d->peer : "";
              c.outbox.push_back(role_message(c.role, driver));  // sent after the 101
            }
          }
          if (!reserved) {
            respond(c, ssl, "503 Service Unavailable", "text/plain",
                    "omnidp: too many pages are connected: close one\n");
            limited_event("full", "refused a page from " + c.peer + ": " +
                                      std::to_string(options.max_sessions) +
                                      " pages are connected already");
          } else {
            const std::string answer =
                "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\n"
                "Connection: Upgrade\r\nSec-WebSocket-Accept: " +
                ws::accept_key(key->second) + "\r\n\r\n";
            if (write_all(c, ssl, answer.data(), answer.size(), pre_upgrade_write_deadline(c))) {
              session = true;
              {
                std::lock_guard lock(mutex);
                ++stats.sessions;
              }
              event("page connected from " + c.peer +
                    (driver.empty()
                         ? std::string()
                         : " (" + driver + " drives: this page watches until it takes over)"));
              std::string reason;
              if (options.send_buffer_bytes > 0)
                setsockopt(c.fd, SOL_SOCKET, SO_SNDBUF, &options.send_buffer_bytes,
                           sizeof options.send_buffer_bytes);
              try {
                websocket_loop(c, ssl, std::move(r.rest));
              } catch (const std::exception& e) {
                reason = std::string(": ") + e.what();
              }
              if (!quit) event("page disconnected (" + c.peer + reason + ")");
            }
          }
        }
      } else if (options.handler && token) {
        std::optional<HttpAnswer> a;
        try {
          a = options.handler(r);
        } catch (const std::exception& e) {
          a = HttpAnswer{"500 Internal Server Error", "text/plain", std::string(e.what()) + "\n"};
        }
        // The answer may have taken longer than the request's deadline to make.
        if (a)
          respond(c, ssl, a->status.c_str(), a->content_type.c_str(), a->body,
                  monotonic_ns() + options.write_timeout_ms * kMsNs);
        else
          respond(c, ssl, "404 Not Found", "text/plain", "not found\n");
      } else if (options.handler) {
        refuse(c, "a request for " + r.path);
        respond(c, ssl, "403 Forbidden", "text/plain", "missing or wrong session token\n");
      } else {
        respond(c, ssl, "404 Not Found", "text/plain", "not found\n");
      }
    } catch (const http::HttpError& e) {
      {
        std::lock_guard lock(mutex);
        ++stats.bad_requests;
      }
      respond(c, ssl, e.status(), "text/plain", std::string("omnidp: ") + e.what() + "\n");
      if (!quit)
        limited_event("bad request", c.peer + ": " + e.what() + " (answered " + e.status() + ")");
    } catch (const IdleError&) {
      std::lock_guard lock(mutex);
      ++stats.idle_closed;
    } catch (const DeadlineError& e) {
      {
        std::lock_guard lock(mutex);
        ++stats.timed_out;
      }
      if (!quit) limited_event("deadline", c.peer + ": " + e.what() + ": closed");
    } catch (const std::exception& e) {
      if (!quit && !c.evict)
        limited_event(session ? "session" : "connection", c.peer + ": " + e.what());
    }
    if (c.evict) {
      // A browser shows an answer, not a reset: one non-blocking try (the socket's buffer takes
      // it).
      if (tls && !session) {
        static constexpr std::string_view busy =
            "HTTP/1.1 503 Service Unavailable\r\nContent-Type: text/plain\r\nContent-Length: "
            "62\r\nRetry-After: 1\r\n"
            "Connection: close\r\n\r\nomnidp: too many connections are opening at once: reload "
            "soon\n";
        ERR_clear_error();
        SSL_write(ssl, busy.data(), static_cast<int>(busy.size()));
      }
      limited_event("evicted", "closed a slow connection from " + c.peer +
                                   " to make room (pending connections are full)");
    }
    if (!c.evict && !quit) SSL_shutdown(ssl);  // best effort, non-blocking
    SSL_free(ssl);
    release(c);
  }

  // After our close frame: read and drop what the peer still sends (the rest of an oversized
  // frame, its own close) for up to 1 s or 1 MiB. Closing a socket with unread bytes resets the
  // connection, and a reset can discard our close frame before the peer has read it.
  void linger(Connection& c, SSL* ssl) {
    char buf[16384];
    size_t dropped = 0;
    const int64_t deadline = monotonic_ns() + 1000 * kMsNs;
    std::string why;
    while (dropped < (1u << 20)) {
      const int n = ssl_call(
          c, ssl, deadline, [&] { return SSL_read(ssl, buf, sizeof buf); }, why);
      if (n <= 0) return;
      dropped += static_cast<size_t>(n);
    }
  }

  // What a page's connection writes, one whole WebSocket frame at a time, without blocking:
  // its reads go on while a large frame (a cloud) drains. Control frames (pongs, pings) first,
  // then the outbox (roles, in order), then the view channels in turn (newest only).
  struct Writer {
    std::deque<std::string> control, queued;
    std::shared_ptr<const std::string> frame;  // being written
    size_t offset = 0;
    bool view = false;
    size_t next_channel = 0;  // round robin: a stream of clouds cannot starve the HUD
    int64_t progress_ns = 0;  // the last byte written (or the frame's start)
    short want = 0;           // POLLOUT (or POLLIN) while SSL_write waits for the socket
    bool idle() const { return !frame && control.empty() && queued.empty(); }
  };

  // Takes the next frame to write (mutex not held; takes it for the shared parts).
  void next_frame(Connection& c, Writer& w) {
    if (w.frame) return;
    auto take = [&w](std::deque<std::string>& q) {
      w.frame = std::make_shared<const std::string>(std::move(q.front()));
      q.pop_front();
      w.view = false;
    };
    {
      std::lock_guard lock(mutex);
      for (auto& m : c.outbox) {
        const auto f = ws::encode_frame(ws::Opcode::kText, m);
        w.queued.emplace_back(f.begin(), f.end());
      }
      c.outbox.clear();
      if (w.control.empty() && w.queued.empty()) {
        for (size_t i = 0; i < kViewChannels && !w.frame; ++i) {
          const size_t ch = (w.next_channel + i) % kViewChannels;
          if (!c.view[ch]) continue;
          w.frame = std::move(c.view[ch]);
          c.view[ch].reset();
          w.view = true;
          w.next_channel = ch + 1;
        }
      }
    }
    if (!w.frame && !w.control.empty()) take(w.control);
    if (!w.frame && !w.queued.empty()) take(w.queued);
    w.offset = 0;
    w.want = 0;
    w.progress_ns = monotonic_ns();
  }

  // Writes what the socket takes now. False: the connection is closed or broken.
  bool write_some(Connection& c, SSL* ssl, Writer& w) {
    for (;;) {
      next_frame(c, w);
      if (!w.frame) return true;
      const std::string& f = *w.frame;
      // A retried SSL_write gets the same arguments: the same offset, the same length.
      const int chunk = static_cast<int>(std::min<size_t>(f.size() - w.offset, 1 << 16));
      ERR_clear_error();
      const int n = SSL_write(ssl, f.data() + w.offset, chunk);
      if (n <= 0) {
        const int e = SSL_get_error(ssl, n);
        if (e == SSL_ERROR_WANT_WRITE || e == SSL_ERROR_WANT_READ) {
          w.want = e == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
          if (monotonic_ns() - w.progress_ns > options.write_timeout_ms * kMsNs)
            throw std::runtime_error("the page stopped reading (nothing written for " +
                                     std::to_string(options.write_timeout_ms) + " ms)");
          return true;
        }
        return false;
      }
      w.want = 0;
      w.offset += static_cast<size_t>(n);
      w.progress_ns = monotonic_ns();
      if (w.offset < f.size()) continue;
      if (w.view) {
        std::lock_guard lock(mutex);
        ++stats.view_messages;
        stats.view_bytes += f.size();
      }
      w.frame.reset();
    }
  }

  // Writes everything pending (before a close frame), up to the write timeout.
  bool drain(Connection& c, SSL* ssl, Writer& w) {
    while (!w.idle()) {
      if (!write_some(c, ssl, w)) return false;
      if (w.idle()) break;
      if (wait(c, w.want ? w.want : POLLOUT, w.progress_ns + options.write_timeout_ms * kMsNs) ==
          Ready::kClosed)
        return false;
    }
    return true;
  }

  void websocket_loop(Connection& c, SSL* ssl, std::string pending) {
    std::vector<uint8_t> in(pending.begin(), pending.end());
    ws::MessageAssembler assembler(options.max_message_bytes);
    Writer writer;
    auto control = [&writer](ws::Opcode op, std::string_view payload) {
      const auto f = ws::encode_frame(op, payload);
      writer.control.emplace_back(f.begin(), f.end());
    };
    char buf[16384];
    int64_t last_heard = monotonic_ns(), next_ping = last_heard + options.ping_interval_ms * kMsNs;
    for (;;) {
      // What is there to write (roles, view messages, pongs), as far as the socket takes it.
      if (!write_some(c, ssl, writer)) return;
      size_t used = 0;
      try {
        for (;;) {
          const auto frame = ws::parse_frame(std::span<const uint8_t>(in).subspan(used),
                                             options.max_message_bytes);
          if (!frame) break;
          used += frame->size;
          last_heard = monotonic_ns();  // a complete frame (a message, a pong): the page is alive
          const auto ev = assembler.add(*frame);
          if (!ev) continue;
          switch (ev->kind) {
            case ws::Event::Kind::kPing:
              control(ws::Opcode::kPong, ev->payload);
              break;
            case ws::Event::Kind::kClose: {  // echo the code (none given: none echoed)
              const auto close = ev->close_code == 1005 ? ws::encode_frame(ws::Opcode::kClose, "")
                                                        : ws::encode_close(ev->close_code, "");
              writer.control.emplace_back(close.begin(), close.end());
              drain(c, ssl, writer);
              return;
            }
            case ws::Event::Kind::kText:
              receive(c, ev->payload);
              break;
            case ws::Event::Kind::kPong:
              break;  // only proof of life
          }
        }
      } catch (const ws::ProtocolError& e) {
        {
          std::lock_guard lock(mutex);
          ++stats.protocol_errors;
        }
        const auto close = ws::encode_close(e.code(), e.what());
        writer.control.emplace_back(close.begin(), close.end());
        if (drain(c, ssl, writer)) linger(c, ssl);
        throw std::runtime_error(std::string(e.what()) + " (closed with " +
                                 std::to_string(e.code()) + ")");
      }
      in.erase(in.begin(), in.begin() + static_cast<long>(used));
      // Read what is there; then wait for more, room to write, a wake-up, or the next ping.
      ERR_clear_error();
      const int n = SSL_read(ssl, buf, sizeof buf);
      if (n > 0) {  // bytes alone are no sign of life: a frame trickled byte by byte is not
        in.insert(in.end(), buf, buf + n);
        continue;
      }
      const int e = SSL_get_error(ssl, n);
      if (e != SSL_ERROR_WANT_READ && e != SSL_ERROR_WANT_WRITE) return;  // closed or reset
      const int64_t now = monotonic_ns();
      // A page answers pings even outside an XR session: no complete frame is a dead link.
      if (now - last_heard > options.dead_link_ms * kMsNs)
        throw std::runtime_error("nothing heard for " + std::to_string(options.dead_link_ms) +
                                 " ms (dead link)");
      if (now >= next_ping) {
        next_ping = now + options.ping_interval_ms * kMsNs;
        control(ws::Opcode::kPing, "omnidp");
        continue;
      }
      short events = e == SSL_ERROR_WANT_WRITE ? POLLOUT : POLLIN;
      if (writer.frame) events |= writer.want ? writer.want : POLLOUT;
      int64_t until = std::min(next_ping, last_heard + options.dead_link_ms * kMsNs + kMsNs);
      if (writer.frame)
        until = std::min(until, writer.progress_ns + options.write_timeout_ms * kMsNs + kMsNs);
      const Ready w = wait(c, events, until);
      if (w == Ready::kClosed) return;
    }
  }

  void receive(Connection& c, const std::string& text) {
    const int64_t t = omnidp::host_time_ns();
    try {
      auto msg = parse_page_message(text, t);
      if (auto* f = std::get_if<xr::XrFrame>(&msg)) {
        f->t_ns = t;  // receipt on the host clock, whatever the headset's clock says
        receive_frame(c, std::move(*f));
      } else if (const auto& control = std::get<XrControl>(msg); control.type == "view") {
        std::lock_guard lock(mutex);
        c.cloud = control.cloud;
        c.view[static_cast<size_t>(ViewChannel::kCloudFull)].reset();
        c.view[static_cast<size_t>(ViewChannel::kCloudCropped)].reset();
      } else {
        take_over(c);
      }
    } catch (const XrError& e) {
      uint64_t n;
      {
        std::lock_guard lock(mutex);
        n = ++stats.bad_messages;
        stats.last_error = e.what();
      }
      limited_event("bad message", "bad XR message from " + c.peer + " (" + std::to_string(n) +
                                       " so far): " + e.what());
    }
  }

  void accept_loop() {
    while (!quit) {
      pollfd p{listen_fd, POLLIN, 0};
      const int ready = ::poll(&p, 1, 200);
      flush_limited(false);
      if (ready <= 0) continue;
      sockaddr_in addr{};
      socklen_t len = sizeof addr;
      const int fd = ::accept4(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len,
                               SOCK_CLOEXEC | SOCK_NONBLOCK);
      if (fd < 0) {  // out of descriptors, ...: do not spin
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        continue;
      }
      const int wake_fd = ::eventfd(0, EFD_CLOEXEC | EFD_NONBLOCK);
      if (wake_fd < 0) {
        ::close(fd);
        continue;
      }
      char ip[INET_ADDRSTRLEN] = "?";
      inet_ntop(AF_INET, &addr.sin_addr, ip, sizeof ip);
      std::list<Connection> finished;
      std::unique_lock lock(mutex);
      finished = take_finished();
      if (quit) {
        lock.unlock();
        join_all(finished);
        ::close(fd);
        ::close(wake_fd);
        break;
      }
      // Connections that have not yet shown the token are bounded; a new one makes room by
      // closing the oldest of them, so slow or silent peers can never lock the headset out.
      size_t pending = 0;
      Connection* oldest = nullptr;
      for (auto& o : connections)
        if (!o.authenticated && !o.done && !o.evict) {
          ++pending;
          if (!oldest || o.accepted_ns < oldest->accepted_ns) oldest = &o;
        }
      if (pending >= options.max_pending && oldest) {
        oldest->evict = true;
        ++stats.evicted;
        wake(*oldest);
      }
      Connection& c = connections.emplace_back();
      c.id = next_id++;
      c.fd = fd;
      c.wake_fd = wake_fd;
      c.peer = ip;
      c.accepted_ns = monotonic_ns();
      try {
        c.thread = std::thread([this, &c] { serve_guarded(c); });
      } catch (const std::system_error&) {  // no thread to be had (limits): refuse this one
        connections.pop_back();
        ::close(fd);
        ::close(wake_fd);
      }
      lock.unlock();
      join_all(finished);
    }
  }
};

WebXrServer::WebXrServer(const WebXrServerOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.options = options;
  if (m.options.cert_dir.empty()) m.options.cert_dir = default_cert_dir();
  if (m.options.token.empty()) {
    unsigned char r[16];
    if (RAND_bytes(r, sizeof r) != 1)
      throw std::runtime_error("no randomness for the session token");
    char hex[33];
    for (int i = 0; i < 16; ++i) std::snprintf(hex + 2 * i, 3, "%02x", r[i]);
    m.options.token = hex;
  }
  check_token(m.options.token);
  std::signal(SIGPIPE, SIG_IGN);  // a headset that vanishes must not kill the session
  m.certificate = ensure_self_signed_certificate(m.options.cert_dir, m.options.host);
  m.ctx = SSL_CTX_new(TLS_server_method());
  if (!m.ctx) throw std::runtime_error("TLS: " + openssl_error());
  SSL_CTX_set_min_proto_version(m.ctx, TLS1_2_VERSION);
  const auto cert = m.options.cert_dir / "cert.pem", key = m.options.cert_dir / "key.pem";
  if (SSL_CTX_use_certificate_file(m.ctx, cert.c_str(), SSL_FILETYPE_PEM) != 1 ||
      SSL_CTX_use_PrivateKey_file(m.ctx, key.c_str(), SSL_FILETYPE_PEM) != 1 ||
      SSL_CTX_check_private_key(m.ctx) != 1) {
    const std::string e = openssl_error();
    SSL_CTX_free(m.ctx);
    throw std::runtime_error(cert.string() + " / " + key.string() + ": unusable (" + e +
                             "); delete both to make a new pair");
  }
  m.listen_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  const int one = 1;
  setsockopt(m.listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(m.options.port);
  if (inet_pton(AF_INET, m.options.host.c_str(), &addr.sin_addr) != 1) {
    ::close(m.listen_fd);
    SSL_CTX_free(m.ctx);
    throw std::invalid_argument("WebXR --listen: '" + m.options.host + "' is not an IPv4 address");
  }
  if (::bind(m.listen_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(m.listen_fd, 8) != 0) {
    const std::string e = std::strerror(errno);
    ::close(m.listen_fd);
    SSL_CTX_free(m.ctx);
    throw std::runtime_error("WebXR: cannot listen on " + m.options.host + ":" +
                             std::to_string(m.options.port) + " (" + e + ")");
  }
  socklen_t len = sizeof addr;
  getsockname(m.listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
  m.port = ntohs(addr.sin_port);
  m.accept_thread = std::thread([this] { impl_->accept_loop(); });
}

WebXrServer::~WebXrServer() {
  Impl& m = *impl_;
  m.quit = true;
  if (m.accept_thread.joinable()) m.accept_thread.join();
  {
    std::lock_guard lock(m.mutex);
    for (auto& c : m.connections) Impl::wake(c);  // their waits end at once
  }
  for (auto& c : m.connections) {  // the list no longer changes: accept has ended
    if (c.thread.joinable()) c.thread.join();
    ::close(c.wake_fd);
  }
  m.flush_limited(true);
  ::close(m.listen_fd);
  SSL_CTX_free(m.ctx);
}

std::optional<xr::XrFrame> WebXrServer::latest(int64_t) {
  std::lock_guard lock(impl_->mutex);
  return impl_->latest;
}

bool WebXrServer::wait_for_frame(int64_t after_t_ns, int64_t deadline_mono_ns) {
  // steady_clock reads CLOCK_MONOTONIC, as monotonic_ns() does.
  const std::chrono::steady_clock::time_point deadline{std::chrono::nanoseconds(deadline_mono_ns)};
  std::unique_lock lock(impl_->mutex);
  return impl_->frame_arrived.wait_until(
      lock, deadline, [&] { return impl_->latest && impl_->latest->t_ns > after_t_ns; });
}

std::string WebXrServer::url() const {
  std::string host = impl_->options.host;
  if (host == "0.0.0.0") {
    host = "127.0.0.1";
    for (const auto& i : robot::list_interfaces())
      if (!i.loopback && i.up && !i.ipv4.empty()) {
        host = i.ipv4;
        break;
      }
  }
  return "https://" + host + ":" + std::to_string(impl_->port) + "/?token=" + impl_->options.token;
}

uint16_t WebXrServer::port() const { return impl_->port; }
const std::string& WebXrServer::token() const { return impl_->options.token; }
const CertificateResult& WebXrServer::certificate() const { return impl_->certificate; }

WebXrStats WebXrServer::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

void WebXrServer::flush_events() { impl_->flush_limited(true); }

namespace {
bool wants(const std::string& cloud, ViewChannel channel) {
  switch (channel) {
    case ViewChannel::kCloudFull:
      return cloud == "full";
    case ViewChannel::kCloudCropped:
      return cloud == "cropped";
    case ViewChannel::kRobot:
    case ViewChannel::kHud:
      return true;
  }
  return false;
}
}  // namespace

void WebXrServer::publish_view(ViewChannel channel, std::string_view payload) {
  const bool binary = channel == ViewChannel::kCloudFull || channel == ViewChannel::kCloudCropped;
  const auto frame = ws::encode_frame(binary ? ws::Opcode::kBinary : ws::Opcode::kText, payload);
  const auto shared = std::make_shared<const std::string>(frame.begin(), frame.end());
  const auto ch = static_cast<size_t>(channel);
  std::lock_guard lock(impl_->mutex);
  for (auto& c : impl_->connections) {
    if (!c.upgraded || c.done || !wants(c.cloud, channel)) continue;
    if (c.view[ch]) ++impl_->stats.view_replaced;
    c.view[ch] = shared;
    Impl::wake(c);
  }
}

bool WebXrServer::view_wanted(ViewChannel channel) const {
  std::lock_guard lock(impl_->mutex);
  for (const auto& c : impl_->connections)
    if (c.upgraded && !c.done && wants(c.cloud, channel)) return true;
  return false;
}

void WebXrServer::on_event(std::function<void(const std::string&)> callback) {
  std::vector<std::string> early;
  {
    std::lock_guard lock(impl_->mutex);
    early.swap(impl_->early_events);
    impl_->event_cb = callback;
  }
  if (callback)
    for (const auto& e : early) callback(e);
}

}  // namespace omnidp::xr
