#include "omnidp/robot/link_check.hpp"

#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

#include "omnidp/clock.hpp"
#include "omnidp/robot/loco_client.hpp"

namespace omnidp::robot {
namespace {

struct Arrivals {
  std::mutex mutex;
  uint64_t count = 0;
  int64_t first_ns = 0, last_ns = 0;
  void add(int64_t t) {
    std::lock_guard lock(mutex);
    if (count++ == 0) first_ns = t;
    last_ns = t;
  }
};

}  // namespace

LinkReport check_link(const DdsOptions& options, double listen_s) {
  LinkReport report;
  report.domain_id = options.domain_id;
  const char* topics[] = {topic::kLowState, topic::kLeftHandState, topic::kRightHandState};
  // Before the wire: its readers' callbacks use these until the wire is gone.
  Arrivals arrivals[3], command_arrivals[2];
  std::atomic<int> mode_machine{-1};
  DdsWire wire(options);
  report.interface_address = wire.interface_address();
  const int64_t start_ns = host_time_ns();
  wire.on_low_state(topic::kLowState, [&](const LowState& s, int64_t t) {
    arrivals[0].add(t);
    mode_machine = s.mode_machine;
  });
  wire.on_hand_state(topic::kLeftHandState,
                     [&](const HandState&, int64_t t) { arrivals[1].add(t); });
  wire.on_hand_state(topic::kRightHandState,
                     [&](const HandState&, int64_t t) { arrivals[2].add(t); });
  const char* command_topics[] = {topic::kArmSdk, topic::kLowCmd};
  for (int i = 0; i < 2; ++i)
    wire.on_low_command(command_topics[i],
                        [&, i](const LowCommand&, int64_t t) { command_arrivals[i].add(t); });
  // Other programs' command writers come from discovery (TopicStats::other_writers): no reader
  // needed.
  LocoClient loco(wire);  // discovered during the listening
  std::this_thread::sleep_for(std::chrono::duration<double>(listen_s));
  report.listened_s = listen_s;
  // Found and answering: one more GetFsmId timed on its own (the first answer may include
  // the end of discovery).
  if (loco.wait_for_service(500'000'000).code != loco::kErrClientTimeout) {
    const auto t0 = std::chrono::steady_clock::now();
    const LocoReply r = loco.call(loco::kGetFsmId, "");
    if (r.ok())
      if (auto v = loco::parse_data_number(r.data)) {
        report.loco_answered = true;
        report.loco_fsm_id = static_cast<int>(*v);
        report.loco_answer_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
      }
  }

  auto arrival = [&](const char* name, Arrivals& from) {
    TopicArrival a;
    a.topic = name;
    int64_t first_ns, last_ns;
    {
      std::lock_guard lock(from.mutex);
      a.samples = from.count;
      first_ns = from.first_ns;
      last_ns = from.last_ns;
    }
    if (a.samples > 0) a.first_after_s = (first_ns - start_ns) * 1e-9;
    if (a.samples > 1) a.rate_hz = (a.samples - 1) / ((last_ns - first_ns) * 1e-9);
    a.stats = wire.stats(name);
    return a;
  };
  for (int i = 0; i < 3; ++i) report.states.push_back(arrival(topics[i], arrivals[i]));
  for (int i = 0; i < 2; ++i)
    report.commands.push_back(arrival(command_topics[i], command_arrivals[i]));
  report.mode_machine = mode_machine;
  report.lowcmd_writers = wire.stats(topic::kLowCmd).other_writers;
  report.arm_sdk_writers = wire.stats(topic::kArmSdk).other_writers;

  const std::string where = "domain " + std::to_string(options.domain_id) + " on " +
                            (options.iface.empty() ? std::string("all interfaces") : options.iface);
  const TopicArrival& body = report.states[0];
  if (body.samples == 0) {
    report.problems.push_back(
        "no rt/lowstate on " + where + " within " + std::to_string(listen_s).substr(0, 4) +
        " s: is the robot or `omnidp sim` running, and are --domain (robot 0, simulator 1) and "
        "--iface right?");
    if (body.stats.dropped_crc > 0)
      report.problems.push_back("rt/lowstate samples arrived but all failed their CRC (" +
                                std::to_string(body.stats.dropped_crc) +
                                "): a sender with a different message layout?");
  } else if (body.rate_hz < 250) {
    report.warnings.push_back("rt/lowstate arrives at only " + std::to_string(body.rate_hz) +
                              " Hz (the G1 sends about 500 Hz)");
  }
  for (int i = 1; i < 3; ++i)
    if (report.states[i].samples == 0)
      report.problems.push_back(std::string("no ") + topics[i] + " on " + where +
                                ": Dex3-1 hand not running or not connected?");
  for (const auto& a : report.states) {
    // Both kinds are named: the last problem alone may be either.
    if (a.stats.dropped_crc > 0)
      report.warnings.push_back(a.topic + ": " + std::to_string(a.stats.dropped_crc) +
                                " samples dropped (CRC mismatch)");
    if (a.stats.dropped_invalid > 0)
      report.warnings.push_back(a.topic + ": " + std::to_string(a.stats.dropped_invalid) +
                                " samples dropped (invalid; last: " + a.stats.last_problem + ")");
  }
  const TopicArrival& arm = report.commands[0];
  if (arm.stats.crc_absent + arm.stats.crc_bad > 0)
    report.warnings.push_back(
        "rt/arm_sdk: " + std::to_string(arm.stats.crc_absent) + " samples without a CRC and " +
        std::to_string(arm.stats.crc_bad) +
        " with a wrong one: accepted (the G1 does not check it there; Unitree's example sends 0)");
  const TopicArrival& low = report.commands[1];
  if (low.stats.dropped_crc > 0)
    report.warnings.push_back(
        "rt/lowcmd: " + std::to_string(low.stats.dropped_crc) +
        " samples with no or a wrong CRC (" + low.stats.last_problem +
        "): the G1 ignores them; compute it as unitree_sdk2's crc32_core does");
  if (!report.loco_answered)
    report.warnings.push_back(
        "the locomotion service (rt/api/sport) does not answer GetFsmId: walking from teleop "
        "will not work (the G1 serves it in its sport mode; `omnidp sim` serves it too)");
  else if (!loco::is_walking_fsm(report.loco_fsm_id))
    report.warnings.push_back("the locomotion service says the robot is " +
                              loco::not_walking_text(report.loco_fsm_id) +
                              ": walking commands are refused; use the remote to enter it");
  if (report.lowcmd_writers > 0)
    report.warnings.push_back(std::to_string(report.lowcmd_writers) +
                              " other program(s) already publish rt/lowcmd: two writers fight "
                              "over the motors; stop them before teleoperating");
  if (report.arm_sdk_writers > 0)
    report.warnings.push_back(std::to_string(report.arm_sdk_writers) +
                              " other program(s) already publish rt/arm_sdk: two writers fight "
                              "over the arms; stop them before teleoperating");
  return report;
}

}  // namespace omnidp::robot
