#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "commands.hpp"
#include "omnidp/robot/link_check.hpp"
#include "omnidp/robot/loco_api.hpp"
#include "omnidp/robot/net_interfaces.hpp"

namespace omnidp::app {
namespace {
struct DoctorConfig {
  robot::DdsOptions dds;
  double wait_s = 3.0;
  bool json = false;
  bool robot = false;
};
}  // namespace

void add_dds_options(CLI::App& cmd, robot::DdsOptions& dds) {
  cmd.add_option("--domain", dds.domain_id, "DDS domain: 0 real G1, 1 simulator")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  cmd.add_option("--iface", dds.iface,
                 "Network interface (name or IPv4) DDS is restricted to; \"\" = all")
      ->capture_default_str();
}

void add_robot_or_sim_options(CLI::App& cmd, bool& robot, robot::DdsOptions& dds) {
  cmd.add_flag(
      "--robot", robot,
      "The G1 on the wire instead of the embedded simulator: DDS domain 0 on the interface with a "
      "192.168.123.x address (unless --domain / --iface)");
  cmd.add_flag(
      "--sim", [&robot](int64_t) { robot = false; }, "The embedded simulator (default)");
  add_dds_options(cmd, dds);
}

void apply_robot_defaults(const CLI::App& cmd, robot::DdsOptions& dds) {
  if (cmd.count("--domain") == 0) dds.domain_id = 0;
  if (cmd.count("--iface") == 0) {
    const auto nic = robot::robot_network_interface(robot::list_interfaces());
    if (!nic)
      throw std::invalid_argument(
          "--robot: no network interface on the G1's network (an address in 192.168.123.0/24): "
          "connect "
          "this computer to the robot, or name the interface with --iface (omnidp doctor lists "
          "them)");
    dds.iface = nic->name;
  }
}

Run add_doctor(CLI::App& app) {
  auto cfg = std::make_shared<DoctorConfig>();
  auto* cmd = app.add_subcommand(
      "doctor",
      "Check the robot link before a session: interfaces, rt/lowstate and hand states, "
      "mode_machine, competing command writers");
  cmd->add_flag("--robot", cfg->robot,
                "Check the G1: DDS domain 0 on the interface with a 192.168.123.x address "
                "(unless --domain / --iface)");
  add_dds_options(*cmd, cfg->dds);
  cmd->add_option("--wait", cfg->wait_s, "How long to listen [s]")
      ->check(CLI::Range(0.2, 60.0))
      ->capture_default_str();
  cmd->add_flag("--json", cfg->json, "Machine-readable output");
  return [cfg, cmd]() {
    const auto interfaces = robot::list_interfaces();
    std::string no_robot_network;  // doctor says it after listing the interfaces
    if (cfg->robot) {
      try {
        apply_robot_defaults(*cmd, cfg->dds);
      } catch (const std::invalid_argument& e) {
        no_robot_network = e.what();
      }
    }
    if (!cfg->json) {
      std::cout << "interfaces:\n";
      for (const auto& n : interfaces) {
        char line[160];
        std::snprintf(line, sizeof line, "  %-10s %-16s %s%s%s\n", n.name.c_str(), n.ipv4.c_str(),
                      n.up ? "up" : "down", n.loopback ? " loopback" : "",
                      n.multicast ? " multicast" : "");
        std::cout << line;
      }
    }
    if (!no_robot_network.empty()) {
      if (cfg->json)
        std::cout << nlohmann::json{{"ok", false}, {"problems", {no_robot_network}}}.dump(2)
                  << "\n";
      else
        std::cout << "problem: " << no_robot_network << "\nresult: NOT READY\n";
      return 1;
    }
    if (!cfg->json) {
      std::cout << "DDS: domain " << cfg->dds.domain_id << " on "
                << (cfg->dds.iface.empty() ? std::string("all interfaces") : cfg->dds.iface)
                << "; listening " << cfg->wait_s << " s ...\n"
                << std::flush;
    }
    const robot::LinkReport r = robot::check_link(cfg->dds, cfg->wait_s);
    if (cfg->json) {
      nlohmann::json j;
      j["domain"] = r.domain_id;
      j["interface_address"] = r.interface_address;
      for (const auto& n : interfaces)
        j["interfaces"].push_back({{"name", n.name},
                                   {"ipv4", n.ipv4},
                                   {"up", n.up},
                                   {"loopback", n.loopback},
                                   {"multicast", n.multicast}});
      for (const auto& a : r.states)
        j["topics"][a.topic] = {{"samples", a.samples},
                                {"rate_hz", a.rate_hz},
                                {"first_after_s", a.first_after_s},
                                {"dropped_crc", a.stats.dropped_crc},
                                {"dropped_invalid", a.stats.dropped_invalid}};
      for (const auto& a : r.commands)
        j["commands"][a.topic] = {{"samples", a.samples},
                                  {"rate_hz", a.rate_hz},
                                  {"crc_absent", a.stats.crc_absent},
                                  {"crc_bad", a.stats.crc_bad},
                                  {"dropped_crc", a.stats.dropped_crc},
                                  {"dropped_invalid", a.stats.dropped_invalid}};
      j["mode_machine"] = r.mode_machine;
      j["lowcmd_writers"] = r.lowcmd_writers;
      j["arm_sdk_writers"] = r.arm_sdk_writers;
      j["loco_service"] = {
          {"answered", r.loco_answered},
          {"fsm_id", r.loco_fsm_id},
          {"answer_ms", r.loco_answered ? nlohmann::json(r.loco_answer_ms) : nlohmann::json()}};
      j["problems"] = r.problems;
      j["warnings"] = r.warnings;
      j["ok"] = r.ok();
      std::cout << j.dump(2) << "\n";
      return r.ok() ? 0 : 1;
    }
    std::cout << "  address " << (r.interface_address.empty() ? "(any)" : r.interface_address)
              << "\n";
    for (const auto& a : r.states) {
      char line[200];
      std::snprintf(line, sizeof line,
                    "  %-22s %7llu samples %8.1f Hz  first after %6.3f s  crc errors %llu  "
                    "invalid %llu\n",
                    a.topic.c_str(), static_cast<unsigned long long>(a.samples), a.rate_hz,
                    a.first_after_s, static_cast<unsigned long long>(a.stats.dropped_crc),
                    static_cast<unsigned long long>(a.stats.dropped_invalid));
      std::cout << line;
    }
    for (const auto& a : r.commands) {
      char line[240];
      std::snprintf(line, sizeof line,
                    "  %-22s %7llu samples %8.1f Hz  no crc %llu  wrong crc %llu  dropped %llu  "
                    "invalid %llu\n",
                    a.topic.c_str(), static_cast<unsigned long long>(a.samples), a.rate_hz,
                    static_cast<unsigned long long>(a.stats.crc_absent),
                    static_cast<unsigned long long>(a.stats.crc_bad),
                    static_cast<unsigned long long>(a.stats.dropped_crc),
                    static_cast<unsigned long long>(a.stats.dropped_invalid));
      std::cout << line;
    }
    std::cout << "  mode_machine "
              << (r.mode_machine < 0 ? std::string("(no state)") : std::to_string(r.mode_machine))
              << (r.mode_machine == 0 ? " (simulator)" : "") << "\n";
    std::cout << "  other writers: rt/lowcmd " << r.lowcmd_writers << ", rt/arm_sdk "
              << r.arm_sdk_writers << "\n";
    if (r.loco_answered) {
      char line[160];
      const std::string name = robot::loco::fsm_name(r.loco_fsm_id);
      std::snprintf(line, sizeof line,
                    "  locomotion service (rt/api/sport): FSM id %d%s%s%s, answered in %.1f ms\n",
                    r.loco_fsm_id, name.empty() ? "" : " (", name.c_str(), name.empty() ? "" : ")",
                    r.loco_answer_ms);
      std::cout << line;
    } else {
      std::cout << "  locomotion service (rt/api/sport): no answer\n";
    }
    for (const auto& w : r.warnings) std::cout << "warning: " << w << "\n";
    for (const auto& p : r.problems) std::cout << "problem: " << p << "\n";
    std::cout << (r.ok() ? "result: OK\n" : "result: NOT READY\n");
    return r.ok() ? 0 : 1;
  };
}

}  // namespace omnidp::app
