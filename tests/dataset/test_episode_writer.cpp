#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "fixture_values.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_summary.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/format.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;
using namespace omnidp::test;
using omnidp::sim::SyntheticEpisodeOptions;
using omnidp::sim::write_synthetic_episode;

namespace {

EpisodeWriterOptions small_options() {
  EpisodeWriterOptions o;
  o.points_per_frame = 8;
  o.sync_to_disk = false;
  o.start_time_ns = 0;
  return o;
}

std::vector<float> cloud(int n, float v) { return std::vector<float>(n * 3, v); }

void append_frame(EpisodeWriter& w, int64_t t, const std::vector<float>& xyz) {
  LidarFrame f;
  f.t_ns = t;
  f.xyz = xyz;
  f.num_raw_points = 100;
  f.num_cropped_points = 50;
  w.append(f);
}

}  // namespace

TEST(EpisodeWriter, FixtureEpisodeReadsBackExactly) {
  TempDir dir;
  const auto file = write_fixture(dir.path(), 30);
  EXPECT_EQ(file.filename(), "episode_000000.h5");
  EpisodeReader r(file);
  const auto& a = r.attributes();
  EXPECT_EQ(a.status, "complete");
  EXPECT_EQ(a.success, 1);
  EXPECT_EQ(a.task, "fixture");
  EXPECT_EQ(a.points_per_frame, 4096);
  EXPECT_EQ(a.start_time_ns, kFixtureStartNs);
  ASSERT_EQ(r.num_frames(), 30);
  EXPECT_EQ(r.num_rows(Stream::kProprio), 30 * kFixtureFrameDtNs / kFixtureProprioDtNs);
  for (int64_t k : {0, 17, 29}) {
    const Frame f = r.frame(k);
    EXPECT_EQ(f.t_ns, kFixtureStartNs + kFixtureFrameDtNs / 2 + k * kFixtureFrameDtNs);
    for (int i = 0; i < 4096; ++i)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(f.xyz[i * 3 + c], point_value(k, i, c)) << "frame " << k << " point " << i;
    EXPECT_EQ(f.num_raw_points, 20000 + k);
    EXPECT_EQ(f.num_cropped_points, 5000 + k);
  }
  const auto p = r.read_proprio(0, r.num_rows(Stream::kProprio));
  for (size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(p[i].t_ns, kFixtureStartNs + static_cast<int64_t>(i) * kFixtureProprioDtNs);
    for (int j = 0; j < kNumJoints; ++j) {
      ASSERT_EQ(p[i].q[j], q_value(i, j));
      ASSERT_EQ(p[i].tau[j], 3.0 * q_value(i, j));
    }
  }
  const auto c = r.read_commands(0, r.num_rows(Stream::kCommand));
  const auto t = r.read_teleop(0, r.num_rows(Stream::kTeleop));
  ASSERT_EQ(c.size(), t.size());
  ASSERT_FALSE(c.empty());
  for (size_t i = 0; i < c.size(); ++i) {
    for (int k = 0; k < kNumActions; ++k) ASSERT_EQ(c[i].q_target[k], target_value(i, k));
    for (int k = 0; k < kPoseDim; ++k) ASSERT_EQ(t[i].right_wrist_target[k], pose_value(i, 2, k));
    ASSERT_EQ(t[i].ik_ok, i % 3 != 0);
    ASSERT_EQ(t[i].latency_ns[2], static_cast<int64_t>(i) * 10 + 3);
  }
}

TEST(EpisodeWriter, FrameAlignedRowsFollowTheContract) {
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  ProprioSample s;
  s.t_ns = 0;
  s.q.fill(0.0);
  w.append(s);
  s.t_ns = 10;
  s.q.fill(10.0);
  w.append(s);
  CommandSample c;
  c.t_ns = 5;
  c.q_target.fill(-1.0);
  c.loco = {0.1, 0.2, 0.3, 0.7};
  c.arm_weight = 0.25;  // sent mid-ramp
  w.append(c);
  append_frame(w, 3, cloud(8, 0.1f));   // before the command: action = measured q
  append_frame(w, 7, cloud(8, 0.2f));   // after it: the command
  append_frame(w, 20, cloud(8, 0.3f));  // after the last state: held
  const auto file = w.finalize();
  EpisodeReader r(file);
  const Frame f0 = r.frame(0), f1 = r.frame(1), f2 = r.frame(2);
  EXPECT_DOUBLE_EQ(f0.qpos[0], 3.0);
  EXPECT_DOUBLE_EQ(f0.action[0], 3.0);
  EXPECT_EQ(f0.loco.vx, 0.0);  // before the first command: no walking, no height commanded
  EXPECT_EQ(f0.loco.dyaw, 0.0);
  EXPECT_TRUE(std::isnan(f0.loco.height));
  EXPECT_DOUBLE_EQ(f1.qpos[42], 7.0);
  EXPECT_DOUBLE_EQ(f1.action[27], -1.0);
  EXPECT_EQ(f1.loco, (LocoCommand{0.1, 0.2, 0.3, 0.7}));
  EXPECT_DOUBLE_EQ(f2.qpos[20], 10.0);
  EXPECT_EQ(r.attributes().end_time_ns, 20);
  // The weight the action was sent at: the command's, NaN before any (nothing was sent).
  const auto weights = r.read_doubles(path::kActionWeight, 0, 3);
  EXPECT_TRUE(std::isnan(weights[0]));
  EXPECT_DOUBLE_EQ(weights[1], 0.25);
  EXPECT_DOUBLE_EQ(weights[2], 0.25);
  EXPECT_DOUBLE_EQ(r.read_commands(0, 1)[0].arm_weight, 0.25);
}

TEST(EpisodeWriter, InterpolatesQposAcrossReadBlockBoundaries) {
  // Frames whose bracketing joint-state rows lie in different read blocks (500 rows) of the
  // finalize pass: q is linear in the row number, so interpolation is exact.
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  ProprioSample s;
  for (int row = 0; row < 1600; ++row) {
    s.t_ns = row * 1000;
    for (int j = 0; j < kNumJoints; ++j) s.q[j] = j + 0.001 * row;
    w.append(s);
  }
  const int64_t frame_rows_x2[] = {1, 999, 1001, 1999,
                                   2999};  // rows 0.5, 499.5, 500.5, 999.5, 1499.5
  for (int64_t r2 : frame_rows_x2) append_frame(w, r2 * 500, cloud(8, 0.1f));
  EpisodeReader r(w.finalize());
  for (int k = 0; k < 5; ++k) {
    const Frame f = r.frame(k);
    for (int j = 0; j < kNumJoints; ++j)
      ASSERT_NEAR(f.qpos[j], j + 0.001 * (frame_rows_x2[k] / 2.0), 1e-9)
          << "frame " << k << " joint " << j;
  }
}

TEST(EpisodeWriter, QposIsNaNWhereTheJointStateFellSilent) {
  // Joint states every 2 ms, except a 1 s silence from 100 ms on; frames every 50 ms.
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  ProprioSample s;
  std::vector<int64_t> proprio_t;
  for (int64_t t = 0; t <= 1'500'000'000; t += 2'000'000) {
    if (t > 100'000'000 && t < 1'100'000'000) continue;
    s.t_ns = t;
    for (int j = 0; j < kNumJoints; ++j) s.q[j] = j + 1e-9 * static_cast<double>(t);
    w.append(s);
    proprio_t.push_back(t);
  }
  std::vector<int64_t> frame_t;
  for (int64_t t = 25'000'000; t < 1'600'000'000; t += 50'000'000) {
    append_frame(w, t, cloud(8, 0.1f));
    frame_t.push_back(t);
  }
  EpisodeReader r(w.finalize());
  ASSERT_EQ(r.num_frames(), static_cast<int64_t>(frame_t.size()));
  int silent = 0, held_after_end = 0;
  for (size_t k = 0; k < frame_t.size(); ++k) {
    const Frame f = r.frame(static_cast<int64_t>(k));
    const int64_t t = frame_t[k];
    const bool in_silence = t > 100'000'000 && t < 1'100'000'000;
    const bool beyond_end = t > 1'500'000'000 + kMaxQposGapNs;
    for (int j = 0; j < kNumJoints; ++j) {
      if (in_silence || beyond_end) {
        ASSERT_TRUE(std::isnan(f.qpos[j])) << "frame " << k << " at " << t << " ns joint " << j;
      } else {
        ASSERT_NEAR(f.qpos[j], j + 1e-9 * static_cast<double>(std::min<int64_t>(t, 1'500'000'000)),
                    1e-9)
            << "frame " << k << " joint " << j;
      }
    }
    // No command was sent: the action is the measured pose, and there is none in a silence.
    EXPECT_EQ(std::isnan(f.action[0]), in_silence || beyond_end) << "frame " << k;
    silent += in_silence;
    held_after_end += t > 1'500'000'000 && !beyond_end;
  }
  EXPECT_EQ(silent, 20);         // 125 .. 1075 ms
  EXPECT_EQ(held_after_end, 2);  // 1525 and 1575 ms: within 100 ms of the last joint state, held
}

namespace {
// Four seconds of joint states and LiDAR frames flushed every 100 ms, as a recorder does.
std::filesystem::path write_flushed_episode(const std::filesystem::path& dir, bool compact,
                                            LidarPrecision precision) {
  EpisodeWriterOptions o = small_options();
  o.points_per_frame = 256;
  o.compact_on_finalize = compact;
  o.lidar_precision = precision;
  o.task = "compaction";
  o.notes = "notes survive the copy";
  o.extra_attributes = {{"source", "test"}};
  EpisodeWriter w(dir, g1_joint_names(), o);
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.01);
  std::uniform_real_distribution<float> coord(-1.0f, 1.0f);
  for (int i = 0; i < 2000; ++i) {
    ProprioSample s;
    s.t_ns = i * 2'000'000LL;
    for (int j = 0; j < kNumJoints; ++j) {
      s.q[j] = 0.3 * std::sin(0.002 * i + j) + noise(rng);
      s.dq[j] = noise(rng);
      s.tau[j] = noise(rng);
    }
    s.imu_quat = {1, 0, 0, 0};
    w.append(s);
    if (i % 50 == 25) {
      std::vector<float> xyz(256 * 3);
      for (float& v : xyz) v = 0.7f * coord(rng);
      append_frame(w, s.t_ns, xyz);
    }
    if (i % 50 == 49) w.flush();
  }
  const auto file = w.finalize();
  EXPECT_EQ(w.compaction_error(), "");
  return file;
}
}  // namespace

TEST(EpisodeWriter, FinalizeLeavesNoUnusedSpace) {
  for (const LidarPrecision precision : {LidarPrecision::kFloat32, LidarPrecision::kMillimetre}) {
    TempDir plain_dir, compact_dir;
    const auto plain_file = write_flushed_episode(plain_dir.path(), false, precision);
    const auto compact_file = write_flushed_episode(compact_dir.path(), true, precision);
    EpisodeReader a(plain_file), b(compact_file);
    const EpisodeSummary plain = summarize_episode(a), compact = summarize_episode(b);
    // Rewritten tail chunks waste space in the SWMR-written file; the compacted copy holds the
    // same stored bytes plus a little metadata.
    EXPECT_EQ(compact.stored_bytes, plain.stored_bytes);
    EXPECT_GT(plain.file_bytes, plain.stored_bytes * 13 / 10)
        << "the test no longer provokes waste";
    EXPECT_LT(compact.file_bytes, compact.stored_bytes + 64 * 1024);
    // The copy is the same episode: every attribute, every row, every point.
    const EpisodeAttributes &pa = a.attributes(), &pb = b.attributes();
    EXPECT_EQ(pb.status, "complete");
    EXPECT_EQ(pb.task, pa.task);
    EXPECT_EQ(pb.notes, "notes survive the copy");
    EXPECT_EQ(pb.start_time_ns, pa.start_time_ns);
    EXPECT_EQ(pb.end_time_ns, pa.end_time_ns);
    EXPECT_EQ(pb.lidar_precision, pa.lidar_precision);
    EXPECT_EQ(b.joint_names(), a.joint_names());
    ASSERT_EQ(b.num_frames(), 40);
    for (int64_t k = 0; k < b.num_frames(); ++k) {
      const Frame fa = a.frame(k), fb = b.frame(k);
      ASSERT_EQ(fa.xyz, fb.xyz) << "frame " << k;
      ASSERT_EQ(fa.qpos, fb.qpos) << "frame " << k;
    }
    const auto qa = a.read_proprio(0, a.num_rows(Stream::kProprio));
    const auto qb = b.read_proprio(0, b.num_rows(Stream::kProprio));
    ASSERT_EQ(qb.size(), 2000u);
    for (size_t i = 0; i < qa.size(); ++i) ASSERT_EQ(qa[i].q, qb[i].q) << "row " << i;
    // Only the episode is left in the directory.
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(compact_dir.path()))
      names.push_back(e.path().filename().string());
    EXPECT_EQ(names, std::vector<std::string>{"episode_000000.h5"});
  }
}

TEST(EpisodeWriter, TakesTheNextFreeIndexAndNeverOverwrites) {
  TempDir dir;
  auto o = small_options();
  EpisodeWriter a(dir.path(), g1_joint_names(), o);
  EpisodeWriter b(dir.path(), g1_joint_names(), o);
  EXPECT_EQ(a.episode_index(), 0);
  EXPECT_EQ(b.episode_index(), 1);
  EXPECT_EQ(a.path().filename(), "episode_000000.h5.partial");
  append_frame(a, 1, cloud(8, 0.0f));
  EXPECT_EQ(a.finalize().filename(), "episode_000000.h5");
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "episode_000000.h5.partial"));
  o.episode_index = 0;
  EXPECT_THROW(EpisodeWriter(dir.path(), g1_joint_names(), o), EpisodeError);
  o.episode_index.reset();
  EpisodeWriter c(dir.path(), g1_joint_names(), o);
  EXPECT_EQ(c.episode_index(), 2);
}

TEST(EpisodeWriter, RejectsBadFramesWithContext) {
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  auto message = [&](int64_t t, const std::vector<float>& xyz) {
    try {
      append_frame(w, t, xyz);
    } catch (const EpisodeError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(message(1, cloud(7, 0.1f)).find("has 7 points, expected 8"), std::string::npos);
  auto nan = cloud(8, 0.1f);
  nan[5] = std::numeric_limits<float>::quiet_NaN();
  EXPECT_NE(message(1, nan).find("point 1 is not finite"), std::string::npos);
  EXPECT_NE(message(1, cloud(8, 1.0f)).find("beyond crop_radius_m"), std::string::npos);
  EXPECT_EQ(message(5, cloud(8, 0.1f)), "");
  const std::string late = message(5, cloud(8, 0.1f));
  EXPECT_NE(late.find("episode_000000.h5.partial: /observations/point_cloud frame 1"),
            std::string::npos)
      << late;
  EXPECT_NE(late.find("not after"), std::string::npos);
  EXPECT_EQ(w.num_frames(), 1);
  ProprioSample s;
  s.t_ns = 10;
  w.append(s);
  s.t_ns = 9;
  EXPECT_THROW(w.append(s), EpisodeError);
}

TEST(EpisodeWriter, AppendAfterFinalizeThrows) {
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  w.finalize();
  EXPECT_THROW(append_frame(w, 1, cloud(8, 0.0f)), EpisodeError);
  EXPECT_THROW(w.finalize(), EpisodeError);
}

TEST(EpisodeWriter, EmptyEpisodeIsValid) {
  TempDir dir;
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
  EpisodeReader r(w.finalize());
  EXPECT_EQ(r.num_frames(), 0);
  EXPECT_EQ(r.num_rows(Stream::kProprio), 0);
}

TEST(EpisodeWriter, MillimetrePrecisionIsSmallerAndWithinHalfAMillimetre) {
  // The realistic scene (2 cm range noise): float32 noise compresses poorly, millimetres do.
  TempDir dir;
  SyntheticEpisodeOptions so;
  so.duration_s = 2.0;
  auto write = [&](LidarPrecision precision) {
    EpisodeWriterOptions o;
    o.sync_to_disk = false;
    o.lidar_precision = precision;
    EpisodeWriter w(dir.path(), g1_joint_names(), o);
    write_synthetic_episode(w, so);
    return w.finalize();
  };
  EpisodeReader exact(write(LidarPrecision::kFloat32));
  EpisodeReader mm(write(LidarPrecision::kMillimetre));
  EXPECT_EQ(mm.attributes().lidar_precision, "mm");
  ASSERT_EQ(mm.num_frames(), exact.num_frames());
  double worst = 0;
  for (int64_t k = 0; k < exact.num_frames(); ++k) {
    const auto f0 = exact.frame(k), f1 = mm.frame(k);
    for (size_t i = 0; i < f0.xyz.size(); ++i)
      worst = std::max(worst, std::abs(double(f0.xyz[i]) - double(f1.xyz[i])));
  }
  EXPECT_LE(worst, 0.0005 + 1e-6);
  EXPECT_GT(worst, 0.0);
  auto cloud_bytes = [](const EpisodeReader& r) {
    for (const auto& s : r.storage())
      if (s.path == path::kPointCloud) return s.stored_bytes;
    return uint64_t{0};
  };
  EXPECT_LT(cloud_bytes(mm), cloud_bytes(exact) / 2);
}

TEST(EpisodeWriterOptions, ValidateNamesTheBadField) {
  EpisodeWriterOptions o;
  o.validate();
  o.flush_interval_ns = 2'000'000'000;
  try {
    o.validate();
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("flush_interval_ns"), std::string::npos);
  }
  o = {};
  o.zstd_level = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}

// The joint names are the writer's required argument: 43, none empty, each once.
TEST(EpisodeWriter, RefusesBadJointNamesBeforeMakingAFile) {
  TempDir dir;
  auto refused = [&](std::vector<std::string> names, const std::string& expected) {
    try {
      EpisodeWriter w(dir.path(), std::move(names), small_options());
      ADD_FAILURE() << "accepted names; expected: " << expected;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refused({}, "must hold the 43 joint names, has 0");
  auto names = g1_joint_names();
  names[5] = names[4];
  refused(names, "has " + names[4] + " twice");
  names = g1_joint_names();
  names[7].clear();
  refused(names, "joint_names[7] is empty");
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
  EpisodeWriter w(dir.path(), g1_joint_names(), small_options());
}

TEST(EpisodeReader, DirectChunkDecodingEqualsTheFilterPipeline) {
  TempDir dir;
  const auto file = write_fixture(dir.path(), 12);
  EpisodeReader r(file);
  ASSERT_TRUE(r.fast_point_chunks());
  std::vector<float> a(4096 * 3), b(4096 * 3);
  for (int64_t k = 0; k < r.num_frames(); ++k) {
    r.read_points(k, a);
    decode_point_chunk(r.read_point_chunk(k), b);
    ASSERT_EQ(a, b) << "frame " << k;
  }
  StoredPointChunk broken = r.read_point_chunk(3);
  broken.bytes.resize(broken.bytes.size() / 2);
  EXPECT_THROW(decode_point_chunk(broken, b), FormatError);
}
