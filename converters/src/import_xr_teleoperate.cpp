#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "omnidp/converters/import.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/robot/robot_model.hpp"

namespace omnidp::converters {

namespace {

std::string fmt_hz(double hz) {
  std::ostringstream o;
  o << hz;
  return o.str();
}
using nlohmann::json;

// xr_teleoperate keeps each limb as {"qpos": [...], "qvel": [], "torque": []}; G1 + Dex3-1: 7 each,
// in motor order, which is our joint order (arms 15..28, hands 29..42).
std::array<double, 7> limb(const json& group, const char* key, const std::string& where) {
  const auto it = group.find(key);
  if (it == group.end() || !it->is_object() || !it->contains("qpos"))
    throw std::runtime_error(where + "." + key + ".qpos is missing");
  const json& q = (*it)["qpos"];
  if (!q.is_array() || q.size() != 7)
    throw std::runtime_error(
        where + "." + key + ".qpos: expected 7 numbers (G1 arm / Dex3-1 hand), got " +
        (q.is_array() ? std::to_string(q.size()) : std::string(q.type_name())));
  std::array<double, 7> out{};
  for (size_t i = 0; i < 7; ++i) {
    if (!q[i].is_number())
      throw std::runtime_error(where + "." + key + ".qpos[" + std::to_string(i) +
                               "] is not a number");
    out[i] = q[i].get<double>();
    if (!std::isfinite(out[i]))
      throw std::runtime_error(where + "." + key + ".qpos[" + std::to_string(i) +
                               "] is not finite");
  }
  return out;
}

std::array<double, 28> upper_body(const json& frame, const char* group, const std::string& where) {
  const auto it = frame.find(group);
  if (it == frame.end() || !it->is_object())
    throw std::runtime_error(where + "." + group + " is missing");
  std::array<double, 28> q{};
  const char* keys[4] = {"left_arm", "right_arm", "left_ee", "right_ee"};
  for (int k = 0; k < 4; ++k) {
    const auto v = limb(*it, keys[k], where + "." + group);
    std::copy(v.begin(), v.end(), q.begin() + 7 * k);
  }
  return q;
}

int64_t date_start_ns(const json& info) {  // "YYYY-MM-DD" -> midnight UTC
  if (!info.contains("date") || !info["date"].is_string()) return 0;
  std::tm tm{};
  std::istringstream ss(info["date"].get<std::string>());
  ss >> std::get_time(&tm, "%Y-%m-%d");
  if (ss.fail()) return 0;
  // Beyond these the nanoseconds overflow int64 (found by fuzz_xr_teleoperate_import).
  if (tm.tm_year + 1900 < 1970 || tm.tm_year + 1900 > 2200)
    throw std::runtime_error("info.date: \"" + info["date"].get<std::string>() +
                             "\" is not a date between 1970 and 2200");
  return static_cast<int64_t>(timegm(&tm)) * 1'000'000'000;
}
}  // namespace

ImportResult import_xr_teleoperate(const std::filesystem::path& dir,
                                   const std::filesystem::path& out_dir,
                                   const ImportOptions& options) {
  const auto file = dir / "data.json";
  std::ifstream in(file);
  if (!in)
    throw std::runtime_error(file.string() +
                             ": cannot open (is this an xr_teleoperate episode directory?)");
  json doc;
  try {
    doc = json::parse(in);
  } catch (const json::exception& e) {
    throw std::runtime_error(file.string() + ": not JSON: " + e.what());
  }
  const std::string name = file.string();
  if (!doc.is_object() || !doc.contains("data") || !doc["data"].is_array())
    throw std::runtime_error(name + ": no \"data\" list of frames");
  const json& frames = doc["data"];
  if (frames.empty()) throw std::runtime_error(name + ": \"data\" has no frames");
  const json info = doc.value("info", json::object());
  // The source's own rate wins; --fps only stands in where data.json gives none.
  double fps = 0;
  std::string fps_warning;
  if (info.contains("image") && info["image"].is_object() && info["image"].contains("fps") &&
      info["image"]["fps"].is_number() && info["image"]["fps"].get<double>() > 0)
    fps = info["image"]["fps"].get<double>();
  if (fps > 0 && options.fps > 0 && std::abs(options.fps - fps) > 1e-9)
    fps_warning = name + ": info.image.fps is " + fmt_hz(fps) + " Hz; --fps " +
                  fmt_hz(options.fps) + " ignored (it applies only where data.json gives none)";
  if (fps <= 0) fps = options.fps;
  if (fps <= 0)
    throw std::runtime_error(name +
                             ": info.image.fps is missing: give the recording's frame rate "
                             "with --fps (xr_teleoperate records at 30 or 60 Hz)");

  dataset::EpisodeWriterOptions wo;
  if (doc.contains("text") && doc["text"].is_object()) wo.task = doc["text"].value("goal", "");
  wo.operator_name = options.operator_name;
  wo.sim = info.contains("sim_state") && info["sim_state"].is_string() &&
           !info["sim_state"].get<std::string>().empty();
  auto text_of =
      [&](const char* key) {  // a string field for the notes; "?" when absent or not a string
        const auto it = info.find(key);
        return it != info.end() && it->is_string() ? it->get<std::string>() : std::string("?");
      };
  wo.notes = "imported from xr_teleoperate " + dir.filename().string() + " (" + text_of("version") +
             ", " + text_of("date") + "); no LiDAR: point clouds are zeros";
  wo.extra_attributes = {
      {"imported_from", "xr_teleoperate"},
      {"source", std::filesystem::absolute(dir).string()},
      {"missing", "point_cloud, legs and waist (joints 0-14), dq, tau, imu, loco_command, teleop"}};
  int64_t start = 0;
  try {
    start = date_start_ns(info);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(file.string() + ": " + e.what());
  }
  wo.start_time_ns = start;
  wo.sync_to_disk = false;
  auto writer =
      std::make_unique<dataset::EpisodeWriter>(out_dir, robot::RobotModel::g1().joint_names(), wo);
  dataset::EpisodeWriter& w = *writer;
  // A failed import leaves nothing: the partial would take an index and `recover` would turn it
  // into a truncated episode.
  struct RemoveOnFailure {
    std::unique_ptr<dataset::EpisodeWriter>& w;
    bool armed = true;
    ~RemoveOnFailure() {
      if (!armed || !w) return;
      const auto p = w->path();
      w.reset();
      std::error_code ec;
      std::filesystem::remove(p, ec);
    }
  } guard{writer};
  const int64_t dt = static_cast<int64_t>(std::llround(1e9 / fps));
  const std::vector<float> zeros(static_cast<size_t>(wo.points_per_frame) * 3, 0.0f);
  for (size_t k = 0; k < frames.size(); ++k) {
    const json& f = frames[k];
    const std::string where = name + ": data[" + std::to_string(k) + "]";
    if (!f.is_object()) throw std::runtime_error(where + " is not an object");
    const int64_t idx = f.contains("idx") && f["idx"].is_number_integer() ? f["idx"].get<int64_t>()
                                                                          : static_cast<int64_t>(k);
    const int64_t t = start + idx * dt;
    const auto q = upper_body(f, "states", where);
    const auto a = upper_body(f, "actions", where);
    dataset::ProprioSample p;
    p.t_ns = t;
    std::copy(q.begin(), q.end(), p.q.begin() + 15);
    dataset::CommandSample c;
    c.t_ns = t;
    std::copy(a.begin(), a.end(), c.q_target.begin());
    for (int i = 0; i < dataset::kNumActions; ++i) {  // the upper body was told; waist and legs not
      c.q_target_all[dataset::kFirstActionJoint + i] = a[i];
      c.set_mask[dataset::kFirstActionJoint + i] = 1;
    }
    try {
      w.append(p);
      w.append(c);
      w.append(dataset::LidarFrame{t, zeros, 0, 0});
    } catch (const std::exception& e) {
      throw std::runtime_error(where + ": " + e.what() + " (frames out of order? check idx)");
    }
  }
  w.set_success(doc.contains("rewards") && doc["rewards"].is_object() &&
                        doc["rewards"].contains("success") && doc["rewards"]["success"].is_boolean()
                    ? (doc["rewards"]["success"].get<bool>() ? 1 : 0)
                    : -1);
  ImportResult r;
  r.frames = static_cast<int64_t>(frames.size());
  r.fps = fps;
  if (!fps_warning.empty()) r.warnings.push_back(fps_warning);
  r.episode = w.finalize();
  guard.armed = false;
  return r;
}

}  // namespace omnidp::converters
