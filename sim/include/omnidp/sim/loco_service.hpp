#pragma once
// The G1's locomotion service ("sport", unitree_sdk2's g1::LocoClient API) as the simulator
// serves it: requests in, answers out, and the velocity and stand height in force. Pure (no
// I/O); SimRunner wires it to rt/api/sport/request and rt/api/sport/response.

#include <array>
#include <cstdint>
#include <optional>

#include "omnidp/robot/unitree_types.hpp"

namespace omnidp::sim {

struct LocoServiceOptions {
  int initial_fsm_id = 500;           // walking: a G1 its operator started with the remote
  double stand_height_min_m = 0.55;   // pelvis height range [m] a SetStandHeight is clamped to
  double stand_height_max_m = 0.793;  // (the SDK's LowStand sends 0, HighStand UINT32_MAX)
  void validate() const;
};

struct LocoServiceStats {
  uint64_t requests = 0;
  uint64_t refused = 0;     // answered with a non-zero code
  uint64_t velocities = 0;  // SetVelocity accepted
  uint64_t heights = 0;     // SetStandHeight accepted
};

class LocoService {
 public:
  explicit LocoService(const LocoServiceOptions& options = {});

  /// Answers one request received at `now_ns` (host clock); nullopt for noreply requests.
  ///  - GetFsmId 7001, GetBalanceMode 7003, GetStandHeight 7005: {"data": value};
  ///    GetSwingHeight 7004: the last SetSwingHeight (3203 before one);
  ///  - SetFsmId 7101: the SDK's ids 0 1 2 3 4 200 500 501 702 706 801, else 7302;
  ///  - SetVelocity 7105: in force for its duration, only in a walking FSM (500, 501, 801;
  ///    else 7301); SetStandHeight 7104: clamped to the range; SetBalanceMode 7102,
  ///    SetSwingHeight 7103, SetSpeedMode 7107: kept;
  ///  - a parameter that does not parse: 3204; anything else (GetFsmMode, GetPhase, arm tasks,
  ///    user control): 3203, not implemented by the simulator.
  std::optional<robot::ApiResponse> handle(const robot::ApiRequest& request, int64_t now_ns);

  /// vx, vy [m/s] (pelvis frame), omega [rad/s] in force at `now_ns`: zero after the duration.
  std::array<double, 3> velocity(int64_t now_ns) const;
  double stand_height_m() const { return stand_height_m_; }  // commanded pelvis height [m]
  int fsm_id() const { return fsm_id_; }
  const LocoServiceStats& stats() const { return stats_; }

 private:
  LocoServiceOptions options_;
  int fsm_id_;
  double stand_height_m_;
  std::array<double, 3> velocity_{};
  int64_t velocity_until_ns_ = 0;
  int balance_mode_ = 0;
  std::optional<double> swing_height_m_;
  int speed_mode_ = 0;
  LocoServiceStats stats_;
};

}  // namespace omnidp::sim
