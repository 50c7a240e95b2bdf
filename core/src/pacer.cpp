#include "omnidp/pacer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "omnidp/clock.hpp"

namespace omnidp {

FixedRatePacer::FixedRatePacer(double rate_hz) {
  if (!std::isfinite(rate_hz) || !(rate_hz > 0))
    throw std::invalid_argument("loop rate must be finite and > 0 Hz, is " +
                                std::to_string(rate_hz));
  period_ = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz));
  next_ns_ = monotonic_ns();
}

bool FixedRatePacer::wait() {
  next_ns_ += period_.count();
  const int64_t now = monotonic_ns();
  if (now > next_ns_) {
    ++overruns_;
    next_ns_ = now;
    return false;
  }
  sleep_until_monotonic(next_ns_);
  return true;
}

}  // namespace omnidp
