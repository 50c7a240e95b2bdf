// The format table (schema.hpp) against what the writer puts in a file: every dataset of a
// written episode is in the table with its dtype, shape, chunking and filter, and every dataset
// of the table is in the file.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <set>
#include <string>
#include <vector>

#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/errors.hpp"
#include "omnidp/dataset/schema.hpp"
#include "omnidp/dataset/sim_state.hpp"
#include "test_util.hpp"

using namespace omnidp::dataset;
using namespace omnidp::test;

namespace {

herr_t collect(hid_t, const char* name, const H5O_info_t* info, void* out) {
  if (info->type == H5O_TYPE_DATASET)
    static_cast<std::set<std::string>*>(out)->insert(std::string("/") + name);
  return 0;
}

bool dtype_is(hid_t type, schema::DType t) {
  const auto cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  const bool sgn = cls == H5T_INTEGER && H5Tget_sign(type) != H5T_SGN_NONE;
  switch (t) {
    case schema::DType::kInt8:
      return sgn && size == 1;
    case schema::DType::kUInt8:
      return cls == H5T_INTEGER && !sgn && size == 1;
    case schema::DType::kInt32:
      return sgn && size == 4;
    case schema::DType::kInt64:
      return sgn && size == 8;
    case schema::DType::kFloat32:
      return cls == H5T_FLOAT && size == 4;
    case schema::DType::kFloat64:
      return cls == H5T_FLOAT && size == 8;
    case schema::DType::kString:
      return cls == H5T_STRING;
  }
  return false;
}

}  // namespace

TEST(Schema, EveryDatasetOfAWrittenEpisodeIsInTheTableAsWritten) {
  TempDir dir;
  const auto file = write_fixture(dir.path(), 12);
  const int points = EpisodeReader(file).attributes().points_per_frame;
  // /raw/sim, as `omnidp generate` adds it once the episode is labelled: two objects.
  constexpr int kObjectsWritten = 2;
  SimState sim;
  sim.task = "pick-place";
  sim.object_names = {"box", "distractor_0"};
  sim.t_ns = {1, 2, 3};
  sim.object_pose.assign(3 * kObjectsWritten * 7, 0.5);
  sim.base_pose.assign(3 * 4, 0.1);
  sim.success = 1;
  write_sim_state(file, sim);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  std::set<std::string> in_file;
  ASSERT_GE(H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_NATIVE, collect, &in_file, H5O_INFO_BASIC), 0);

  std::set<std::string> in_table;
  for (const schema::Dataset& d : schema::datasets()) {
    SCOPED_TRACE(d.path);
    EXPECT_TRUE(in_table.insert(d.path).second) << "twice in the table";
    ASSERT_TRUE(in_file.count(d.path)) << "the writer did not write it";
    hid_t set = H5Dopen2(f, d.path, H5P_DEFAULT);
    hid_t type = H5Dget_type(set), space = H5Dget_space(set);
    EXPECT_TRUE(dtype_is(type, d.dtype)) << "dtype is not " << schema::dtype_name(d.dtype);
    std::vector<hsize_t> dims(H5Sget_simple_extent_ndims(space));
    H5Sget_simple_extent_dims(space, dims.data(), nullptr);
    const auto row = schema::row_shape(d, points, kObjectsWritten);
    const size_t lead = d.rows == schema::Rows::kFixed ? 0 : 1;
    ASSERT_EQ(dims.size(), row.size() + lead) << schema::shape_text(d);
    for (size_t i = 0; i < row.size(); ++i) EXPECT_EQ(dims[i + lead], row[i]);
    hid_t dcpl = H5Dget_create_plist(set);
    if (d.chunk_rows > 0) {
      ASSERT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED);
      std::vector<hsize_t> chunk(dims.size());
      H5Pget_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data());
      EXPECT_EQ(chunk[0], static_cast<hsize_t>(d.chunk_rows));
      // Filters: none, or deflate / Zstandard after shuffle (the point cloud: by precision).
      const int n = H5Pget_nfilters(dcpl);
      std::vector<H5Z_filter_t> ids;
      for (int i = 0; i < n; ++i) {
        unsigned flags = 0;
        size_t nv = 0;
        ids.push_back(H5Pget_filter2(dcpl, i, &flags, &nv, nullptr, 0, nullptr, nullptr));
      }
      switch (d.filter) {
        case schema::Filter::kNone:
          EXPECT_TRUE(ids.empty());
          break;
        case schema::Filter::kShuffleDeflate:
          EXPECT_EQ(ids, (std::vector<H5Z_filter_t>{H5Z_FILTER_SHUFFLE, H5Z_FILTER_DEFLATE}));
          break;
        case schema::Filter::kShuffleZstd:
        case schema::Filter::kPointCloud:  // the fixture is float32: shuffle + Zstandard
          EXPECT_EQ(ids, (std::vector<H5Z_filter_t>{H5Z_FILTER_SHUFFLE, 32015}));
          break;
      }
    }
    H5Pclose(dcpl);
    H5Sclose(space);
    H5Tclose(type);
    H5Dclose(set);
  }
  for (const std::string& p : in_file)
    EXPECT_TRUE(in_table.count(p)) << p << " is not in the table";
  H5Fclose(f);
}

TEST(Schema, LooksUpPathsAndNamesTheUnknownOne) {
  EXPECT_EQ(schema::shape_text(schema::dataset(path::kPointCloud)), "[M, P, 3]");
  EXPECT_EQ(schema::shape_text(schema::dataset(path::kCommandTarget)), "[K, 28]");
  EXPECT_EQ(schema::shape_text(schema::dataset(path::kJointNames)), "[43]");
  EXPECT_FALSE(schema::dataset(path::kTeleopLatency).required);
  try {
    schema::dataset("/raw/proprio/nope");
    FAIL() << "no error";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("/raw/proprio/nope"), std::string::npos);
  }
}

TEST(SimState, RoundTripsAndRefusesWhatDoesNotFit) {
  TempDir dir;
  const auto file = write_fixture(dir.path(), 5);
  EXPECT_FALSE(read_sim_state(file).has_value());
  SimState s;
  s.task = "pick-place";
  s.layout_seed = 7;
  s.verdict = "success: box over the zone";
  s.object_names = {"box"};
  s.t_ns = {10, 20};
  s.object_pose = {0.3, -0.1, 0.8, 1, 0, 0, 0, 0.31, -0.05, 0.81, 0, 0, 0, 1};
  s.success = 1;
  s.geometry = {{"zone_center", {0.28, 0.01}}, {"zone_half_size", {0.06}}};
  s.base_pose = {0, 0, 0.793, 0, 0.05, -0.02, 0.793, -0.4};
  SimState wrong = s;
  wrong.object_pose.pop_back();
  EXPECT_THROW(write_sim_state(file, wrong), EpisodeError);
  wrong = s;
  wrong.base_pose.pop_back();
  EXPECT_THROW(write_sim_state(file, wrong), EpisodeError) << "a base pose row short";
  EXPECT_FALSE(read_sim_state(file).has_value()) << "a refused write left something behind";
  write_sim_state(file, s);
  const auto back = read_sim_state(file);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->task, s.task);
  EXPECT_EQ(back->layout_seed, 7u);
  EXPECT_EQ(back->verdict, s.verdict);
  EXPECT_EQ(back->object_names, s.object_names);
  EXPECT_EQ(back->t_ns, s.t_ns);
  EXPECT_EQ(back->object_pose, s.object_pose);
  EXPECT_EQ(back->base_pose, s.base_pose);
  EXPECT_EQ(back->success, 1);
  EXPECT_EQ(back->geometry, s.geometry);
  EXPECT_EQ(EpisodeReader(file).attributes().success, 1) << "the root's label follows the verdict";
  EXPECT_THROW(write_sim_state(file, s), EpisodeError) << "written twice";
}
