#include "omnidp/session/teleop_session.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "omnidp/clock.hpp"

namespace omnidp::session {

void SessionOptions::validate() const {
  if (!std::isfinite(rate_hz) || rate_hz < 10 || rate_hz > 1000)
    throw std::invalid_argument("session: rate_hz must be within 10..1000, got " +
                                std::to_string(rate_hz));
  if (!(episode_duration_s >= 0))
    throw std::invalid_argument("session: episode_duration_s must be >= 0");
  if (episode_duration_success < -1 || episode_duration_success > 1)
    throw std::invalid_argument("session: episode_duration_success must be -1, 0 or 1");
  if (max_episodes < 0) throw std::invalid_argument("session: max_episodes must be >= 0");
  if (!(robot_wait_s > 0)) throw std::invalid_argument("session: robot_wait_s must be > 0");
  if (!std::isfinite(xr_frame_wait_s) || xr_frame_wait_s <= 0 || xr_frame_wait_s > 1.0)
    throw std::invalid_argument("session: xr_frame_wait_s must be within 0..1 s, got " +
                                std::to_string(xr_frame_wait_s));
  teleop.validate();
}

std::optional<Command> command_for_key(char key) {
  switch (key) {
    case 's':
      return Command::kStart;
    case 'y':
      return Command::kSaveSuccess;
    case 'n':
      return Command::kSaveFailure;
    case 'u':
      return Command::kSaveUnlabelled;
    case 'd':
      return Command::kDiscard;
    case 'q':
      return Command::kQuit;
    default:
      return std::nullopt;
  }
}

namespace {

// The last N values of one measurement.
class Window {
 public:
  explicit Window(size_t n = 1000) : values_(n) {}
  void add(double v) { values_[next_++ % values_.size()] = v; }
  std::pair<double, double> p50_p99() const {
    const size_t n = std::min(next_, values_.size());
    if (n == 0) return {0, 0};
    std::vector<double> v(values_.begin(), values_.begin() + n);
    std::sort(v.begin(), v.end());
    return {v[n / 2], v[std::min(n - 1, (n * 99) / 100)]};
  }

 private:
  std::vector<double> values_;
  size_t next_ = 0;
};
}  // namespace

struct TeleopSession::Impl {
  SessionOptions options;
  xr::XrSource& source;
  recorder::Recorder* recorder;
  std::unique_ptr<robot::RobotLink> link;
  std::unique_ptr<teleop::TeleopController> controller;
  std::unique_ptr<xr::XrTraceWriter> trace_writer;
  teleop::EpisodeButtons buttons;

  mutable std::mutex mutex;  // guards everything below
  std::deque<Command> commands;
  std::function<void(const std::string&)> message_cb;
  std::function<void(const StepReport&)> step_cb;
  std::function<void(const teleop::TeleopStep&, const robot::RobotState&)> control_cb;
  SessionStatus status;
  Window xr_age, ik, publish, xr_to_wire;
  std::vector<std::filesystem::path> saved;
  int64_t episode_start_ns = 0;
  int64_t last_xr_t_ns = INT64_MIN;
  bool failure_reported = false;
  uint64_t send_failures = 0;
  std::array<int64_t, 2048> step_mono_ns{};  // steady clock of the latest steps (ring)
  uint64_t step_count = 0;
  bool was_implausible = false;  // control thread only
  int64_t last_implausible_said = INT64_MIN / 2;

  Impl(const SessionOptions& o, xr::XrSource& s, recorder::Recorder* r)
      : options(o), source(s), recorder(r) {}

  void report_other_writers(const robot::OtherCommandWriters& others) {
    int before;
    {
      std::lock_guard lock(mutex);
      before = status.other_command_writers;
      status.other_command_writers = others.total();
    }
    if (others.total() > before)
      say("warning: another program is commanding the robot (" + others.describe() +
          "): two programs commanding the arms fight; stop the other one (omnidp doctor lists "
          "them)");
    else if (others.total() == 0 && before > 0)
      say("the other program commanding the robot is gone");
  }

  void say(const std::string& text) {
    std::function<void(const std::string&)> cb;
    {
      std::lock_guard lock(mutex);
      cb = message_cb;
    }
    if (cb) cb(text);
  }

  // Waits for the robot (DDS discovery takes up to ~0.5 s), and briefly for the hands: the
  // filter starts from the measured pose, and an unheard hand would start from 0. Says what is
  // missing. False when stopped first.
  bool await_robot(const std::atomic<bool>& stop) {
    if (!link->wait_for_state(options.robot_wait_s, std::numeric_limits<int64_t>::max(), stop))
      return false;
    const auto hands_end = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (link->staleness(host_time_ns()).left_hand ||
           link->staleness(host_time_ns()).right_hand) {
      if (stop || std::chrono::steady_clock::now() >= hands_end) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    {
      const auto st = link->staleness(host_time_ns());
      if (st.left_hand || st.right_hand)
        say(std::string("warning: no state from the ") +
            (st.left_hand && st.right_hand ? "Dex3 hands (rt/dex3/left/state, rt/dex3/right/state)"
             : st.left_hand                ? "left Dex3 hand (rt/dex3/left/state)"
                                           : "right Dex3 hand (rt/dex3/right/state)") +
            " within 1 s: recorded as NaN (not heard), targets start from the open hand");
    }

    // Walking goes through the robot's locomotion service: say now if it will not walk.
    if (auto why = link->check_loco_service()) say("warning: " + *why);
    return true;
  }

  // A new XR frame: into the trace being saved, and its episode buttons into `pending`. True
  // when it is new.
  bool take_xr_frame(const std::optional<xr::XrFrame>& xr, std::deque<Command>& pending) {
    const bool new_frame = xr && xr->t_ns != last_xr_t_ns;
    if (new_frame) {
      last_xr_t_ns = xr->t_ns;
      if (trace_writer) trace_writer->append(*xr);
      switch (buttons.update(*xr)) {
        case teleop::EpisodeEvent::kStartOrSave:
          pending.push_back(recording() ? Command::kSaveSuccess : Command::kStart);
          break;
        case teleop::EpisodeEvent::kSaveFailure:
          pending.push_back(Command::kSaveFailure);
          break;
        case teleop::EpisodeEvent::kDiscard:
          pending.push_back(Command::kDiscard);
          break;
        case teleop::EpisodeEvent::kNone:
          break;
      }
    }
    return new_frame;
  }

  // The recorder's writer stopped on an error: said once, and what was written is saved.
  void report_recorder_failure() {
    if (recorder && recorder->failed() && !failure_reported) {
      failure_reported = true;
      say("recording stopped: " + recorder->error() + " (what was written is kept)");
      recorder->save_episode_async(-1, [this](const recorder::Recorder::SaveResult& r) {
        {
          std::lock_guard lock(mutex);
          if (r.path) {
            saved.push_back(*r.path);
            ++status.episodes_saved;
          } else {
            ++status.episodes_failed;
          }
        }
        say(r.path ? "the episode up to the error is saved: " + r.path->filename().string()
                   : "the episode could not be finalized (" + r.error + "): run omnidp recover");
      });
    }
  }

  // After a step is on the wire: its /raw/teleop row, a tracking glitch said, the status and
  // latency statistics, the step callback.
  void record_step(const teleop::TeleopStep& step, const std::optional<xr::XrFrame>& xr, bool fresh,
                   bool on_xr_frame, int64_t now, int64_t mono, int64_t loop_start,
                   int64_t publish_ns, int64_t published) {
    dataset::TeleopSample sample = step.sample;
    sample.latency_ns[2] = publish_ns;
    if (recording()) recorder->push(sample);
    const bool implausible = step.implausible[0] || step.implausible[1];
    if (implausible && !was_implausible && mono - last_implausible_said >= 5'000'000'000) {
      last_implausible_said = mono;
      say(std::string("tracking glitch: the ") +
          (step.implausible[0] && step.implausible[1] ? "controllers'"
           : step.implausible[0]                      ? "left controller's"
                                                      : "right controller's") +
          " pose is implausible (too far from the headset or moving faster than a hand): "
          "that arm holds");
    }
    was_implausible = implausible;
    std::function<void(const StepReport&)> cb;
    {
      std::lock_guard lock(mutex);
      SessionStatus& s = status;
      if (implausible) ++s.implausible_steps;
      s.phase = step.phase;
      s.xr_fresh = step.xr_fresh;
      s.deadman = step.deadman;
      s.engaged = step.engaged;
      s.robot_ok = fresh;
      ++s.steps;
      s.steps_on_xr_frame += on_xr_frame;
      s.steps_ik_ok += sample.ik_ok;
      s.latency.loop_hz_average = s.steps / std::max(1e-9, (mono - loop_start) * 1e-9);
      step_mono_ns[step_count++ % step_mono_ns.size()] = mono;
      ik.add(sample.latency_ns[1] * 1e-6);
      publish.add(publish_ns * 1e-6);
      if (step.xr_fresh) {
        xr_age.add(sample.latency_ns[0] * 1e-6);
        xr_to_wire.add((published - xr->t_ns) * 1e-6);
      }
      cb = step_cb;
    }
    if (cb) cb({xr ? xr->t_ns : 0, step.xr_fresh, now, published, on_xr_frame});
  }

  // control_call is held across the call: on_control() returns once a call in flight is done.
  std::mutex control_call;
  void tell_control(const teleop::TeleopStep& step, const robot::RobotState& state) {
    std::lock_guard call(control_call);
    if (control_cb) control_cb(step, state);
  }

  bool recording() const { return recorder && recorder->recording(); }
  bool start_pending = false;  // X pressed while the previous episode was being saved

  void start_episode(int64_t now) {
    if (!recorder) return say("not recording: start omnidp teleop with --record DIR");
    if (recording()) return say("an episode is already recording");
    // The control loop never waits for the disk: the start follows once the save is done.
    if (recorder->saving()) {
      if (!start_pending)
        say("still saving the previous episode: the new one starts when it is on disk");
      start_pending = true;
      return;
    }
    start_pending = false;
    try {
      recorder->start_episode();
    } catch (const std::exception& e) {
      return say(std::string("cannot start an episode: ") + e.what());
    }
    episode_start_ns = now;
    failure_reported = false;
    say("episode started");
  }

  void save_episode(int success) {
    if (!recorder || !recording()) return say("no episode is recording");
    // The writer thread finalizes; the control loop goes on.
    recorder->save_episode_async(success, [this, success](const recorder::Recorder::SaveResult& r) {
      if (!r.path) {
        {
          std::lock_guard lock(mutex);
          ++status.episodes_failed;
        }
        say("saving the episode failed: " + r.error + " (the .partial stays: run omnidp recover)");
        return;
      }
      int n;
      {
        std::lock_guard lock(mutex);
        saved.push_back(*r.path);
        n = ++status.episodes_saved;
      }
      const auto& st = r.stats;
      {
        char brief[160];
        std::snprintf(brief, sizeof brief, "%s %s: %.1f s, %llu frames, %llu dropped",
                      r.path->filename().c_str(),
                      success == 1   ? "success"
                      : success == 0 ? "failure"
                                     : "unlabelled",
                      st.episode_s, static_cast<unsigned long long>(st.frames),
                      static_cast<unsigned long long>(st.dropped));
        std::lock_guard lock(mutex);
        status.last_save = brief;
      }
      const char* label = success == 1 ? "success" : success == 0 ? "failure" : "unlabelled";
      char line[480];
      std::snprintf(
          line, sizeof line,
          "episode saved (%s): %s — %.1f s, %llu frames, %llu proprio, %llu commands, %llu "
          "teleop, %llu dropped, %llu sparse frames, %llu joint-state gaps (longest %.0f ms) [%d "
          "saved]",
          label, r.path->filename().c_str(), st.episode_s,
          static_cast<unsigned long long>(st.frames), static_cast<unsigned long long>(st.proprio),
          static_cast<unsigned long long>(st.commands), static_cast<unsigned long long>(st.teleop),
          static_cast<unsigned long long>(st.dropped),
          static_cast<unsigned long long>(st.sparse_frames),
          static_cast<unsigned long long>(st.proprio_gaps), st.max_proprio_gap_ns / 1e6, n);
      say(line);
    });
  }

  void discard_episode() {
    if (!recorder || !recording()) return say("no episode is recording");
    recorder->discard_episode();
    {
      std::lock_guard lock(mutex);
      ++status.episodes_discarded;
    }
    say("episode discarded");
  }

  // Returns false when the session should end.
  bool handle(Command c, int64_t now) {
    switch (c) {
      case Command::kStart:
        start_episode(now);
        break;
      case Command::kSaveSuccess:
        save_episode(1);
        break;
      case Command::kSaveFailure:
        save_episode(0);
        break;
      case Command::kSaveUnlabelled:
        save_episode(-1);
        break;
      case Command::kDiscard:
        discard_episode();
        break;
      case Command::kQuit:
        return false;
    }
    return true;
  }

  bool episodes_done() {
    std::lock_guard lock(mutex);
    return options.max_episodes > 0 && status.episodes_saved >= options.max_episodes;
  }
};

TeleopSession::TeleopSession(const SessionOptions& options, xr::XrSource& source,
                             recorder::Recorder* recorder) {
  options.validate();
  impl_ = std::make_unique<Impl>(options, source, recorder);
  impl_->link = std::make_unique<robot::RobotLink>(options.link);
  impl_->link->advertise_commands();  // a recorder matches them while the robot is awaited
  impl_->controller =
      std::make_unique<teleop::TeleopController>(robot::RobotModel::g1(), options.teleop);
  if (options.save_xr_trace)
    impl_->trace_writer = std::make_unique<xr::XrTraceWriter>(*options.save_xr_trace);
  if (recorder) recorder->on_warning([this](const std::string& w) { impl_->say("warning: " + w); });
}

TeleopSession::~TeleopSession() {
  if (impl_->recorder) impl_->recorder->on_warning(nullptr);
}

robot::RobotLink& TeleopSession::link() { return *impl_->link; }

void TeleopSession::post(Command command) {
  std::lock_guard lock(impl_->mutex);
  impl_->commands.push_back(command);
}

void TeleopSession::on_message(std::function<void(const std::string&)> callback) {
  std::lock_guard lock(impl_->mutex);
  impl_->message_cb = std::move(callback);
}

void TeleopSession::on_step(std::function<void(const StepReport&)> callback) {
  std::lock_guard lock(impl_->mutex);
  impl_->step_cb = std::move(callback);
}

void TeleopSession::on_control(
    std::function<void(const teleop::TeleopStep&, const robot::RobotState&)> callback) {
  std::lock_guard call(impl_->control_call);
  impl_->control_cb = std::move(callback);
}

std::vector<std::filesystem::path> TeleopSession::saved() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->saved;
}

SessionStatus TeleopSession::status() const {
  const Impl& m = *impl_;
  SessionStatus s;
  {
    std::lock_guard lock(m.mutex);
    s = m.status;
    std::tie(s.latency.xr_age_p50, s.latency.xr_age_p99) = m.xr_age.p50_p99();
    std::tie(s.latency.ik_p50, s.latency.ik_p99) = m.ik.p50_p99();
    std::tie(s.latency.publish_p50, s.latency.publish_p99) = m.publish.p50_p99();
    std::tie(s.latency.xr_to_wire_p50, s.latency.xr_to_wire_p99) = m.xr_to_wire.p50_p99();
    // Steps in the last second, counted now: a loop that stopped shows 0 at once.
    const int64_t now = monotonic_ns();
    const uint64_t n = std::min<uint64_t>(m.step_count, m.step_mono_ns.size());
    int recent = 0;
    for (uint64_t i = 0; i < n; ++i) recent += now - m.step_mono_ns[i] <= 1'000'000'000;
    s.latency.loop_hz = recent;
  }
  if (m.recorder) s.recorder = m.recorder->stats();
  return s;
}

void TeleopSession::run(const std::atomic<bool>& stop) {
  Impl& m = *impl_;
  using clock = std::chrono::steady_clock;
  if (!m.await_robot(stop)) return;

  // Two programs commanding the arms make them fight (each blends its own targets): say so.
  robot::OtherWriterWatch other_writers;
  double loco_height = m.options.teleop.loco.height_default;  // the last height sent

  const auto clock_period_ns = static_cast<int64_t>(1e9 / m.options.rate_hz);
  const auto xr_wait_ns =
      std::max(clock_period_ns, static_cast<int64_t>(m.options.xr_frame_wait_s * 1e9));
  bool woke_on_frame = false;  // the wait before this step ended as an XR frame arrived
  bool ending = false, warned_stale = false, started = false;
  int64_t ending_since = 0;
  std::exception_ptr failure;
  std::optional<robot::RobotState> last_state;
  const int64_t loop_start = monotonic_ns();
  m.source.start(host_time_ns());
  auto begin_ending = [&](int64_t mono) {
    if (ending) return;
    ending = true;
    if (m.recording()) m.save_episode(-1);
    m.controller->stop(mono);
    ending_since = mono;
    if (started) m.say("ramping the arms down");
  };
  for (;;) {
    const int64_t now = host_time_ns();
    const int64_t mono = monotonic_ns();
    bool stepped_on_frame = false;  // this step steers by a frame whose arrival woke it
    try {
      // Commands from other threads and from the XR buttons.
      std::deque<Command> pending;
      {
        std::lock_guard lock(m.mutex);
        pending.swap(m.commands);
      }
      const std::optional<xr::XrFrame> xr = m.source.latest(now);
      stepped_on_frame = m.take_xr_frame(xr, pending) && woke_on_frame;
      if (!ending) {
        for (Command c : pending)
          if (!m.handle(c, now)) begin_ending(mono);
        if (!ending && m.start_pending && !m.recorder->saving()) m.start_episode(now);
        if (!ending && m.recording() && m.options.episode_duration_s > 0 &&
            (now - m.episode_start_ns) * 1e-9 >= m.options.episode_duration_s)
          m.save_episode(m.options.episode_duration_success);
        m.report_recorder_failure();
        if (stop || m.episodes_done() ||
            (m.options.quit_when_source_ends && m.source.finished(now)))
          begin_ending(mono);
      }

      if (const auto others = other_writers.poll(*m.link, mono)) m.report_other_writers(*others);
      for (const std::string& p : m.link->take_loco_problems()) m.say("warning: walking: " + p);

      const auto state = m.link->state();
      const bool fresh = state && !m.link->staleness(now).body;
      if (fresh) last_state = state;
      // Once driving, the ramp-down goes on without fresh state: it only holds targets.
      const bool drive = fresh || (started && ending && last_state);
      if (drive) {
        warned_stale = false;
        if (!started) {
          m.controller->start(*last_state, mono);
          started = true;
          if (m.options.auto_start && !ending) m.start_episode(now);
        }
        const teleop::TeleopStep step =
            m.controller->step(xr ? &*xr : nullptr, *last_state, now, mono);
        const auto t_pub = clock::now();
        loco_height = step.loco.height;
        const bool loco_sent = m.link->send(step.loco);  // loco and hands before the arms
        const bool sent = m.link->send(step.command) && loco_sent;
        const int64_t published = host_time_ns();
        const int64_t publish_ns =
            std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now() - t_pub).count();
        if (!sent && m.send_failures++ % 1000 == 0)
          m.say("a command was not sent (rejected or DDS write failed): " +
                std::to_string(m.send_failures) + " so far");
        m.record_step(step, xr, fresh, stepped_on_frame, now, mono, loop_start, publish_ns,
                      published);
        m.tell_control(step, *last_state);
      } else {
        {
          std::lock_guard lock(m.mutex);
          m.status.robot_ok = false;
        }
        // Nobody hears the robot: hold the arms (send nothing) but stop walking.
        if (started) m.link->send(robot::LocoCommand{0, 0, 0, loco_height});
        if (!warned_stale) {
          warned_stale = true;
          m.say("robot state is stale (no rt/lowstate for 100 ms): arms hold, walking stops");
        }
      }
    } catch (const std::exception& e) {
      // Whatever failed, the arms are handed back gently before the error leaves the session.
      if (!failure) failure = std::current_exception();
      m.say(std::string("error: ") + e.what() + (started ? "; ramping the arms down" : ""));
      if (!ending) {
        ending = true;
        m.controller->stop(mono);
        ending_since = mono;
      }
    }
    if (ending && (m.controller->finished() || !started ||
                   mono - ending_since >
                       static_cast<int64_t>((m.options.teleop.filter.ramp_down_s + 2.0) * 1e9)))
      break;

    // The next step: as the next XR frame arrives, or on the clock. After a step on a new
    // frame the clock waits xr_frame_wait_s for the next (a headset streams every 11-14 ms);
    // otherwise it steps every 1 / rate_hz. A step that took longer than the clock's period is
    // an overrun: the next follows at once, and no burst of late steps catches up.
    const int64_t step_end = monotonic_ns();
    if (step_end - mono > clock_period_ns) {
      std::lock_guard lock(m.mutex);
      ++m.status.overruns;
    }
    const int64_t deadline = mono + (stepped_on_frame ? xr_wait_ns : clock_period_ns);
    woke_on_frame = m.options.step_on_xr_frame
                        ? m.source.wait_for_frame(m.last_xr_t_ns, deadline)
                        : m.source.XrSource::wait_for_frame(m.last_xr_t_ns, deadline);  // sleeps
  }
  // A save in progress finishes before the session reports.
  if (m.recorder) {
    try {
      m.recorder->stop_episode(-1);
    } catch (const std::exception& e) {
      m.say(std::string("saving failed: ") + e.what());
    }
  }
  if (failure) std::rethrow_exception(failure);
}

}  // namespace omnidp::session
