#include <filesystem>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/recovery.hpp"

namespace omnidp::app {

Run add_recover(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "recover",
      "Turn unfinished episode_NNNNNN.h5.partial files into episodes (status=recovered)");
  auto target = std::make_shared<std::string>();
  cmd->add_option("target", *target, "A .partial file, or a directory to recover all of them")
      ->required();
  return [cmd, target]() {
    (void)cmd;
    namespace fs = std::filesystem;
    const fs::path p(*target);
    std::vector<fs::path> files;
    if (fs::is_directory(p)) {
      files = dataset::find_partial_episodes(p);
      if (files.empty()) {
        std::cout << p.string() << ": no .partial episodes to recover\n";
        return 0;
      }
    } else {
      files.push_back(p);
    }
    int failures = 0;
    for (const auto& f : files) {
      try {
        const auto r = dataset::recover_episode(f);
        std::cout << r.episode.string() << ": recovered " << r.frames << " frames, "
                  << r.proprio_rows << " proprio, " << r.command_rows << " command, "
                  << r.teleop_rows << " teleop rows";
        if (!r.note.empty()) std::cout << " (" << r.note << ")";
        std::cout << "\n";
      } catch (const std::exception& e) {
        std::cerr << "omnidp recover: " << e.what() << "\n";
        ++failures;
      }
    }
    return failures == 0 ? 0 : 1;
  };
}

}  // namespace omnidp::app
