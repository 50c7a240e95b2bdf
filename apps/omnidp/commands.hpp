#pragma once
// Each subcommand registers itself on the app; its callback runs it and returns the exit code.

#include <CLI/CLI.hpp>
#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

namespace omnidp::robot {
struct DdsOptions;
}

namespace omnidp::app {

using Run = std::function<int()>;

Run add_info(CLI::App& app);
Run add_recover(CLI::App& app);
Run add_demo(CLI::App& app);
Run add_doctor(CLI::App& app);
Run add_sim(CLI::App& app);
Run add_record(CLI::App& app);
Run add_teleop(CLI::App& app);
Run add_validate(CLI::App& app);
Run add_export(CLI::App& app);
Run add_import(CLI::App& app);
Run add_replay(CLI::App& app);
Run add_infer(CLI::App& app);
Run add_run_policy(CLI::App& app);
Run add_view(CLI::App& app);
Run add_eval(CLI::App& app);
Run add_generate(CLI::App& app);

/// --domain and --iface (cmd_doctor.cpp).
void add_dds_options(CLI::App& cmd, robot::DdsOptions& dds);
/// --robot / --sim (the default: the embedded simulator), --domain and --iface.
void add_robot_or_sim_options(CLI::App& cmd, bool& robot, robot::DdsOptions& dds);
/// `--robot`: the G1's DDS domain (0) and the interface on its network (192.168.123.0/24),
/// unless --domain / --iface were given. Throws std::invalid_argument when no interface is there.
void apply_robot_defaults(const CLI::App& cmd, robot::DdsOptions& dds);

/// "12.3 GB", or "?" when the size could not be read.
std::string gigabytes(const std::optional<uint64_t>& bytes);

/// True when stderr is a terminal (progress output goes there only then).
bool stderr_is_tty();

/// Installs SIGINT/SIGTERM handlers that set the returned flag (a clean end of the command).
const std::atomic<bool>& stop_on_signals();

/// "[HOST:]PORT" of option `option` (for messages): the host is set only when given (unless
/// `host_required`); the port must lie in [min_port, max_port]. Throws std::invalid_argument.
void parse_endpoint(const std::string& text, const char* option, std::string& host, uint16_t& port,
                    bool host_required = false, long min_port = 1, long max_port = 65535);

}  // namespace omnidp::app
