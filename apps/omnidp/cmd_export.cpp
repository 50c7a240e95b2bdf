#include <cstdio>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "omnidp/converters/export.hpp"

namespace omnidp::app {

namespace {
struct ExportConfig {
  std::string to;
  std::vector<std::string> paths;
  std::string out;
  std::string episodes;
  std::string state = "qpos", action = "upper";  // parsed into options.state / action
  std::string image = "none", point_chunks = "auto";
  converters::ExportOptions options;
};

std::vector<int> parse_indices(const std::string& text) {  // "0,2-5"
  std::vector<int> out;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t comma = text.find(',', pos);
    if (comma == std::string::npos) comma = text.size();
    const std::string part = text.substr(pos, comma - pos);
    const size_t dash = part.find('-');
    try {
      if (dash == std::string::npos) {
        out.push_back(std::stoi(part));
      } else {
        const int a = std::stoi(part.substr(0, dash)), b = std::stoi(part.substr(dash + 1));
        if (b < a) throw std::invalid_argument("range");
        for (int i = a; i <= b; ++i) out.push_back(i);
      }
    } catch (const std::exception&) {
      throw std::invalid_argument("--episodes: '" + part + "' is not an index or a range like 2-5");
    }
    pos = comma + 1;
  }
  return out;
}
}  // namespace

Run add_export(CLI::App& app) {
  auto cfg = std::make_shared<ExportConfig>();
  auto* cmd = app.add_subcommand(
      "export",
      "Convert episodes to a training format: dp3-zarr (DP3 / iDP3 ReplayBuffer), act-hdf5 "
      "(one episode_N.hdf5 each), robomimic (one HDF5 file)");
  cmd->add_option("--to", cfg->to, "Target format")
      ->required()
      ->check(CLI::IsMember({"dp3-zarr", "act-hdf5", "robomimic"}));
  cmd->add_option("paths", cfg->paths,
                  "Episode files or dataset directories, then the output (unless --out)")
      ->required()
      ->expected(1, -1);
  cmd->add_option("--out", cfg->out, "The output (instead of the last path)");
  cmd->add_option("--points", cfg->options.points,
                  "Points per frame to keep (1..4096; a prefix of the uniform sample)")
      ->capture_default_str();
  cmd->add_option(
         "--state", cfg->state,
         "State parts, comma-separated: qpos (43), upper (28), arms, hands (14), loco (4), "
         "loco_velocity (3), loco_height (2: the height and whether one is commanded)")
      ->capture_default_str();
  cmd->add_option("--action", cfg->action,
                  "Action parts, comma-separated: upper (28), arms, hands (14), loco (4), "
                  "loco_velocity (3), loco_height (2: the height and whether one is commanded; "
                  "upper,loco_velocity,loco_height trains a policy that walks, docs/inference.md)")
      ->capture_default_str();
  cmd->add_flag("--success-only", cfg->options.success_only, "Only episodes labelled success");
  cmd->add_option("--episodes", cfg->episodes, "Only these episode indices, e.g. 0,2-5");
  cmd->add_option("--jobs", cfg->options.jobs, "Worker threads (0: all cores)")
      ->capture_default_str();
  cmd->add_flag("--force", cfg->options.force, "Replace an existing output");
  cmd->add_option("--compressor", cfg->options.compressor,
                  "dp3-zarr Blosc compressor: zstd (as DP3's convert script), lz4 (ReplayBuffer's "
                  "default, much faster), blosclz")
      ->capture_default_str();
  cmd->add_option("--clevel", cfg->options.clevel, "dp3-zarr Blosc level 1..9")
      ->capture_default_str();
  cmd->add_option("--point-chunks", cfg->point_chunks,
                  "Point-cloud chunks: auto (copied as stored when every episode allows it: "
                  "float32 shuffle + zstd, --points 4096; else recoded), copy (required), "
                  "recode (dp3-zarr: Blosc --compressor; ACT/robomimic: uncompressed). "
                  "dp3-zarr with --compressor/--clevel given: recode")
      ->check(CLI::IsMember({"auto", "copy", "recode"}))
      ->capture_default_str();
  cmd->add_option("--image,--act-image", cfg->image,
                  "A camera stand-in rendered from each frame's cloud: ego-depth (a 120° depth "
                  "view along the sensor's x) or top (heights seen from above); ACT "
                  "/observations/images/lidar_<kind>, DP3 data/img, robomimic obs/lidar_<kind>")
      ->check(CLI::IsMember({"none", "ego-depth", "top"}))
      ->capture_default_str();
  cmd->add_option("--image-size", cfg->options.image_size, "Rendered image height = width [px]")
      ->capture_default_str();
  cmd->add_option("--pad-to", cfg->options.pad_to,
                  "act-hdf5: every episode this many frames (ACT stacks whole episodes): shorter "
                  "ones padded with their last frame (/observations/is_pad), longer ones cut");
  cmd->add_flag("--normalize-actions", cfg->options.normalize_actions,
                "robomimic: actions scaled into [-1, 1] by the joint limits (data attributes "
                "action_scale, action_offset undo it)");
  cmd->add_option("--val-fraction", cfg->options.val_fraction,
                  "robomimic: share of demos in mask/valid (the rest in mask/train)")
      ->capture_default_str();
  cmd->add_flag("--allow-mixed", cfg->options.allow_mixed,
                "Export episodes without point clouds (imported) beside LiDAR ones, or of "
                "different frame rates, together");
  cmd->add_flag(
      "--skip-invalid", cfg->options.skip_invalid,
      "Leave out episodes that cannot be read, or whose chosen state or action parts hold a "
      "NaN (listed at the end)");
  cmd->add_option("--min-weight", cfg->options.min_weight,
                  "Leave out each episode's leading and trailing frames whose action was sent "
                  "below this rt/arm_sdk "
                  "weight (take-over and hand-back ramps; e.g. 1)")
      ->check(CLI::Range(0.0, 1.0));
  return [cfg, cmd]() {
    if (cfg->out.empty() && cfg->paths.size() < 2)
      throw std::invalid_argument("export: no output given (the last path, or --out)");
    const bool last_is_output = cfg->out.empty();
    std::vector<std::filesystem::path> inputs(cfg->paths.begin(),
                                              cfg->paths.end() - (last_is_output ? 1 : 0));
    const std::filesystem::path output = last_is_output ? cfg->paths.back() : cfg->out;
    if (!cfg->episodes.empty()) cfg->options.episode_indices = parse_indices(cfg->episodes);
    cfg->options.state = converters::parse_state_selection(cfg->state);
    cfg->options.action = converters::parse_action_selection(cfg->action);
    cfg->options.image = converters::parse_cloud_image_kind(cfg->image);
    if (cmd->count("--image-size") > 0 && cfg->options.image == converters::CloudImageKind::kNone)
      throw std::invalid_argument("--image-size needs --image ego-depth|top");
    if (cmd->count("--val-fraction") > 0 && cfg->to != "robomimic")
      throw std::invalid_argument("--val-fraction is for --to robomimic");
    cfg->options.point_chunks = cfg->point_chunks == "copy"     ? converters::PointChunks::kCopy
                                : cfg->point_chunks == "recode" ? converters::PointChunks::kRecode
                                                                : converters::PointChunks::kAuto;
    // An explicit Blosc setting asks for Blosc-compressed clouds.
    if (cfg->point_chunks == "auto" && cfg->to == "dp3-zarr" &&
        (cmd->count("--compressor") > 0 || cmd->count("--clevel") > 0))
      cfg->options.point_chunks = converters::PointChunks::kRecode;
    const auto format = cfg->to == "dp3-zarr"   ? converters::ExportFormat::kDp3Zarr
                        : cfg->to == "act-hdf5" ? converters::ExportFormat::kActHdf5
                                                : converters::ExportFormat::kRobomimic;
    if (stderr_is_tty())
      cfg->options.progress = [](const converters::ExportProgress& p) {
        const int width = 30;
        const int filled =
            p.frames_total ? static_cast<int>(width * p.frames / p.frames_total) : width;
        std::fprintf(stderr, "\r  [%-*s] %d/%d episodes, %lld/%lld frames", width,
                     std::string(filled, '#').c_str(), p.episode, p.episodes,
                     static_cast<long long>(p.frames), static_cast<long long>(p.frames_total));
        if (p.episode == p.episodes) std::fprintf(stderr, "\r\033[K");
      };
    const auto r = converters::export_episodes(format, inputs, output, cfg->options);
    std::fprintf(stderr,
                 "omnidp export: %d episode%s, %lld frames -> %s (%s; state %d, action %d, %d "
                 "points) in %.2f s: "
                 "%.0f frames/s, %.1f MB read, %.1f MB written\n",
                 r.episodes, r.episodes == 1 ? "" : "s", static_cast<long long>(r.frames),
                 r.output.c_str(), cfg->to.c_str(), r.state_dim, r.action_dim, cfg->options.points,
                 r.seconds, r.frames / std::max(1e-9, r.seconds), r.bytes_read / 1e6,
                 r.bytes_written / 1e6);
    if (cfg->options.min_weight)
      std::fprintf(stderr, "omnidp export: --min-weight %.2f left out %lld ramp frames%s\n",
                   *cfg->options.min_weight, static_cast<long long>(r.frames_trimmed),
                   r.frames_below_weight
                       ? (", kept " + std::to_string(r.frames_below_weight) +
                          " below it in the middle of episodes (the sequences are not cut)")
                             .c_str()
                       : "");
    std::fprintf(stderr, "omnidp export: point clouds %s\n", r.point_chunks.c_str());
    if (cfg->options.pad_to)
      std::fprintf(stderr,
                   "omnidp export: --pad-to %lld: %lld frames padded (last frame repeated, "
                   "/observations/is_pad), %lld cut\n",
                   static_cast<long long>(*cfg->options.pad_to),
                   static_cast<long long>(r.frames_padded), static_cast<long long>(r.frames_cut));
    if (cfg->options.normalize_actions)
      std::fprintf(stderr,
                   "omnidp export: actions normalised to [-1, 1]; %lld value%s beyond the "
                   "limits clipped\n",
                   static_cast<long long>(r.action_values_clipped),
                   r.action_values_clipped == 1 ? "" : "s");
    for (const auto& w : r.warnings)
      std::fprintf(stderr, "omnidp export: warning: %s\n", w.c_str());
    for (const auto& s : r.skipped) std::fprintf(stderr, "omnidp export: skipped %s\n", s.c_str());
    for (const auto& s : r.split) std::fprintf(stderr, "omnidp export: %s\n", s.c_str());
    if (r.frames_unmeasured > 0)
      std::fprintf(stderr,
                   "omnidp export: %lld frame%s without a measured joint state left out (see "
                   "omnidp validate, rule qpos.gap)\n",
                   static_cast<long long>(r.frames_unmeasured),
                   r.frames_unmeasured == 1 ? "" : "s");
    std::cout << r.output.string() << "\n";
    return 0;
  };
}

}  // namespace omnidp::app
