#include "omnidp/pacer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace omnidp {

FixedRatePacer::FixedRatePacer(double rate_hz) {
  if (!std::isfinite(rate_hz) || !(rate_hz > 0))
    throw std::invalid_argument("loop rate must be finite and > 0 Hz, is " +
                                std::to_string(rate_hz));
  period_ = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz));
  next_ = std::chrono::steady_clock::now();
}

bool FixedRatePacer::wait() {
  next_ += period_;
  const auto now = std::chrono::steady_clock::now();
  if (now > next_) {
    ++overruns_;
    next_ = now;
    return false;
  }
  std::this_thread::sleep_until(next_);
  return true;
}

}  // namespace omnidp
