// Test helper process: writes fixture episodes whose every value is known (fixture_values.hpp).
//   episode_fixture write DIR FRAMES [mm] [announce]
//                                           synthetic clock, finalized; prints the path (with
//                                           announce, first "finalizing PARTIAL": kill tests)
//   episode_fixture crash DIR               host clock, writes until killed; logs each sample's
//                                           time to DIR/<stream>.times before appending it
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "fixture_values.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;
using namespace omnidp::test;

namespace {

struct Fixture {
  EpisodeWriter& w;
  int ppf;
  int64_t frames = 0, proprio = 0, commands = 0;
  std::vector<float> xyz;

  void frame(int64_t t) {
    xyz.resize(static_cast<size_t>(ppf) * 3);
    for (int i = 0; i < ppf; ++i)
      for (int c = 0; c < 3; ++c) xyz[i * 3 + c] = point_value(frames, i, c);
    LidarFrame f;
    f.t_ns = t;
    f.xyz = xyz;
    f.num_raw_points = static_cast<int32_t>(20000 + frames);
    f.num_cropped_points = static_cast<int32_t>(5000 + frames);
    w.append(f);
    ++frames;
  }
  void state(int64_t t) {
    ProprioSample s;
    s.t_ns = t;
    for (int j = 0; j < kNumJoints; ++j) {
      s.q[j] = q_value(proprio, j);
      s.dq[j] = 2.0 * s.q[j];
      s.tau[j] = 3.0 * s.q[j];
    }
    s.imu_quat = {1.0, q_value(proprio, 0), 0.0, 0.0};
    s.imu_gyro = {q_value(proprio, 1), q_value(proprio, 2), q_value(proprio, 3)};
    s.imu_acc = {0.0, 0.0, 9.81};
    w.append(s);
    ++proprio;
  }
  void command(int64_t t) {
    CommandSample c;
    c.t_ns = t;
    for (int a = 0; a < kNumActions; ++a) c.q_target[a] = target_value(commands, a);
    c.loco = {loco_value(commands, 0), loco_value(commands, 1), loco_value(commands, 2),
              loco_value(commands, 3)};
    w.append(c);
    TeleopSample tp;
    tp.t_ns = t;
    for (int e = 0; e < kPoseDim; ++e) {
      tp.head_pose[e] = pose_value(commands, 0, e);
      tp.left_wrist_target[e] = pose_value(commands, 1, e);
      tp.right_wrist_target[e] = pose_value(commands, 2, e);
    }
    for (int e = 0; e < kIkDim; ++e) tp.ik_solution[e] = target_value(commands, e);
    tp.ik_ok = commands % 3 != 0;
    tp.latency_ns = {commands * 10 + 1, commands * 10 + 2, commands * 10 + 3};
    w.append(tp);
    ++commands;
  }
};

int write_mode(const std::string& dir, int64_t nframes, bool mm, bool announce) {
  EpisodeWriterOptions o;
  o.task = "fixture";
  o.operator_name = "tests";
  o.start_time_ns = kFixtureStartNs;
  o.sync_to_disk = false;
  if (mm) o.lidar_precision = LidarPrecision::kMillimetre;
  EpisodeWriter w(dir, g1_joint_names(), o);
  Fixture fx{w, o.points_per_frame, 0, 0, 0, {}};
  const int64_t end = kFixtureStartNs + nframes * kFixtureFrameDtNs;
  int64_t next_frame = kFixtureStartNs + kFixtureFrameDtNs / 2;
  int64_t next_state = kFixtureStartNs;
  int64_t next_command = kFixtureCommandStartNs;
  while (true) {
    const int64_t t = std::min({next_frame, next_state, next_command});
    if (t >= end) break;
    if (t == next_state) {
      fx.state(t);
      next_state += kFixtureProprioDtNs;
    } else if (t == next_command) {
      fx.command(t);
      next_command += kFixtureCommandDtNs;
    } else {
      fx.frame(t);
      next_frame += kFixtureFrameDtNs;
    }
  }
  w.set_success(1);
  if (announce) {
    w.flush();  // everything on disk: what follows is finalize alone
    std::printf("finalizing %s\n", w.path().c_str());
    std::fflush(stdout);
  }
  std::printf("%s\n", w.finalize().c_str());
  return 0;
}

int crash_mode(const std::string& dir) {
  EpisodeWriterOptions o;
  o.task = "crash";
  EpisodeWriter w(dir, g1_joint_names(), o);
  Fixture fx{w, o.points_per_frame, 0, 0, 0, {}};
  auto open_log = [&](const char* name) {
    return ::open((dir + "/" + name + ".times").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  };
  const int frame_log = open_log("frames"), state_log = open_log("proprio"),
            command_log = open_log("command");
  std::printf("ready %s\n", w.path().c_str());
  std::fflush(stdout);
  auto log = [](int fd, int64_t t) {
    if (::write(fd, &t, sizeof t) != sizeof t) std::_Exit(3);
  };
  // Faster than the real robot (1 kHz state, 20 Hz frames), forever: the test kills us.
  for (int64_t tick = 0;; ++tick) {
    const int64_t t = now_ns();
    log(state_log, t);
    fx.state(t);
    if (tick % 10 == 0) {
      log(command_log, t);
      fx.command(t);
    }
    if (tick % 50 == 0) {
      log(frame_log, t);
      fx.frame(t);
    }
    w.poll();
    std::this_thread::sleep_for(std::chrono::microseconds(900));
  }
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc >= 4 && std::strcmp(argv[1], "write") == 0) {
      bool mm = false, announce = false;
      for (int i = 4; i < argc; ++i) {
        mm |= std::strcmp(argv[i], "mm") == 0;
        announce |= std::strcmp(argv[i], "announce") == 0;
      }
      return write_mode(argv[2], std::stoll(argv[3]), mm, announce);
    }
    if (argc == 3 && std::strcmp(argv[1], "crash") == 0) return crash_mode(argv[2]);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "episode_fixture: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr, "usage: episode_fixture write DIR FRAMES [mm] [announce] | crash DIR\n");
  return 2;
}
