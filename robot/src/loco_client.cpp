#include "omnidp/robot/loco_client.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <map>
#include <mutex>
#include <thread>

#include "omnidp/clock.hpp"

namespace omnidp::robot {
namespace {
int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}
}  // namespace

struct LocoClient::Impl {
  DdsWire* wire = nullptr;
  LocoClientOptions options;
  std::string request_topic, response_topic;
  mutable std::mutex mutex;
  std::condition_variable answered;
  int64_t last_id = 0;
  struct Pending {
    int64_t api_id = 0;
    int64_t sent_ns = 0;
    bool waited = false;  // a blocking call() takes its own answer
  };
  std::map<int64_t, Pending> pending;
  std::map<int64_t, LocoReply> done;  // answers for call()
  std::vector<LocoReply> ready;       // answers for poll()
  LocoClientStats stats;

  // Ids as the SDK makes them (a monotonic clock in ns), strictly increasing.
  int64_t next_id() {
    last_id = std::max(last_id + 1, monotonic_ns());
    return last_id;
  }

  int64_t send(int32_t api_id, const std::string& parameter, bool waited) {
    ApiRequest r;
    r.api_id = api_id;
    r.parameter = parameter;
    const int64_t now = host_time_ns();
    {
      std::lock_guard lock(mutex);
      r.id = next_id();
      pending[r.id] = {api_id, now, waited};
    }
    if (wire->publish(request_topic, r)) {
      std::lock_guard lock(mutex);
      ++stats.sent;
      return r.id;
    }
    std::lock_guard lock(mutex);
    pending.erase(r.id);
    ++stats.failed;
    LocoReply failed{r.id, api_id, loco::kErrClientSend, "", now};
    if (waited)
      done[r.id] = failed;
    else
      ready.push_back(failed);
    return waited ? r.id : 0;
  }
};

LocoClient::LocoClient(DdsWire& wire, const LocoClientOptions& options)
    : impl_(std::make_shared<Impl>()) {
  if (options.service.empty())
    throw std::invalid_argument("LocoClientOptions::service must not be empty");
  if (options.timeout_ns <= 0)
    throw std::invalid_argument("LocoClientOptions::timeout_ns must be > 0");
  Impl& m = *impl_;
  m.wire = &wire;
  m.options = options;
  m.request_topic = loco::request_topic(options.service);
  m.response_topic = loco::response_topic(options.service);
  wire.advertise_api_request(m.request_topic);
  wire.on_api_response(m.response_topic, [state = impl_](const ApiResponse& r, int64_t) {
    Impl& c = *state;
    {
      std::lock_guard lock(c.mutex);
      auto it = c.pending.find(r.id);
      if (it == c.pending.end() || it->second.api_id != r.api_id) {
        ++c.stats.other_answers;  // another client's (or one that timed out already)
        return;
      }
      ++c.stats.answered;
      if (r.code != loco::kOk) ++c.stats.failed;
      LocoReply reply{r.id, r.api_id, r.code, r.data, it->second.sent_ns};
      if (it->second.waited)
        c.done[r.id] = std::move(reply);
      else
        c.ready.push_back(std::move(reply));
      c.pending.erase(it);
    }
    c.answered.notify_all();
  });
}

LocoClient::~LocoClient() = default;

LocoReply LocoClient::wait_for_service(int64_t timeout_ns) {
  Impl& m = *impl_;
  const int64_t end = monotonic_ns() + timeout_ns;
  for (;;) {
    const int64_t left = end - monotonic_ns();
    if (left <= 0) return {0, loco::kGetFsmId, loco::kErrClientTimeout, "", 0};
    if (m.wire->stats(m.request_topic).matched_readers > 0 &&
        m.wire->stats(m.response_topic).matched_writers > 0) {
      LocoReply r = call(loco::kGetFsmId, "", std::min<int64_t>(left, 100'000'000));
      if (r.code != loco::kErrClientTimeout) return r;
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
}

LocoReply LocoClient::call(int32_t api_id, const std::string& parameter) {
  return call(api_id, parameter, impl_->options.timeout_ns);
}

LocoReply LocoClient::call(int32_t api_id, const std::string& parameter, int64_t timeout_ns) {
  Impl& m = *impl_;
  const int64_t id = m.send(api_id, parameter, true);
  std::unique_lock lock(m.mutex);
  const bool got = m.answered.wait_for(lock, std::chrono::nanoseconds(timeout_ns),
                                       [&] { return m.done.count(id) > 0; });
  if (!got) {
    const int64_t sent = m.pending.count(id) ? m.pending[id].sent_ns : 0;
    m.pending.erase(id);
    ++m.stats.timed_out;
    return {id, api_id, loco::kErrClientTimeout, "", sent};
  }
  LocoReply r = std::move(m.done[id]);
  m.done.erase(id);
  return r;
}

int64_t LocoClient::send(int32_t api_id, const std::string& parameter) {
  return impl_->send(api_id, parameter, false);
}

std::vector<LocoReply> LocoClient::poll(int64_t now_ns) {
  Impl& m = *impl_;
  std::lock_guard lock(m.mutex);
  std::vector<LocoReply> out;
  out.swap(m.ready);
  for (auto it = m.pending.begin(); it != m.pending.end();) {
    if (!it->second.waited && now_ns - it->second.sent_ns > m.options.timeout_ns) {
      out.push_back(
          {it->first, it->second.api_id, loco::kErrClientTimeout, "", it->second.sent_ns});
      ++m.stats.timed_out;
      it = m.pending.erase(it);
    } else {
      ++it;
    }
  }
  std::sort(out.begin(), out.end(),
            [](const LocoReply& a, const LocoReply& b) { return a.id < b.id; });
  return out;
}

std::string LocoClient::describe(const LocoReply& reply) {
  std::optional<int> fsm;
  const bool walking_call =
      reply.api_id == loco::kSetVelocity || reply.api_id == loco::kSetStandHeight;
  if (!reply.ok() && reply.code != loco::kErrClientTimeout && walking_call) {
    const LocoReply f = call(loco::kGetFsmId, "");
    if (f.ok())
      if (auto v = loco::parse_data_number(f.data)) fsm = static_cast<int>(*v);
  }
  return loco::describe_failure(reply.api_id, reply.code, fsm, impl_->options.service);
}

namespace {
void check(LocoClient& c, const LocoReply& r) {
  if (!r.ok()) throw LocoError(c.describe(r), r.code);
}
double number(LocoClient& c, const LocoReply& r) {
  check(c, r);
  const auto v = loco::parse_data_number(r.data);
  if (!v)
    throw LocoError(
        loco::api_name(r.api_id) + ": the answer has no number in \"data\": '" + r.data + "'",
        loco::kErrClientData);
  return *v;
}
}  // namespace

void LocoClient::set_velocity(double vx, double vy, double omega, double duration_s) {
  check(*this, call(loco::kSetVelocity, loco::velocity_parameter({{vx, vy, omega}, duration_s})));
}
void LocoClient::set_stand_height(double h) {
  check(*this, call(loco::kSetStandHeight, loco::data_parameter(h)));
}
void LocoClient::set_fsm_id(int id) {
  check(*this, call(loco::kSetFsmId, loco::data_parameter(id)));
}
int LocoClient::fsm_id() { return static_cast<int>(number(*this, call(loco::kGetFsmId, ""))); }
double LocoClient::stand_height() { return number(*this, call(loco::kGetStandHeight, "")); }

LocoClientStats LocoClient::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}
const LocoClientOptions& LocoClient::options() const { return impl_->options; }

}  // namespace omnidp::robot
