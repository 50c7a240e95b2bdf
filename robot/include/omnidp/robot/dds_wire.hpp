#pragma once
// One DDS participant speaking the G1's topics with plain C++ messages (Fast DDS inside).

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/robot/unitree_types.hpp"

namespace omnidp::robot {

/// Topic names of the G1 and its Dex3-1 hands, as unitree_sdk2 uses them.
namespace topic {
inline constexpr const char* kLowState = "rt/lowstate";
inline constexpr const char* kLowCmd = "rt/lowcmd";
inline constexpr const char* kArmSdk = "rt/arm_sdk";
inline constexpr const char* kLeftHandState = "rt/dex3/left/state";
inline constexpr const char* kRightHandState = "rt/dex3/right/state";
inline constexpr const char* kLeftHandCmd = "rt/dex3/left/cmd";
inline constexpr const char* kRightHandCmd = "rt/dex3/right/cmd";
inline constexpr const char* kLivoxLidar = "rt/livox/lidar";
inline constexpr const char* kLocoCmd = "rt/omnidp/loco_cmd";
/// The G1's locomotion service ("sport") as unitree_sdk2 names its RPC channels:
/// "rt/api/" + service + "/request" and "/response".
inline constexpr const char* kSportRequest = "rt/api/sport/request";
inline constexpr const char* kSportResponse = "rt/api/sport/response";
}  // namespace topic

/// A DDS set-up failure (participant, interface, topic); what() names the part.
class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct DdsOptions {
  int domain_id = 1;         // 1: simulators (unitree_mujoco convention); 0: the real G1
  std::string iface = "lo";  // interface name ("lo", "eth0") or IPv4 address; "" = all interfaces
  std::vector<std::string> peers;  // extra unicast discovery peers (IPv4); lo adds 127.0.0.1
  std::string participant_name = "omnidp";
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Counters of one topic. Everything dropped is counted, never silently passed on.
struct TopicStats {
  uint64_t received = 0;         // samples delivered to the callback
  uint64_t dropped_crc = 0;      // LowCmd_/LowState_ whose CRC was absent or wrong, on topics
                                 // that require it (all but rt/arm_sdk)
  uint64_t crc_absent = 0;       // delivered although crc = 0 (rt/arm_sdk, as the G1 accepts them)
  uint64_t crc_bad = 0;          // delivered although the CRC was wrong (rt/arm_sdk)
  uint64_t dropped_invalid = 0;  // non-finite values, wrong motor counts
  uint64_t published = 0;
  uint64_t rejected = 0;    // publish() refused (non-finite, negative gains, counts)
  int matched_writers = 0;  // writers currently matched, ours included
  int other_writers = 0;    // writers of other participants on the topic, from discovery
                            // (read or not; a participant killed counts until its lease ends)
  int matched_readers = 0;
  std::string last_problem;  // the latest drop or rejection reason
};

/// Owns one participant; readers and writers are created on first use of a topic.
/// Callbacks run on DDS threads: keep them short (timestamp, copy, enqueue).
class DdsWire {
 public:
  template <typename T>
  using Handler = std::function<void(const T& msg, int64_t receive_t_ns)>;

  /// Creates the participant on `options.domain_id`, restricted to `options.iface`.
  explicit DdsWire(const DdsOptions& options);
  ~DdsWire();
  DdsWire(const DdsWire&) = delete;
  DdsWire& operator=(const DdsWire&) = delete;

  /// Subscribes; samples failing their checks are counted and dropped, not delivered. The CRC
  /// is required on every LowCmd_/LowState_ topic but rt/arm_sdk, where it is only counted.
  void on_low_state(const std::string& topic, Handler<LowState> handler);
  void on_low_command(const std::string& topic, Handler<LowCommand> handler);
  void on_hand_state(const std::string& topic, Handler<HandState> handler);
  void on_hand_command(const std::string& topic, Handler<HandCommand> handler);
  void on_point_cloud(const std::string& topic, Handler<PointCloud2> handler);
  void on_loco_command(const std::string& topic, Handler<LocoCommandMessage> handler);
  void on_api_request(const std::string& topic, Handler<ApiRequest> handler);
  void on_api_response(const std::string& topic, Handler<ApiResponse> handler);

  /// Publishes; LowCommand/LowState get their CRC computed here. Returns false (and counts a
  /// rejection) when the message fails its check; it is then not sent.
  bool publish(const std::string& topic, const LowCommand& msg);
  bool publish(const std::string& topic, const LowState& msg);
  bool publish(const std::string& topic, const HandCommand& msg);
  bool publish(const std::string& topic, const HandState& msg);
  bool publish(const std::string& topic, const PointCloud2& msg);
  bool publish(const std::string& topic, const LocoCommandMessage& msg);
  bool publish(const std::string& topic, const ApiRequest& msg);
  bool publish(const std::string& topic, const ApiResponse& msg);
  /// Creates the writer now rather than at the first publish: an RPC answer written by a writer
  /// the asker has not matched yet is lost (volatile durability), so services and clients
  /// advertise their topics up front.
  void advertise_api_request(const std::string& topic);
  void advertise_api_response(const std::string& topic);
  /// The same for commands: a reader that matches a writer only at its first publish misses
  /// the first messages (discovery takes tens to hundreds of ms).
  void advertise_low_command(const std::string& topic);
  void advertise_hand_command(const std::string& topic);
  void advertise_loco_command(const std::string& topic);
  /// Sends a LowState exactly as given, CRC included (tests of the receiving side).
  bool publish_unchecked(const std::string& topic, const LowState& msg);

  TopicStats stats(const std::string& topic) const;
  const DdsOptions& options() const;
  /// The IPv4 address traffic is restricted to ("" when all interfaces are used).
  const std::string& interface_address() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace omnidp::robot
