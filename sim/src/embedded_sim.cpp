#include "omnidp/sim/embedded_sim.hpp"

#include <exception>

namespace omnidp::sim {

EmbeddedSim::EmbeddedSim(const SimOptions& options)
    : runner_(std::make_unique<SimRunner>(options)) {
  thread_ = std::thread([this] {
    try {
      runner_->run(stop_);
    } catch (const std::exception& e) {
      error_ = e.what();
      failed_ = true;
    } catch (...) {
      error_ = "unknown exception";
      failed_ = true;
    }
  });
}

EmbeddedSim::~EmbeddedSim() { stop(); }

void EmbeddedSim::stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::optional<std::string> EmbeddedSim::error() const {
  if (!failed_) return std::nullopt;
  return error_;
}

}  // namespace omnidp::sim
