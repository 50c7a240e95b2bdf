#include "omnidp/recorder/recorder.hpp"

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <variant>

#include "omnidp/clock.hpp"

namespace omnidp::recorder {

void RecorderOptions::validate() const {
  prepare.validate();
  writer.validate();
  if (queue_capacity < 16) throw std::invalid_argument("queue_capacity must be >= 16");
  if (proprio_gap_ns <= 0) throw std::invalid_argument("proprio_gap_ns must be > 0");
  if (min_cropped_points < 0) throw std::invalid_argument("min_cropped_points must be >= 0");
}

namespace {

struct FrameItem {
  int64_t t_ns;
  std::vector<float> xyz;
  int32_t raw, cropped;
};
using Item =
    std::variant<dataset::ProprioSample, dataset::CommandSample, FrameItem, dataset::TeleopSample>;

}  // namespace

struct Recorder::Impl {
  RecorderOptions options;
  std::vector<std::string> joint_names;  // the robot model's 43, episode order

  // One bounded queue; producers (DDS and LiDAR threads) never block, the writer thread drains.
  mutable std::mutex mutex;
  std::condition_variable wake;  // the writer thread waits for items
  std::condition_variable idle;  // stop/discard wait for the writer thread to finish a batch
  std::deque<Item> queue;
  bool recording = false, quit = false, busy = false, drain_now = false;
  bool starting = false;  // start_episode() is making the file (without the lock)
  uint64_t dropped = 0, lidar_invalid = 0;
  std::mt19937_64 rng;
  lidar::PreparedFrame scratch;

  // Writer-thread state (guarded by mutex when read by stats()).
  std::unique_ptr<dataset::EpisodeWriter> writer;
  int64_t episode_start_ns = 0;
  uint64_t n_proprio = 0, n_commands = 0, n_frames = 0, n_teleop = 0;
  uint64_t sparse_frames = 0, proprio_gaps = 0;
  int64_t max_gap_ns = 0, last_proprio_ns = 0;
  bool silence_warned = false;  // writer thread: this silence was told
  static constexpr int64_t kSilenceWarnNs =
      500'000'000;  // no joint state (or frame) this long: say so
  uint64_t frame_gaps = 0, frames_out_of_order = 0;
  int64_t max_frame_gap_ns = 0, last_frame_ns = 0;
  bool frame_silence_warned = false;                   // writer thread
  static constexpr int64_t kFrameGapNs = 300'000'000;  // three LiDAR periods
  std::array<uint64_t, 2> hand_unheard_rows{};
  std::array<bool, 2> hand_unheard{};  // as of the last row (writer thread)
  uint64_t dropped_warned = 0;
  std::function<void(const std::string&)> warn;
  std::mutex warn_call;  // held while the warning callback runs: on_warning() waits for it
  // A save requested by save_episode_async: done by the writer thread once the queue is empty.
  bool save_requested = false;
  int save_success = -1;
  double save_episode_s = 0;
  std::function<void(const Recorder::SaveResult&)> save_done;
  std::map<std::string, int64_t> last_warning_ns;  // per kind (writer thread only)
  std::string error;
  std::thread thread;
  bool state_heard = false;                       // a joint state was pushed (any time)
  mutable std::condition_variable state_arrived;  // at the first one
  // The input's counters: `input` is read under input_mutex only (set_input waits for a read in
  // progress), and input_mutex is never taken with `mutex` held.
  mutable std::mutex input_mutex;
  const RecorderInput* input = nullptr;
  std::optional<InputCounters> counters_at_start;  // when the episode began (mutex)

  std::optional<InputCounters> input_counters() const {
    std::lock_guard lock(input_mutex);
    if (!input) return std::nullopt;
    return input->counters();
  }

  void push(Item&& item, int64_t not_before_ns = std::numeric_limits<int64_t>::min()) {
    std::lock_guard lock(mutex);
    if (!recording || (std::get_if<FrameItem>(&item) && not_before_ns < episode_start_ns)) return;
    if (queue.size() >= options.queue_capacity) {
      ++dropped;
      return;
    }
    queue.push_back(std::move(item));
    // No wake-up per item: the writer thread drains in batches every 10 ms (fewer context
    // switches and HDF5 calls); stop and quit wake it at once.
  }

  void push_cloud(int64_t t_ns, std::span<const float> xyz) {
    {
      std::lock_guard lock(mutex);
      // A frame is delivered after its last point (the assembler's reorder window): one that
      // ended before the start belongs to no episode, and no joint state would bracket it.
      if (!recording || t_ns < episode_start_ns) return;
    }
    lidar::prepare_frame(xyz, options.prepare, rng, scratch);
    // Checked again: an episode may have ended and another begun while the frame was prepared.
    push(FrameItem{t_ns, scratch.xyz, scratch.num_raw_points, scratch.num_cropped_points}, t_ns);
  }

  // Writer thread: the wall clock's step (wall_clock_step_ns) last said.
  int64_t wall_step_told_ns = 0;
  static constexpr int64_t kWallStepTellNs = 500'000'000;

  // Writer thread: rate-limited warnings, one per kind per second.
  void warning(const std::string& kind, const std::string& text, int64_t t_ns) {
    auto [it, fresh] = last_warning_ns.try_emplace(kind, t_ns);
    if (!fresh && t_ns - it->second < 1'000'000'000) return;
    it->second = t_ns;
    tell(text);
  }

  // Any thread, without the lock held.
  void tell(const std::string& text) {
    std::lock_guard call(warn_call);
    std::function<void(const std::string&)> w;
    {
      std::lock_guard lock(mutex);
      w = warn;
    }
    if (w) w(text);
  }

  void report_compaction(const dataset::EpisodeWriter& w) {
    if (!w.compaction_error().empty())
      tell(w.path().filename().string() + " is saved complete but not compacted (" +
           w.compaction_error() + ")");
  }

  // A stream's interval from `last_ns` to `t_ns` over `limit_ns`: counted in `gaps` and
  // `max_gap` (read by stats()) and said as "<what> gap of N ms (longest M ms)<where>".
  void check_gap(int64_t last_ns, int64_t t_ns, int64_t limit_ns, uint64_t& gaps, int64_t& max_gap,
                 const char* kind, const std::string& what, const std::string& where) {
    const int64_t gap = t_ns - last_ns;
    if (last_ns == 0 || gap <= limit_ns) return;
    int64_t longest;
    {
      std::lock_guard lock(mutex);
      ++gaps;
      longest = max_gap = std::max(max_gap, gap);
    }
    warning(kind,
            what + " gap of " + std::to_string(gap / 1'000'000) + " ms (longest " +
                std::to_string(longest / 1'000'000) + " ms)" + where,
            t_ns);
  }

  void check_proprio(const dataset::ProprioSample& p) {
    check_gap(last_proprio_ns, p.t_ns, options.proprio_gap_ns, proprio_gaps, max_gap_ns, "gap",
              "joint-state", " on rt/lowstate");
    last_proprio_ns = p.t_ns;
    silence_warned = false;
    // A hand not heard is NaN in the row (RobotLink): said when it goes and when it comes back.
    for (int h = 0; h < 2; ++h) {
      const bool unheard = std::isnan(p.q[robot::kFirstLeftHand + 7 * h]);
      if (unheard) {
        std::lock_guard lock(mutex);
        ++hand_unheard_rows[h];
      }
      if (unheard != hand_unheard[h]) {
        hand_unheard[h] = unheard;
        const std::string topic = h ? "rt/dex3/right/state" : "rt/dex3/left/state";
        tell(unheard ? std::string(h ? "right" : "left") + " Dex3 hand not heard (no " + topic +
                           " for 100 ms): its joints are recorded as NaN"
                     : std::string(h ? "right" : "left") + " Dex3 hand heard again on " + topic);
      }
    }
  }

  // False for a frame that is not after the previous one (a sensor clock gone wrong): left out
  // and said, rather than ending the episode.
  bool check_frame(const FrameItem& f) {
    if (last_frame_ns != 0 && f.t_ns <= last_frame_ns) {
      {
        std::lock_guard lock(mutex);
        ++frames_out_of_order;
      }
      warning("frame_order",
              "LiDAR frame at " + std::to_string(f.t_ns) + " ns is not after the previous one (" +
                  std::to_string(last_frame_ns) + " ns): left out (the sensor's clock?)",
              last_frame_ns);
      return false;
    }
    // The LiDAR stopped and came back (cable, power, its driver): said, nothing filled in.
    check_gap(last_frame_ns, f.t_ns, kFrameGapNs, frame_gaps, max_frame_gap_ns, "frame_gap",
              "LiDAR frame", ": frames resumed");
    last_frame_ns = f.t_ns;
    frame_silence_warned = false;
    check_sparse(f);
    return true;
  }

  void check_sparse(const FrameItem& f) {
    const int32_t min_points = options.min_cropped_points > 0 ? options.min_cropped_points
                                                              : options.prepare.points_per_frame;
    if (f.cropped >= min_points) return;
    {
      std::lock_guard lock(mutex);
      ++sparse_frames;
    }
    if (!options.warn_sparse_frames) return;
    char text[160];
    std::snprintf(text, sizeof text,
                  "LiDAR frame with only %d points within %g m (%d raw): refilled by resampling",
                  f.cropped, options.prepare.crop_radius_m, f.raw);
    warning("sparse", text, f.t_ns);
  }

  // Writer thread, lock held on entry and exit: finalize the episode of save_episode_async.
  void finish_save(std::unique_lock<std::mutex>& lock) {
    std::unique_ptr<dataset::EpisodeWriter> w = std::move(writer);
    auto done = std::move(save_done);
    const int success = save_success;
    Recorder::SaveResult result;
    const std::optional<InputCounters> at_start = counters_at_start;
    result.stats = snapshot();
    result.stats.episode_s = save_episode_s;
    lock.unlock();
    add_unlocked_stats(result.stats);
    if (w) {
      try {
        w->set_success(success);
        store_lidar_input(*w, at_start);
        result.path = w->finalize();
        report_compaction(*w);
      } catch (const std::exception& e) {
        result.error = e.what();
      }
    }
    if (done) done(result);
    lock.lock();
    save_requested = false;
  }

  // The Livox input's counters over this episode as the `lidar_input` attribute (JSON); nothing
  // when the frames come another way or the input was not there all along (not measured).
  // Called without `mutex` held; `at_start` taken from counters_at_start under it.
  void store_lidar_input(dataset::EpisodeWriter& w,
                         const std::optional<InputCounters>& at_start) const {
    const std::optional<InputCounters> at_end = input_counters();
    if (!at_start || !at_end || !at_start->livox || !at_end->livox) return;
    const lidar::LivoxUdpStats &now = *at_end->livox, &then = *at_start->livox;
    static constexpr const char* kinds[] = {
        "none",         "too_short", "length_mismatch", "dot_num_mismatch",
        "unknown_type", "absurd",    "crc_mismatch"};
    nlohmann::json rejected = nlohmann::json::object();
    for (size_t e = 1; e < now.decode.skipped.size(); ++e)
      rejected[kinds[e]] = now.decode.skipped[e] - then.decode.skipped[e];
    const nlohmann::json j = {
        {"packets", now.decode.packets - then.decode.packets},
        {"packets_rejected", rejected},
        {"absurd_points", now.decode.absurd_points - then.decode.absurd_points},
        {"late_points", now.assembly.late_points - then.assembly.late_points},
        {"lost_packets", now.assembly.lost_packets - then.assembly.lost_packets},
        {"sensor_clock_restarts", now.clock_restarts - then.clock_restarts},
        {"crc_checked", at_end->livox_crc_checked ? 1 : 0}};
    w.set_final_attribute("lidar_input", j.dump());
  }

  RecorderStats snapshot() const;  // mutex held; only this recorder's own counters
  // What comes from elsewhere (the LiDAR source, the file system), taken without `mutex` held:
  // the source's own lock is never nested inside ours, and no disk call stalls the producers.
  void add_unlocked_stats(RecorderStats& s) const {
    const std::optional<InputCounters> c = input_counters();
    if (c && c->livox) {
      const lidar::LivoxUdpStats& u = *c->livox;
      s.lidar_invalid += u.decode.skipped_total();
      s.lidar_rejected = u.decode.skipped;
      s.lidar_absurd_points = u.decode.absurd_points;
      s.lidar_late_points = u.assembly.late_points;
      s.lidar_lost_packets = u.assembly.lost_packets;
      s.lidar_clock_restarts = u.clock_restarts;
    }
    if (c && c->arm_sdk) {
      s.arm_sdk_crc_absent = c->arm_sdk->crc_absent;
      s.arm_sdk_crc_bad = c->arm_sdk->crc_bad;
      s.commands_dropped += c->arm_sdk->dropped_crc + c->arm_sdk->dropped_invalid;
    }
    if (c && c->lowcmd) s.commands_dropped += c->lowcmd->dropped_crc + c->lowcmd->dropped_invalid;
    std::error_code ec;
    const auto space = std::filesystem::space(options.out_dir, ec);
    if (!ec) s.disk_free_bytes = space.available;
  }

  void write_loop() {
    std::unique_lock lock(mutex);
    while (!quit) {
      wake.wait_for(lock, std::chrono::milliseconds(10), [&] { return quit || drain_now; });
      if (starting) continue;  // the episode's file is being made: its samples wait in the queue
      drain_now = false;
      std::deque<Item> batch;
      batch.swap(queue);
      dataset::EpisodeWriter* w = writer.get();
      busy = true;
      lock.unlock();
      // The wall clock stepped (NTP, `date -s`): said at once. The stamps do not follow it.
      const int64_t step = omnidp::wall_clock_step_ns();
      if (std::llabs(step - wall_step_told_ns) > kWallStepTellNs) {
        char by[32];
        std::snprintf(by, sizeof by, "%+.1f", static_cast<double>(step - wall_step_told_ns) * 1e-9);
        tell(std::string("the wall clock stepped by ") + by +
             " s; time stamps stay on the host clock of the start (monotonic), nothing is moved or "
             "reordered");
        wall_step_told_ns = step;
      }
      if (w) {
        uint64_t np = 0, nt = 0, nc = 0, nf = 0;
        try {
          for (Item& item : batch) {
            if (auto* p = std::get_if<dataset::ProprioSample>(&item)) {
              check_proprio(*p);
              w->append(*p);
              ++np;
            } else if (auto* t = std::get_if<dataset::TeleopSample>(&item)) {
              w->append(*t);
              ++nt;
            } else if (auto* c = std::get_if<dataset::CommandSample>(&item)) {
              w->append(*c);
              ++nc;
            } else {
              auto& f = std::get<FrameItem>(item);
              if (!check_frame(f)) continue;
              dataset::LidarFrame lf{f.t_ns, f.xyz, f.raw, f.cropped};
              w->append(lf);
              ++nf;
            }
          }
          w->poll();
          // The robot gone silent (unplugged, its program killed): said now, not when it returns.
          if (last_proprio_ns != 0 && !silence_warned &&
              omnidp::host_time_ns() - last_proprio_ns > kSilenceWarnNs) {
            silence_warned = true;
            warning("silent",
                    "no rt/lowstate for " + std::to_string(kSilenceWarnNs / 1'000'000) +
                        " ms: the robot or simulator went silent; the episode goes on, nothing is "
                        "filled in",
                    omnidp::host_time_ns());
          }
          if (last_frame_ns != 0 && !frame_silence_warned &&
              omnidp::host_time_ns() - last_frame_ns > kSilenceWarnNs) {
            frame_silence_warned = true;
            warning("frames_silent",
                    "no LiDAR frame for " + std::to_string(kSilenceWarnNs / 1'000'000) +
                        " ms: the LiDAR went silent (power, cable, driver); the episode goes on, "
                        "nothing is filled in",
                    omnidp::host_time_ns());
          }
          uint64_t dropped_now;
          {
            std::lock_guard guard(mutex);
            dropped_now = dropped;
          }
          if (dropped_now > dropped_warned) {
            dropped_warned = dropped_now;
            warning("dropped",
                    std::to_string(dropped_now) +
                        " samples dropped: the writer cannot keep up (queue full)",
                    omnidp::host_time_ns());
          }
        } catch (const std::exception& e) {
          // Disk full or a write error: stop recording, keep what was written (recoverable).
          std::lock_guard guard(mutex);
          error = e.what();
          recording = false;
        }
        std::lock_guard guard(mutex);  // rows written, also those before an error
        n_proprio += np;
        n_teleop += nt;
        n_commands += nc;
        n_frames += nf;
      }
      lock.lock();
      if (save_requested && queue.empty()) finish_save(lock);
      busy = false;
      idle.notify_all();
    }
  }
};

Recorder::Recorder(const RecorderOptions& options, std::vector<std::string> joint_names)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  Impl& m = *impl_;
  m.options = options;
  m.options.writer.points_per_frame = options.prepare.points_per_frame;
  m.options.writer.crop_radius_m = options.prepare.crop_radius_m;
  m.options.writer.validate();
  if (joint_names.size() != static_cast<size_t>(robot::kNumJoints))
    throw std::invalid_argument("recorder: " + std::to_string(joint_names.size()) +
                                " joint names, the episodes have " +
                                std::to_string(robot::kNumJoints));
  m.joint_names = std::move(joint_names);
  // Say so now, not after the wait for the robot and the first press of start.
  dataset::prepare_dataset_directory(options.out_dir);
  m.rng.seed(options.seed);
  m.thread = std::thread([this] { impl_->write_loop(); });
}

Recorder::~Recorder() {
  try {
    stop_episode();
  } catch (...) {
  }
  Impl& m = *impl_;
  {
    std::lock_guard lock(m.mutex);
    m.quit = true;
  }
  m.wake.notify_all();
  if (m.thread.joinable()) m.thread.join();
}

void Recorder::push(const dataset::ProprioSample& sample) {
  Impl& m = *impl_;
  bool first = false;
  {
    std::lock_guard lock(m.mutex);
    first = !m.state_heard;
    m.state_heard = true;
  }
  if (first) m.state_arrived.notify_all();
  m.push(sample);
}

void Recorder::push(const dataset::CommandSample& sample) { impl_->push(sample); }
void Recorder::push(const dataset::TeleopSample& sample) { impl_->push(sample); }

void Recorder::push_cloud(int64_t t_ns, std::span<const float> xyz) {
  impl_->push_cloud(t_ns, xyz);
}

void Recorder::count_invalid_cloud() {
  std::lock_guard lock(impl_->mutex);
  ++impl_->lidar_invalid;
}

void Recorder::set_input(const RecorderInput* input) {
  std::lock_guard lock(impl_->input_mutex);  // waits for a read of the old one
  impl_->input = input;
}

bool Recorder::wait_for_robot(double timeout_s) const {
  const Impl& m = *impl_;
  std::unique_lock lock(m.mutex);
  return m.state_arrived.wait_for(lock, std::chrono::duration<double>(timeout_s),
                                  [&] { return m.state_heard; });
}

void Recorder::start_episode() {
  Impl& m = *impl_;
  dataset::EpisodeWriterOptions wo = m.options.writer;
  // Taken before our lock: the input's lock is never nested inside it.
  const std::optional<InputCounters> counters_now = m.input_counters();
  {
    std::unique_lock lock(m.mutex);
    m.idle.wait(lock, [&] { return !m.save_requested && !m.starting; });  // a save still finalizing
    if (m.writer) throw std::logic_error("an episode is already open");
    // One start time for the file's start_time_ns and for which frames belong to the episode.
    if (!wo.start_time_ns) wo.start_time_ns = omnidp::host_time_ns();
    m.episode_start_ns = wo.start_time_ns.value();
    m.n_proprio = m.n_commands = m.n_frames = m.n_teleop = 0;
    m.sparse_frames = m.proprio_gaps = 0;
    m.max_gap_ns = m.last_proprio_ns = 0;
    m.silence_warned = false;
    m.frame_gaps = m.frames_out_of_order = 0;
    m.max_frame_gap_ns = m.last_frame_ns = 0;
    m.frame_silence_warned = false;
    m.hand_unheard_rows = {};
    m.hand_unheard = {};
    m.counters_at_start = counters_now;
    m.dropped_warned = m.dropped;
    m.error.clear();
    m.queue.clear();
    // Samples from now on are queued; the writer thread leaves them there until the file exists.
    m.recording = true;
    m.starting = true;
  }
  // The file is made (tens of ms of HDF5 and directory work) without the lock: the DDS and
  // LiDAR threads, and a simulator delivering to them inside its publish(), never wait for it.
  std::unique_ptr<dataset::EpisodeWriter> writer;
  try {
    writer = std::make_unique<dataset::EpisodeWriter>(m.options.out_dir, m.joint_names, wo);
  } catch (...) {
    std::lock_guard lock(m.mutex);
    m.starting = false;
    m.recording = false;
    m.queue.clear();
    m.idle.notify_all();
    throw;
  }
  std::lock_guard lock(m.mutex);
  m.writer = std::move(writer);
  m.starting = false;
  m.idle.notify_all();
}

std::optional<std::filesystem::path> Recorder::stop_episode(int success) {
  Impl& m = *impl_;
  std::unique_ptr<dataset::EpisodeWriter> w;
  std::optional<InputCounters> at_start;
  {
    std::unique_lock lock(m.mutex);
    m.idle.wait(lock, [&] { return !m.save_requested && !m.starting; });
    if (!m.writer) return std::nullopt;
    m.recording = false;
    // Let the writer thread write everything queued before the stop, then take the writer.
    m.drain_now = true;
    m.wake.notify_one();
    m.idle.wait(lock, [&] { return m.queue.empty() && !m.busy; });
    w = std::move(m.writer);
    at_start = m.counters_at_start;
  }
  w->set_success(success);
  m.store_lidar_input(*w, at_start);
  auto path = w->finalize();
  m.report_compaction(*w);
  return path;
}

void Recorder::discard_episode() {
  Impl& m = *impl_;
  std::unique_ptr<dataset::EpisodeWriter> w;
  {
    std::unique_lock lock(m.mutex);
    m.idle.wait(lock, [&] { return !m.save_requested && !m.starting; });
    m.recording = false;
    m.queue.clear();
    m.idle.wait(lock, [&] { return !m.busy; });
    w = std::move(m.writer);
  }
  if (!w) return;
  const auto p = w->path();
  w.reset();
  std::error_code ec;
  std::filesystem::remove(p, ec);
}

RecorderStats Recorder::stats() const {
  RecorderStats s;
  {
    std::lock_guard lock(impl_->mutex);
    s = impl_->snapshot();
  }
  impl_->add_unlocked_stats(s);
  return s;
}

RecorderStats Recorder::Impl::snapshot() const {
  const Impl& m = *this;
  RecorderStats s;
  s.recording = m.recording;
  s.episode_s = m.writer ? (omnidp::host_time_ns() - m.episode_start_ns) * 1e-9 : 0;
  s.proprio = m.n_proprio;
  s.commands = m.n_commands;
  s.frames = m.n_frames;
  s.teleop = m.n_teleop;
  s.sparse_frames = m.sparse_frames;
  s.proprio_gaps = m.proprio_gaps;
  s.hand_unheard_rows = m.hand_unheard_rows;
  s.max_proprio_gap_ns = m.max_gap_ns;
  s.frame_gaps = m.frame_gaps;
  s.frames_out_of_order = m.frames_out_of_order;
  s.max_frame_gap_ns = m.max_frame_gap_ns;
  s.dropped = m.dropped;
  s.lidar_invalid = m.lidar_invalid;
  if (s.episode_s > 0) {
    s.proprio_hz = s.proprio / s.episode_s;
    s.frames_hz = s.frames / s.episode_s;
    s.commands_hz = s.commands / s.episode_s;
  }
  s.error = m.error;
  return s;
}

bool Recorder::save_episode_async(int success, std::function<void(const SaveResult&)> done) {
  Impl& m = *impl_;
  std::lock_guard lock(m.mutex);
  if (!m.writer || m.save_requested) return false;
  m.recording = false;
  m.save_requested = true;
  m.save_success = success;
  m.save_episode_s = (omnidp::host_time_ns() - m.episode_start_ns) * 1e-9;
  m.save_done = std::move(done);
  m.drain_now = true;
  m.wake.notify_one();
  return true;
}

void Recorder::on_warning(std::function<void(const std::string&)> callback) {
  std::lock_guard call(impl_->warn_call);  // waits for a warning being delivered
  std::lock_guard lock(impl_->mutex);
  impl_->warn = std::move(callback);
}

bool Recorder::recording() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->recording;
}

bool Recorder::saving() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->save_requested;
}

std::string Recorder::error() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->error;
}

bool Recorder::failed() const {
  std::lock_guard lock(impl_->mutex);
  return !impl_->error.empty();
}

}  // namespace omnidp::recorder
