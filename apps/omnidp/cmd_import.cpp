#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/converters/import.hpp"

namespace omnidp::app {

namespace {
struct ImportConfig {
  std::string from;
  std::vector<std::string> dirs;
  std::string out;
  converters::ImportOptions options;
};
}  // namespace

Run add_import(CLI::App& app) {
  auto cfg = std::make_shared<ImportConfig>();
  auto* cmd = app.add_subcommand(
      "import",
      "Turn episodes of another recorder into omnidp episodes (xr-teleoperate: data.json "
      "joint states and actions, no LiDAR; what is missing is marked in the file)");
  cmd->add_option("--from", cfg->from, "Source format")
      ->required()
      ->check(CLI::IsMember({"xr-teleoperate"}));
  cmd->add_option("episodes", cfg->dirs, "Episode directories (each with a data.json)")->required();
  cmd->add_option("--out", cfg->out, "Dataset directory to write into")->required();
  cmd->add_option("--fps", cfg->options.fps,
                  "Frame rate [Hz] for a data.json without info.image.fps (then required); the "
                  "file's own rate always wins");
  cmd->add_option("--operator", cfg->options.operator_name, "Operator stored in the episodes");
  return [cfg]() {
    int n = 0;
    for (const auto& d : cfg->dirs) {
      const auto r = converters::import_xr_teleoperate(d, cfg->out, cfg->options);
      for (const auto& w : r.warnings) std::cerr << "omnidp import: warning: " << w << "\n";
      std::cerr << "omnidp import: " << d << " -> " << r.episode.filename().string() << " ("
                << r.frames << " frames at " << r.fps << " Hz)\n";
      std::cout << r.episode.string() << "\n";
      ++n;
    }
    std::cerr << "omnidp import: " << n << " episodes imported into " << cfg->out << "\n";
    return 0;
  };
}

}  // namespace omnidp::app
