#pragma once
// The simulator on its own thread inside another omnidp command (teleop, demo, replay,
// run-policy without --robot): the same SimRunner as `omnidp sim`, on the same DDS topics and
// Livox UDP packets, so the command talks to it exactly as to the G1.

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "omnidp/sim/sim_runner.hpp"

namespace omnidp::sim {

class EmbeddedSim {
 public:
  /// Builds the simulator here (errors in the options, the model or DDS throw to the caller),
  /// then runs it on its own thread until stop() or the destructor.
  explicit EmbeddedSim(const SimOptions& options);
  ~EmbeddedSim();  // stop()
  EmbeddedSim(const EmbeddedSim&) = delete;
  EmbeddedSim& operator=(const EmbeddedSim&) = delete;

  /// Ends the simulator's thread and joins it. Idempotent.
  void stop();
  /// Why the simulator's thread ended on its own: the exception it caught (a DdsError, a MuJoCo
  /// failure), never rethrown on that thread. Empty while it runs or after stop().
  std::optional<std::string> error() const;
  /// The running simulator (its thread-safe parts: snapshot(), base_pose()).
  const SimRunner& runner() const { return *runner_; }

 private:
  std::unique_ptr<SimRunner> runner_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::string error_;  // written by the thread before failed_ is set
  std::thread thread_;
};

}  // namespace omnidp::sim
