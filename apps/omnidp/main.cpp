// omnidp: one binary, one subcommand per verb. It only wires the libraries together.
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <map>
#include <string>

#include "commands.hpp"
#include "omnidp/version.hpp"

namespace omnidp::app {
bool stderr_is_tty() { return ::isatty(STDERR_FILENO) == 1; }

std::string gigabytes(const std::optional<uint64_t>& bytes) {
  if (!bytes) return "?";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f GB", *bytes / 1e9);
  return b;
}

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }
}  // namespace

const std::atomic<bool>& stop_on_signals() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  return g_stop;
}

void parse_endpoint(const std::string& text, const char* option, std::string& host, uint16_t& port,
                    bool host_required, long min_port, long max_port) {
  const size_t colon = text.rfind(':');
  if (colon == std::string::npos && host_required)
    throw std::invalid_argument(std::string(option) + ": '" + text + "' is not HOST:PORT");
  if (colon != std::string::npos) host = text.substr(0, colon);
  const std::string digits = colon == std::string::npos ? text : text.substr(colon + 1);
  char* end = nullptr;
  const long v = std::strtol(digits.c_str(), &end, 10);
  if (digits.empty() || *end != '\0' || v < min_port || v > max_port)
    throw std::invalid_argument(std::string(option) + ": '" + text + "' has no valid port");
  port = static_cast<uint16_t>(v);
}
}  // namespace omnidp::app

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) then fails the write like a full disk, which the recorder
  // handles (the episode stops cleanly, what was written is kept), instead of killing us.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"omnidp: record, check, convert and replay G1 + MID-360 teleoperation episodes"};
  app.set_version_flag("--version", std::string("omnidp ") + omnidp::kVersion);
  app.require_subcommand(1);
  std::map<CLI::App*, omnidp::app::Run> runs;
  auto add = [&](omnidp::app::Run (*f)(CLI::App&)) {
    const size_t before = app.get_subcommands({}).size();
    omnidp::app::Run run = f(app);
    runs[app.get_subcommands({}).at(before)] = std::move(run);
  };
  add(omnidp::app::add_info);
  add(omnidp::app::add_recover);
  add(omnidp::app::add_demo);
  add(omnidp::app::add_doctor);
  add(omnidp::app::add_sim);
  add(omnidp::app::add_record);
  add(omnidp::app::add_teleop);
  add(omnidp::app::add_validate);
  add(omnidp::app::add_view);
  add(omnidp::app::add_export);
  add(omnidp::app::add_import);
  add(omnidp::app::add_replay);
  add(omnidp::app::add_infer);
  add(omnidp::app::add_run_policy);
  add(omnidp::app::add_generate);
  add(omnidp::app::add_eval);
  // Every error line starts with the command it comes from: "omnidp export: error: ...".
  const auto command_name = [&app] {
    std::string name = "omnidp";
    for (const auto* sub : app.get_subcommands({}))
      if (sub->parsed()) name += " " + sub->get_name();
    return name;
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    // One line naming the command, and where to look.
    const std::string name = command_name();
    const bool unknown_command = name == "omnidp" && argc > 1 && argv[1][0] != '-';
    std::cerr << name << ": error: "
              << (unknown_command ? "'" + std::string(argv[1]) + "' is not a command"
                                  : std::string(e.what()))
              << " (see " << name << " --help)\n";
    return e.get_exit_code();
  }
  try {
    for (auto& [sub, run] : runs)
      if (sub->parsed()) return run();
  } catch (const std::exception& e) {
    std::cerr << command_name() << ": error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
