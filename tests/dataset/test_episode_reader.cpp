#include <gtest/gtest.h>
#include <hdf5.h>

#include <fstream>
#include <functional>

#include "fixture_values.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;
using namespace omnidp::test;

namespace {

// Writes a fixture episode, lets `edit` break it through the HDF5 API, returns the reader error.
std::string error_after(const std::function<void(hid_t)>& edit) {
  TempDir dir;
  const auto file = write_fixture(dir.path(), 10);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  edit(f);
  H5Fclose(f);
  try {
    EpisodeReader r(file);
  } catch (const FormatError& e) {
    return e.what();
  }
  return "no error";
}

void replace_dataset(hid_t f, const char* path, hid_t type, std::vector<hsize_t> dims) {
  H5Ldelete(f, path, H5P_DEFAULT);
  hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(f, path, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dclose(d);
  H5Sclose(space);
}

void set_int_attr(hid_t f, const char* name, int64_t v) {
  hid_t a = H5Aopen(f, name, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT64, &v);
  H5Aclose(a);
}

}  // namespace

TEST(EpisodeReader, NamesFilePathAndExpectedShape) {
  const auto e = error_after([](hid_t f) {
    replace_dataset(f, "/observations/point_cloud", H5T_NATIVE_FLOAT, {10, 4096, 4});
  });
  EXPECT_EQ(e,
            "episode_000000.h5: /observations/point_cloud has shape [10,4096,4], expected "
            "[M,4096,3]");
}

TEST(EpisodeReader, ReportsMissingDatasets) {
  const auto e = error_after([](hid_t f) { H5Ldelete(f, "/observations/qpos", H5P_DEFAULT); });
  EXPECT_EQ(e, "episode_000000.h5: /observations/qpos is missing");
}

TEST(EpisodeReader, ReportsWrongDtype) {
  const auto e = error_after([](hid_t f) {
    replace_dataset(f, "/action", H5T_NATIVE_FLOAT, {10, 28});
  });
  EXPECT_EQ(e, "episode_000000.h5: /action has dtype float32, expected float64");
}

TEST(EpisodeReader, ReportsRowCountsThatDisagree) {
  const auto e = error_after([](hid_t f) {
    replace_dataset(f, "/loco_command", H5T_NATIVE_DOUBLE, {9, 4});
  });
  EXPECT_NE(e.find("/loco_command has 9 rows but /observations/t_ns has 10 (both are M)"),
            std::string::npos)
      << e;
}

TEST(EpisodeReader, RefusesUnknownFormatVersions) {
  const auto e = error_after([](hid_t f) { set_int_attr(f, "format_version", 2); });
  EXPECT_NE(e.find("format_version 2 is not supported"), std::string::npos) << e;
}

TEST(EpisodeReader, RequiresStrictlyIncreasingFrameTimes) {
  const auto e = error_after([](hid_t f) {
    hid_t d = H5Dopen2(f, "/observations/t_ns", H5P_DEFAULT);
    std::vector<int64_t> t(10, 5);
    H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data());
    H5Dclose(d);
  });
  EXPECT_EQ(e, "episode_000000.h5: /observations/t_ns is not strictly increasing at frame 1");
}

TEST(EpisodeReader, RejectsFilesThatAreNotHdf5) {
  TempDir dir;
  const auto file = dir.path() / "episode_000000.h5";
  std::ofstream(file) << "not hdf5";
  try {
    EpisodeReader r(file);
    FAIL();
  } catch (const EpisodeError& e) {
    EXPECT_EQ(std::string(e.what()), "episode_000000.h5: not an HDF5 file");
  }
  EXPECT_THROW(EpisodeReader(dir.path() / "missing.h5"), EpisodeError);
}

TEST(EpisodeReader, RandomAccessAndTimeRanges) {
  TempDir dir;
  EpisodeReader r(write_fixture(dir.path(), 40));
  ASSERT_EQ(r.num_frames(), 40);
  // Frames at start + 50 ms + k * 100 ms: [start + 1 s, start + 2 s) holds frames 10..19.
  const auto [a, b] = r.frames_in(kFixtureStartNs + 1'000'000'000, kFixtureStartNs + 2'000'000'000);
  EXPECT_EQ(a, 10);
  EXPECT_EQ(b, 20);
  std::vector<float> xyz(4096 * 3);
  r.read_points(33, xyz);
  EXPECT_EQ(xyz[3 * 100 + 2], point_value(33, 100, 2));
  EXPECT_THROW(r.read_points(40, xyz), std::out_of_range);
  const auto [p0, p1] =
      r.rows_in(Stream::kProprio, kFixtureStartNs, kFixtureStartNs + 10 * kFixtureProprioDtNs);
  EXPECT_EQ(p0, 0);
  EXPECT_EQ(p1, 10);
  const auto rows = r.read_proprio(p0 + 5, 3);
  EXPECT_EQ(rows[2].q[4], q_value(7, 4));
  EXPECT_THROW(r.read_proprio(r.num_rows(Stream::kProprio) - 1, 2), std::out_of_range);
  EXPECT_EQ(r.shape("/observations/point_cloud"), (std::vector<uint64_t>{40, 4096, 3}));
  EXPECT_EQ(r.joint_names().size(), 43u);
  EXPECT_EQ(r.action_names().front(), "left_shoulder_pitch_joint");
}
