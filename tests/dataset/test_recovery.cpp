#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <thread>

#include "fixture_values.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/recovery.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;
using namespace omnidp::test;

namespace {

std::vector<int64_t> read_log(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::vector<int64_t> t;
  int64_t v;
  while (in.read(reinterpret_cast<char*>(&v), sizeof v)) t.push_back(v);
  return t;
}

// A writer child process running `episode_fixture crash DIR`.
struct CrashWriter {
  pid_t pid = -1;
  std::filesystem::path partial;

  explicit CrashWriter(const std::filesystem::path& dir) {
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    pid = ::fork();
    if (pid == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::execl(OMNIDP_FIXTURE_BIN, OMNIDP_FIXTURE_BIN, "crash", dir.c_str(), nullptr);
      ::_exit(127);
    }
    ::close(fds[1]);
    FILE* out = ::fdopen(fds[0], "r");
    char line[4096] = {};
    EXPECT_NE(std::fgets(line, sizeof line, out), nullptr);
    std::fclose(out);
    std::string s(line);
    EXPECT_EQ(s.rfind("ready ", 0), 0u) << s;
    while (!s.empty() && s.back() == '\n') s.pop_back();
    partial = s.substr(6);
  }
  void kill9() {
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status));
  }
};

// Every sample logged more than 1 s before the kill must be in the recovered stream, in order.
void expect_recovered_up_to(const char* stream, const std::vector<int64_t>& logged,
                            const std::vector<int64_t>& recovered, int64_t kill_ns) {
  const int64_t horizon = kill_ns - 1'000'000'000;
  size_t required = 0;
  while (required < logged.size() && logged[required] < horizon) ++required;
  ASSERT_GE(recovered.size(), required)
      << stream << ": lost samples older than 1 s before the kill";
  for (size_t i = 0; i < recovered.size(); ++i)
    ASSERT_EQ(recovered[i], logged[i]) << stream << " row " << i;
}

}  // namespace

TEST(Recovery, SigkillAtRandomMomentsLosesAtMostTheLastSecond) {
  std::random_device rd;
  const unsigned seed = rd();
  std::mt19937 rng(seed);
  SCOPED_TRACE("seed " + std::to_string(seed));
  // One kill before the first flush can have happened, the others anywhere in 0.3..3 s.
  std::vector<double> delays_s{0.01};
  std::uniform_real_distribution<double> when(0.3, 3.0);
  for (int i = 0; i < 5; ++i) delays_s.push_back(when(rng));
  for (double delay : delays_s) {
    SCOPED_TRACE("kill after " + std::to_string(delay) + " s");
    TempDir dir;
    CrashWriter child(dir.path());
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const int64_t kill_ns = now_ns();
    child.kill9();
    ASSERT_TRUE(std::filesystem::exists(child.partial));
    const auto frames_log = read_log(dir.path() / "frames.times");
    const auto proprio_log = read_log(dir.path() / "proprio.times");
    const auto command_log = read_log(dir.path() / "command.times");

    RecoveryResult result;
    try {
      result = recover_episode(child.partial);
    } catch (const EpisodeError& e) {
      // Only acceptable when nothing was owed: no sample is older than 1 s before the kill.
      ASSERT_TRUE(proprio_log.empty() || proprio_log.front() >= kill_ns - 1'000'000'000)
          << e.what();
      continue;
    }
    EXPECT_FALSE(std::filesystem::exists(child.partial));
    EpisodeReader r(result.episode);
    EXPECT_EQ(r.attributes().status, "recovered");
    EXPECT_EQ(r.attributes().task, "crash");
    expect_recovered_up_to("frames", frames_log, r.frame_times(), kill_ns);
    expect_recovered_up_to("proprio", proprio_log, r.stream_times(Stream::kProprio), kill_ns);
    expect_recovered_up_to("command", command_log, r.stream_times(Stream::kCommand), kill_ns);
    // Teleop rows go with the commands (same times), but a kill inside a flush may land between
    // the two streams' writes: the contract is the same 1 s bound, not equal lengths.
    expect_recovered_up_to("teleop", command_log, r.stream_times(Stream::kTeleop), kill_ns);
    // Contents intact, not only the time stamps.
    for (int64_t k = 0; k < r.num_frames(); k += std::max<int64_t>(1, r.num_frames() / 7)) {
      const Frame f = r.frame(k);
      for (int i = 0; i < 4096; i += 97) ASSERT_EQ(f.xyz[i * 3 + 1], point_value(k, i, 1));
    }
    const auto p = r.read_proprio(0, r.num_rows(Stream::kProprio));
    for (size_t i = 0; i < p.size(); ++i)
      for (int j = 0; j < kNumJoints; j += 6) ASSERT_EQ(p[i].q[j], q_value(i, j)) << i;
    const auto c = r.read_commands(0, r.num_rows(Stream::kCommand));
    for (size_t i = 0; i < c.size(); ++i) ASSERT_EQ(c[i].q_target[3], target_value(i, 3)) << i;
  }
}

TEST(Recovery, RefusesAFileALiveWriterStillOwns) {
  TempDir dir;
  CrashWriter child(dir.path());  // its "ready": the file is made and locked
  try {
    recover_episode(child.partial);
    ADD_FAILURE() << "recovered a live episode";
  } catch (const EpisodeError& e) {
    EXPECT_NE(
        std::string(e.what()).find("still being written by process " + std::to_string(child.pid)),
        std::string::npos)
        << e.what();
  }
  child.kill9();
  EXPECT_NO_THROW(recover_episode(child.partial));
}

TEST(Recovery, WriterDestroyedWithoutFinalizeKeepsEverything) {
  TempDir dir;
  std::filesystem::path partial;
  {
    EpisodeWriterOptions o;
    o.points_per_frame = 4;
    o.sync_to_disk = false;
    o.task = "abandoned";
    EpisodeWriter w(dir.path(), g1_joint_names(), o);
    partial = w.path();
    std::vector<float> xyz(12, 0.25f);
    for (int k = 0; k < 25; ++k) {
      LidarFrame f;
      f.t_ns = 1000 + k;
      f.xyz = xyz;
      w.append(f);
      ProprioSample s;
      s.t_ns = 1000 + k;
      s.q.fill(k);
      w.append(s);
      CommandSample c;
      c.t_ns = 1000 + k;
      c.arm_weight = k / 24.0;
      w.append(c);
      TeleopSample t;
      t.t_ns = 1000 + k;
      t.latency_ns = {k, 2 * k, 3 * k};
      w.append(t);
    }
    w.set_success(0);
  }
  ASSERT_TRUE(std::filesystem::exists(partial));
  const auto found = find_partial_episodes(dir.path());
  ASSERT_EQ(found.size(), 1u);
  TempDir keep;
  std::filesystem::copy_file(partial, keep.path() / "copy");
  const auto result = recover_episode(found[0]);
  EXPECT_EQ(result.frames, 25);
  EXPECT_EQ(result.proprio_rows, 25);
  EXPECT_EQ(result.note, "");
  EpisodeReader r(result.episode);
  EXPECT_EQ(r.attributes().status, "recovered");
  EXPECT_EQ(r.attributes().task, "abandoned");
  EXPECT_DOUBLE_EQ(r.frame(24).qpos[3], 24.0);
  EXPECT_EQ(result.episode.filename(), "episode_000000.h5");
  // The extras come along: the arm weight of each command, the latencies of each teleop step.
  const auto commands = r.read_commands(0, 25);
  EXPECT_DOUBLE_EQ(commands[12].arm_weight, 12 / 24.0);
  EXPECT_EQ(r.read_teleop(0, 25)[7].latency_ns[2], 21);
  EXPECT_DOUBLE_EQ(r.read_doubles(path::kActionWeight, 24, 1)[0], 1.0);
  // A recovery killed after its rename, before deleting its input, left the .partial beside the
  // recovered episode: the next recover removes it.
  std::filesystem::copy_file(keep.path() / "copy", partial);
  const auto again = recover_episode(partial);
  EXPECT_NE(again.note.find("already recovered"), std::string::npos) << again.note;
  EXPECT_FALSE(std::filesystem::exists(partial));
  EXPECT_EQ(EpisodeReader(result.episode).num_frames(), 25);
}

TEST(Recovery, RejectsNamesThatAreNotPartialEpisodes) {
  TempDir dir;
  std::ofstream(dir.path() / "episode_000000.h5.partial") << "garbage";
  EXPECT_THROW(recover_episode(dir.path() / "episode_000000.h5"), EpisodeError);
  try {
    recover_episode(dir.path() / "episode_000000.h5.partial");
    FAIL();
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find("unreadable, nothing to recover"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "episode_000000.h5.partial"));
}

TEST(Recovery, APartialLeftBesideItsFinishedEpisodeIsRemovedAnOtherOneIsRefused) {
  TempDir dir;
  const auto episode = write_fixture(dir.path(), 12);
  const auto partial = dir.path() / "episode_000000.h5.partial";
  // A kill between finalize()'s rename and its delete: the complete original stays beside.
  std::filesystem::copy_file(episode, partial);
  const auto bytes = std::filesystem::file_size(episode);
  const RecoveryResult r = recover_episode(partial);
  EXPECT_FALSE(std::filesystem::exists(partial));
  EXPECT_EQ(r.episode, episode);
  EXPECT_EQ(r.frames, 12);
  EXPECT_NE(r.note.find("already finished"), std::string::npos) << r.note;
  EXPECT_EQ(std::filesystem::file_size(episode), bytes);
  EXPECT_EQ(EpisodeReader(episode).attributes().status, "complete");

  // A .partial of another recording with the same index is never merged or deleted.
  TempDir other;
  const auto other_episode = write_fixture(other.path(), 5);
  {
    EpisodeWriterOptions o;
    o.sync_to_disk = false;
    o.start_time_ns = 123;
    o.episode_index = 0;
    auto w =
        EpisodeWriter::create_at(other.path() / "episode_000000.h5.partial", g1_joint_names(), o);
    w->flush();
  }  // destroyed without finalize: a .partial, status "writing"
  try {
    recover_episode(other.path() / "episode_000000.h5.partial");
    FAIL();
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find("already exists; not overwriting it"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(other.path() / "episode_000000.h5.partial"));
  EXPECT_EQ(EpisodeReader(other_episode).num_frames(), 5);
}

TEST(Recovery, RefusesAPartialAWriterInThisProcessHoldsAndACompleteOneOfAnotherRecording) {
  TempDir dir;
  EpisodeWriterOptions o;
  o.sync_to_disk = false;
  EpisodeWriter live(dir.path(), g1_joint_names(), o);
  live.flush();
  // The lock is the writer's descriptor's own, not the process's: seen here too, and kept
  // through finalize's close and compact copy until the .partial is gone.
  try {
    recover_episode(live.path());
    FAIL() << "recovered a file its writer still holds";
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find("a writer still holds it"), std::string::npos) << e.what();
  }
  const auto episode = live.finalize();
  EXPECT_TRUE(std::filesystem::exists(episode));

  // A complete .partial whose times differ from the episode beside it is another recording.
  TempDir other, elsewhere;
  o.start_time_ns = 1000;
  const auto other_episode = EpisodeWriter(other.path(), g1_joint_names(), o).finalize();
  o.start_time_ns = 2000;
  std::filesystem::copy_file(EpisodeWriter(elsewhere.path(), g1_joint_names(), o).finalize(),
                             other.path() / "episode_000000.h5.partial");
  try {
    recover_episode(other.path() / "episode_000000.h5.partial");
    FAIL() << "deleted the .partial of another recording";
  } catch (const EpisodeError& e) {
    EXPECT_NE(std::string(e.what()).find("already exists; not overwriting it"), std::string::npos)
        << e.what();
  }
  EXPECT_TRUE(std::filesystem::exists(other.path() / "episode_000000.h5.partial"));
  EXPECT_EQ(EpisodeReader(other_episode).attributes().start_time_ns, 1000);
}

TEST(Recovery, SigkillDuringFinalizeLeavesOneCompleteEpisodeAfterRecover) {
  // A fixture writer that says "finalizing PARTIAL" once all its rows are on disk.
  struct Child {
    pid_t pid = -1;
    FILE* out = nullptr;
    std::string line() {
      char buf[4096] = {};
      return std::fgets(buf, sizeof buf, out) ? std::string(buf) : std::string();
    }
    int wait() {
      int status = 0;
      ::waitpid(pid, &status, 0);
      std::fclose(out);
      return status;
    }
  };
  auto spawn = [](const std::filesystem::path& dir) {
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    Child c;
    c.pid = ::fork();
    if (c.pid == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      ::execl(OMNIDP_FIXTURE_BIN, OMNIDP_FIXTURE_BIN, "write", dir.c_str(), "20", "announce",
              nullptr);
      ::_exit(127);
    }
    ::close(fds[1]);
    c.out = ::fdopen(fds[0], "r");
    return c;
  };
  // How long one finalize takes here (the shortest of three), so the kills land inside it.
  int64_t finalize_us = std::numeric_limits<int64_t>::max();
  for (int i = 0; i < 3; ++i) {
    TempDir dir;
    Child c = spawn(dir.path());
    ASSERT_EQ(c.line().rfind("finalizing ", 0), 0u);
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_FALSE(c.line().empty());
    finalize_us = std::min<int64_t>(
        finalize_us,
        std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0)
            .count());
    EXPECT_EQ(c.wait(), 0);
  }
  std::mt19937 rng(std::random_device{}());
  int killed_in_finalize = 0;
  for (int round = 0; round < 16; ++round) {
    TempDir dir;
    Child c = spawn(dir.path());
    ASSERT_EQ(c.line().rfind("finalizing ", 0), 0u);
    // Anywhere in finalize: frame-aligned rows, the compact copy, the rename, the delete.
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int64_t>(0, finalize_us)(rng)));
    ::kill(c.pid, SIGKILL);
    killed_in_finalize += WIFSIGNALED(c.wait());

    for (const auto& partial : find_partial_episodes(dir.path()))
      EXPECT_NO_THROW(recover_episode(partial));
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir.path()))
      names.push_back(e.path().filename().string());
    ASSERT_EQ(names, std::vector<std::string>{"episode_000000.h5"}) << "round " << round;
    EpisodeReader r(dir.path() / "episode_000000.h5");
    EXPECT_EQ(r.num_frames(), 20) << "round " << round;
    EXPECT_EQ(r.num_rows(Stream::kProprio), 20 * kFixtureFrameDtNs / kFixtureProprioDtNs);
    EXPECT_EQ(r.frame(19).xyz[5], point_value(19, 1, 2));
  }
  EXPECT_GE(killed_in_finalize, 6)
      << "the kills missed finalize (" << finalize_us << " us): the test proves little";
}
