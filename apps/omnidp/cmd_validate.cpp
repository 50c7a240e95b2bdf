#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/validation/validate.hpp"

namespace omnidp::app {

namespace {
struct ValidateConfig {
  std::vector<std::string> paths;
  bool json = false, strict = false, list_rules = false;
  validation::ValidateOptions options;
  double proprio_gap_ms = 10;
};

void show_progress(int done, int total, const std::string& name) {
  std::fprintf(stderr, "\r\033[K  validating %d/%d %s", done, total, name.c_str());
  if (done == total) std::fprintf(stderr, "\r\033[K");
}
}  // namespace

Run add_validate(CLI::App& app) {
  auto cfg = std::make_shared<ValidateConfig>();
  auto* cmd =
      app.add_subcommand("validate",
                         "Check episodes against the format contract and the data-quality rules "
                         "(exit 0 clean, 1 warnings with --strict, 2 errors)");
  cmd->add_option("paths", cfg->paths, "Episode files or dataset directories");
  cmd->add_flag("--json", cfg->json, "Machine-readable report");
  cmd->add_flag("--strict", cfg->strict, "Warnings fail too (exit 1)");
  cmd->add_flag("--rules", cfg->list_rules, "List the rules and exit");
  cmd->add_option("--proprio-gap-ms", cfg->proprio_gap_ms,
                  "Joint-state gaps longer than this are warnings [ms]")
      ->check(CLI::Range(0.1, 10000.0))
      ->capture_default_str();
  cmd->add_option("--frame-gap-factor", cfg->options.frame_gap_factor,
                  "Frame intervals above this x the nominal 0.1 s are warnings")
      ->check(CLI::Range(1.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--limit-tolerance", cfg->options.limit_tolerance_rad,
                  "Tolerance on the URDF joint limits [rad]")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  cmd->add_option("--max-per-rule", cfg->options.max_findings_per_rule,
                  "Findings shown per rule and episode (the rest are counted)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  return [cfg]() {
    if (cfg->list_rules) {
      for (const auto& r : validation::rules())
        std::printf("%-18s %-8s %s\n", r.id, validation::to_string(r.severity), r.summary);
      return 0;
    }
    if (cfg->paths.empty())
      throw std::invalid_argument("validate: give episode files or directories");
    cfg->options.proprio_gap_ns = static_cast<int64_t>(cfg->proprio_gap_ms * 1e6);
    int errors = 0, warnings = 0, episodes = 0, clean = 0;
    std::vector<validation::DatasetReport> reports;
    for (const auto& p : cfg->paths) {
      reports.push_back(validation::validate_path(
          p, cfg->options, stderr_is_tty() && !cfg->json ? show_progress : nullptr));
      const auto& rep = reports.back();
      errors += rep.errors();
      warnings += rep.warnings();
      if (cfg->json) continue;
      for (const auto& f : rep.findings)
        std::printf("%s: %s\n", validation::to_string(f.severity), f.line().c_str());
      for (const auto& e : rep.episodes) {
        ++episodes;
        clean += e.findings.empty();
        std::printf(
            "%s: %s  %lld frames, %.1f s, %.2f Hz; %lld proprio, %lld commands, %lld teleop; %d "
            "errors, %d warnings\n",
            e.file.filename().c_str(),
            e.ok() ? (e.findings.empty() ? "ok" : "ok with warnings") : "INVALID",
            static_cast<long long>(e.frames), e.duration_s, e.frame_hz,
            static_cast<long long>(e.proprio), static_cast<long long>(e.commands),
            static_cast<long long>(e.teleop), e.errors(), e.warnings());
        for (const auto& f : e.findings)
          std::printf("  %-7s %s\n", validation::to_string(f.severity), f.line().c_str());
      }
    }
    if (cfg->json) {
      if (reports.size() == 1) {
        std::cout << validation::to_json(reports[0]) << "\n";
      } else {
        std::cout << "[";
        for (size_t i = 0; i < reports.size(); ++i)
          std::cout << (i ? ",\n" : "\n") << validation::to_json(reports[i]);
        std::cout << "\n]\n";
      }
    } else {
      std::printf("%d episodes: %d clean; %d errors, %d warnings\n", episodes, clean, errors,
                  warnings);
    }
    if (errors > 0) return 2;
    if (cfg->strict && warnings > 0) return 1;
    return 0;
  };
}

}  // namespace omnidp::app
