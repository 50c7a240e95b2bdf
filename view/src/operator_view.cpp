#include "omnidp/view/operator_view.hpp"

#include <time.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <random>
#include <stdexcept>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"

namespace omnidp::view {

void OperatorViewOptions::validate() const {
  if (!(robot_rate_hz >= 1 && robot_rate_hz <= 120))
    throw std::invalid_argument("view: robot_rate_hz must be within 1..120");
  if (!(hud_rate_hz >= 0.5 && hud_rate_hz <= 30))
    throw std::invalid_argument("view: hud_rate_hz must be within 0.5..30");
  if (max_full_points == 0 || max_full_points > 1'000'000)
    throw std::invalid_argument("view: max_full_points must be within 1..1000000");
  if (lidar_stale_ns <= 0) throw std::invalid_argument("view: lidar_stale_ns must be > 0");
  prepare.validate();
}

HudState make_hud(const session::SessionStatus& s, const robot::Staleness& st,
                  std::optional<double> lidar_hz, bool lidar_stale,
                  std::optional<double> ik_share) {
  HudState h;
  const auto& r = s.recorder;
  h.recording = r.recording;
  h.saved = s.episodes_saved;
  h.discarded = s.episodes_discarded;
  h.failed = s.episodes_failed;
  h.episode = r.recording ? h.saved + h.discarded + h.failed + 1 : 0;
  h.episode_s = r.recording ? r.episode_s : 0;
  h.robot_ok = s.robot_ok;
  if (st.body) h.stale.push_back("rt/lowstate");
  if (st.left_hand) h.stale.push_back("rt/dex3/left/state");
  if (st.right_hand) h.stale.push_back("rt/dex3/right/state");
  if (lidar_stale) h.stale.push_back("LiDAR");
  h.lidar_hz = lidar_hz;
  h.ik_ok_share = ik_share;
  if (s.latency.xr_to_wire_p99 > 0) {  // 0: no fresh XR sample steered a step yet
    h.xr_to_wire_p50_ms = s.latency.xr_to_wire_p50;
    h.xr_to_wire_p99_ms = s.latency.xr_to_wire_p99;
  }
  if (s.steps > 0) h.loop_hz = s.latency.loop_hz;
  h.phase = robot::to_string(s.phase);
  if (s.other_command_writers > 0)
    h.warnings.push_back("OTHER WRITER: another program commands the arms");
  if (st.left_hand && !st.body) h.warnings.push_back("left hand not heard");
  if (st.right_hand && !st.body) h.warnings.push_back("right hand not heard");
  if (!r.error.empty()) h.warnings.push_back("RECORDING STOPPED: " + r.error);
  if (s.episodes_failed > 0)
    h.warnings.push_back(std::to_string(s.episodes_failed) +
                         " episode(s) not saved: omnidp recover");
  if (r.dropped > 0) h.warnings.push_back(std::to_string(r.dropped) + " samples dropped");
  if (r.disk_free_bytes) {
    h.disk_free_gb = static_cast<double>(*r.disk_free_bytes) / 1e9;
    if (*r.disk_free_bytes < 2'000'000'000ull) h.warnings.push_back("disk nearly full");
  }
  if (lidar_stale && lidar_hz) h.warnings.push_back("LiDAR silent");
  h.last_save = s.last_save;
  return h;
}

namespace {
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + ts.tv_nsec * 1e-9;
}
}  // namespace

struct OperatorView::Impl {
  session::TeleopSession& session;
  xr::ViewSink& sink;
  OperatorViewOptions options;
  RobotViewModel model;
  robot::KinematicsData fk;
  std::mt19937_64 rng;
  lidar::PreparedFrame prepared;
  std::string message;

  mutable std::mutex mutex;  // guards the hand-over below
  std::condition_variable wake;
  bool quit = false;
  // The newest cloud.
  bool cloud_pending = false;
  int64_t cloud_t_ns = 0;
  std::vector<float> cloud_xyz;
  std::deque<int64_t> cloud_arrivals;  // steady clock, last second
  int64_t last_cloud_mono = 0;         // 0: never
  // The newest control step.
  bool step_pending = false;
  robot::RobotState state;
  std::array<std::optional<Eigen::Isometry3d>, 2> targets;
  std::array<bool, 2> engaged{}, ik_ok{};
  struct IkTally {
    int64_t mono;
    int engaged, reached;
  };
  std::deque<IkTally> ik_tally;  // last ~10 s of steps with an engaged arm
  OperatorViewStats stats;
  double encode_ms_sum = 0;
  uint64_t clouds_encoded = 0;  // clouds that gave at least one message
  std::thread thread;

  Impl(session::TeleopSession& s, xr::ViewSink& k, const OperatorViewOptions& o)
      : session(s),
        sink(k),
        options(o),
        model(RobotViewModel::make(robot::RobotModel::g1())),
        rng(o.seed) {}

  // Control thread: a copy of what the view needs.
  void on_control(const teleop::TeleopStep& step, const robot::RobotState& measured) {
    const int64_t mono = monotonic_ns();
    std::lock_guard lock(mutex);
    state = measured;
    engaged = step.engaged;
    int n_engaged = 0, n_reached = 0;
    for (int a = 0; a < 2; ++a) {
      ik_ok[a] = step.ik[a].reached;
      const auto& p = a == 0 ? step.sample.left_wrist_target : step.sample.right_wrist_target;
      // Pose7: x y z, qw qx qy qz
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
      T.linear() = Eigen::Quaterniond(p[3], p[4], p[5], p[6]).normalized().toRotationMatrix();
      targets[a] = T;
      if (step.engaged[a]) {
        ++n_engaged;
        n_reached += step.ik[a].reached;
      }
    }
    if (n_engaged > 0) ik_tally.push_back({mono, n_engaged, n_reached});
    while (!ik_tally.empty() && mono - ik_tally.front().mono > 10'000'000'000) ik_tally.pop_front();
    step_pending = true;
  }

  void publish_robot() {
    robot::RobotState measured;
    std::array<std::optional<Eigen::Isometry3d>, 2> t;
    std::array<bool, 2> e{}, ok{};
    {
      std::lock_guard lock(mutex);
      if (!step_pending) return;
      step_pending = false;
      measured = state;
      t = targets;
      e = engaged;
      ok = ik_ok;
    }
    sink.publish_view(xr::ViewChannel::kRobot,
                      robot_message(robot_view(model, fk, measured, t, e, ok)));
    std::lock_guard lock(mutex);
    ++stats.robot_out;
  }

  void publish_hud() {
    const int64_t mono = monotonic_ns();
    std::optional<double> hz, ik_share;
    bool lidar_stale;
    {
      std::lock_guard lock(mutex);
      while (!cloud_arrivals.empty() && mono - cloud_arrivals.front() > 1'000'000'000)
        cloud_arrivals.pop_front();
      if (last_cloud_mono != 0) hz = static_cast<double>(cloud_arrivals.size());
      lidar_stale = last_cloud_mono == 0 || mono - last_cloud_mono > options.lidar_stale_ns;
      int64_t n = 0, reached = 0;
      for (const auto& t : ik_tally)
        if (mono - t.mono <= 10'000'000'000) {
          n += t.engaged;
          reached += t.reached;
        }
      if (n > 0) ik_share = static_cast<double>(reached) / static_cast<double>(n);
    }
    const auto status = session.status();
    const auto staleness = session.link().staleness(host_time_ns());
    sink.publish_view(xr::ViewChannel::kHud,
                      hud_message(make_hud(status, staleness, hz, lidar_stale, ik_share)));
    std::lock_guard lock(mutex);
    ++stats.hud_out;
  }

  void publish_cloud(std::vector<float>& xyz, int64_t t_ns) {
    const auto t0 = std::chrono::steady_clock::now();
    int out = 0;
    if (sink.view_wanted(xr::ViewChannel::kCloudFull)) {
      encode_cloud(CloudKind::kFull, t_ns, xyz, options.max_full_points, NAN, message);
      sink.publish_view(xr::ViewChannel::kCloudFull, message);
      ++out;
    }
    if (sink.view_wanted(xr::ViewChannel::kCloudCropped)) {
      lidar::prepare_frame(xyz, options.prepare, rng, prepared);
      encode_cloud(CloudKind::kCropped, t_ns, prepared.xyz,
                   static_cast<size_t>(options.prepare.points_per_frame),
                   static_cast<float>(options.prepare.crop_radius_m), message);
      sink.publish_view(xr::ViewChannel::kCloudCropped, message);
      ++out;
    }
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(mutex);
    stats.clouds_out += out;
    if (out > 0) {
      encode_ms_sum += ms;
      stats.encode_ms_mean = encode_ms_sum / static_cast<double>(++clouds_encoded);
    }
  }

  void run() {
    using clock = std::chrono::steady_clock;
    const auto robot_period = std::chrono::duration_cast<clock::duration>(
        std::chrono::duration<double>(1.0 / options.robot_rate_hz));
    const auto hud_period = std::chrono::duration_cast<clock::duration>(
        std::chrono::duration<double>(1.0 / options.hud_rate_hz));
    auto next_robot = clock::now(), next_hud = clock::now();
    std::vector<float> xyz;  // the cloud being encoded (swapped with the pending one)
    for (;;) {
      int64_t t_ns = 0;
      bool cloud = false;
      {
        std::unique_lock lock(mutex);
        wake.wait_until(lock, std::min(next_robot, next_hud),
                        [&] { return quit || cloud_pending; });
        if (quit) break;
        if (cloud_pending) {
          cloud_pending = false;
          xyz.swap(cloud_xyz);
          t_ns = cloud_t_ns;
          cloud = true;
        }
      }
      if (cloud) publish_cloud(xyz, t_ns);
      const auto now = clock::now();
      if (now >= next_robot) {
        publish_robot();
        next_robot = std::max(next_robot + robot_period, now);
      }
      if (now >= next_hud) {
        publish_hud();
        next_hud = std::max(next_hud + hud_period, now);
      }
      std::lock_guard lock(mutex);
      stats.thread_cpu_s = thread_cpu_s();
    }
  }
};

OperatorView::OperatorView(session::TeleopSession& session, xr::ViewSink& sink,
                           const OperatorViewOptions& options) {
  options.validate();
  impl_ = std::make_unique<Impl>(session, sink, options);
  Impl* m = impl_.get();
  session.on_control([m](const teleop::TeleopStep& step, const robot::RobotState& state) {
    m->on_control(step, state);
  });
  impl_->thread = std::thread([m] { m->run(); });
}

OperatorView::~OperatorView() {
  impl_->session.on_control(nullptr);  // a call in flight finishes before the lock is free
  {
    std::lock_guard lock(impl_->mutex);
    impl_->quit = true;
  }
  impl_->wake.notify_all();
  impl_->thread.join();
}

void OperatorView::push_cloud(int64_t t_ns, std::span<const float> xyz) {
  Impl& m = *impl_;
  const int64_t mono = monotonic_ns();
  {
    std::lock_guard lock(m.mutex);
    ++m.stats.clouds_in;
    if (m.cloud_pending) ++m.stats.clouds_skipped;
    m.cloud_xyz.assign(xyz.begin(), xyz.end());
    m.cloud_t_ns = t_ns;
    m.cloud_pending = true;
    m.cloud_arrivals.push_back(mono);
    m.last_cloud_mono = mono;
  }
  m.wake.notify_one();
}

std::unique_ptr<CloudRelay::Attachment> CloudRelay::attach(OperatorView& view) {
  std::lock_guard lock(mutex_);
  view_ = &view;
  return std::make_unique<Attachment>(*this);
}

CloudRelay::Attachment::~Attachment() {
  std::lock_guard lock(relay_.mutex_);
  relay_.view_ = nullptr;
}

void CloudRelay::push(int64_t t_ns, std::span<const float> xyz) {
  std::lock_guard lock(mutex_);
  if (view_) view_->push_cloud(t_ns, xyz);
}

OperatorViewStats OperatorView::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

}  // namespace omnidp::view
