#include <dlfcn.h>
#include <gtest/gtest.h>
#include <hdf5.h>
#include <zstd.h>

#include <cstdio>
#include <random>
#include <vector>

#include "fixture_values.hpp"
#include "omnidp/dataset/zstd_filter.hpp"
#include "test_util.hpp"

using omnidp::dataset::kZstdFilterId;
using omnidp::dataset::register_zstd_filter;

namespace {

// A 1-D float dataset of `n` elements in chunks of `chunk`, shuffle + zstd at `level`.
hid_t make_dataset(hid_t file, const char* name, hsize_t n, hsize_t chunk, unsigned level) {
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  H5Pset_shuffle(dcpl);
  H5Pset_filter(dcpl, kZstdFilterId, H5Z_FLAG_MANDATORY, 1, &level);
  hid_t d = H5Dcreate2(file, name, H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  H5Sclose(space);
  return d;
}

class ZstdFilter : public ::testing::Test {
 protected:
  void SetUp() override {
    register_zstd_filter();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    file_ = H5Fcreate((dir_.path() / "z.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    ASSERT_GE(file_, 0);
  }
  void TearDown() override { H5Fclose(file_); }
  omnidp::test::TempDir dir_;
  hid_t file_ = -1;
};

}  // namespace

TEST_F(ZstdFilter, IsRegisteredUnderId32015) {
  EXPECT_GT(H5Zfilter_avail(kZstdFilterId), 0);
  unsigned flags = 0;
  ASSERT_GE(H5Zget_filter_info(kZstdFilterId, &flags), 0);
  EXPECT_TRUE(flags & H5Z_FILTER_CONFIG_ENCODE_ENABLED);
  EXPECT_TRUE(flags & H5Z_FILTER_CONFIG_DECODE_ENABLED);
}

TEST_F(ZstdFilter, RoundTripsAtSeveralLevelsAndChunkSizes) {
  std::mt19937 rng(7);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  const hsize_t n = 12289;  // not a multiple of any chunk size below
  std::vector<float> data(n);
  for (hsize_t i = 0; i < n; ++i) data[i] = 0.001f * static_cast<float>(i % 500) + noise(rng);
  int k = 0;
  for (unsigned level : {1u, 3u, 9u, 19u}) {
    for (hsize_t chunk : {1ull, 1000ull, 4096ull * 3}) {
      char name[16];
      std::snprintf(name, sizeof name, "d%d", k++);
      hid_t d = make_dataset(file_, name, n, chunk, level);
      ASSERT_GE(d, 0);
      ASSERT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
      H5Dclose(d);
      H5Fflush(file_, H5F_SCOPE_GLOBAL);
      d = H5Dopen2(file_, name, H5P_DEFAULT);
      std::vector<float> back(n, -1.0f);
      ASSERT_GE(H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
      EXPECT_EQ(back, data) << "level " << level << " chunk " << chunk;
      if (chunk > 1) {
        EXPECT_LT(H5Dget_storage_size(d), n * sizeof(float));
      }
      H5Dclose(d);
    }
  }
}

TEST_F(ZstdFilter, DecodesFramesWithoutAStatedContentSize) {
  const hsize_t n = 3000;
  std::vector<float> data(n);
  for (hsize_t i = 0; i < n; ++i) data[i] = static_cast<float>(i % 17);
  // Shuffle as HDF5 does (byte b of element i goes to b * n + i), then compress with no size.
  std::vector<unsigned char> shuffled(n * 4);
  const auto* bytes = reinterpret_cast<const unsigned char*>(data.data());
  for (hsize_t i = 0; i < n; ++i)
    for (int b = 0; b < 4; ++b) shuffled[b * n + i] = bytes[i * 4 + b];
  ZSTD_CCtx* c = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(c, ZSTD_c_contentSizeFlag, 0);
  std::vector<char> out(ZSTD_compressBound(n * 4));
  ZSTD_inBuffer in{shuffled.data(), n * 4, 0};
  ZSTD_outBuffer ob{out.data(), out.size(), 0};
  ASSERT_EQ(ZSTD_compressStream2(c, &ob, &in, ZSTD_e_end), 0u);  // no pledged size
  ZSTD_freeCCtx(c);
  ASSERT_EQ(ZSTD_getFrameContentSize(out.data(), ob.pos), ZSTD_CONTENTSIZE_UNKNOWN);
  hid_t d = make_dataset(file_, "nosize", n, n, 3);
  const hsize_t offset = 0;
  ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, &offset, ob.pos, out.data()), 0);
  std::vector<float> back(n);
  ASSERT_GE(H5Dread(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, back.data()), 0);
  EXPECT_EQ(back, data);
  H5Dclose(d);
}

TEST_F(ZstdFilter, CorruptChunksFailTheReadWithoutCrashing) {
  const hsize_t n = 4096;
  hid_t d = make_dataset(file_, "bad", n * 3, n, 3);
  std::vector<float> data(n * 3, 0.5f);
  ASSERT_GE(H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
  // Chunk 0: random bytes. Chunk 1: a valid frame cut short. Chunk 2: a header claiming 1 TB.
  std::vector<unsigned char> garbage(300);
  std::mt19937 rng(3);
  for (auto& b : garbage) b = static_cast<unsigned char>(rng());
  std::vector<char> good(ZSTD_compressBound(n * 4));
  const size_t good_n = ZSTD_compress(good.data(), good.size(), data.data(), n * 4, 3);
  unsigned char huge[32] = {0x28, 0xB5, 0x2F, 0xFD, 0xE0};  // magic; 8-byte size, single segment
  for (int i = 5; i < 13; ++i) huge[i] = 0xFF;
  hsize_t offset = 0;
  ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, &offset, garbage.size(), garbage.data()), 0);
  offset = n;
  ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, &offset, good_n / 2, good.data()), 0);
  offset = 2 * n;
  ASSERT_GE(H5Dwrite_chunk(d, H5P_DEFAULT, 0, &offset, sizeof huge, huge), 0);
  H5Dclose(d);
  H5Fflush(file_, H5F_SCOPE_GLOBAL);
  d = H5Dopen2(file_, "bad", H5P_DEFAULT);
  for (hsize_t chunk = 0; chunk < 3; ++chunk) {
    hid_t fs = H5Dget_space(d);
    const hsize_t start = chunk * n, count = n;
    H5Sselect_hyperslab(fs, H5S_SELECT_SET, &start, nullptr, &count, nullptr);
    hid_t ms = H5Screate_simple(1, &count, nullptr);
    std::vector<float> back(n);
    EXPECT_LT(H5Dread(d, H5T_NATIVE_FLOAT, ms, fs, H5P_DEFAULT, back.data()), 0) << chunk;
    H5Sclose(ms);
    H5Sclose(fs);
  }
  H5Dclose(d);
}

TEST(ZstdPlugin, ExportsTheHdf5PluginEntryPoints) {
  void* lib = dlopen(OMNIDP_PLUGIN_DIR "/libh5zstd.so", RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using TypeFn = int (*)();
  using InfoFn = const void* (*)();
  auto type = reinterpret_cast<TypeFn>(dlsym(lib, "H5PLget_plugin_type"));
  auto info = reinterpret_cast<InfoFn>(dlsym(lib, "H5PLget_plugin_info"));
  ASSERT_NE(type, nullptr);
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(type(), H5PL_TYPE_FILTER);
  const auto* cls = static_cast<const H5Z_class2_t*>(info());
  EXPECT_EQ(cls->id, kZstdFilterId);
  EXPECT_NE(cls->filter, nullptr);
  dlclose(lib);
}

TEST(ZstdInterop, EpisodeChunksArePlainZstdFramesWithTheirSizeStated) {
  // hdf5plugin's decoder sizes its buffer from the frame header and decodes one frame: our
  // chunks must be exactly that, whatever block layout the encoder chose.
  omnidp::test::TempDir dir;
  const auto file = omnidp::test::write_fixture(dir.path(), 3);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  hid_t d = H5Dopen2(f, "/observations/point_cloud", H5P_DEFAULT);
  const hsize_t offset[3] = {2, 0, 0};
  hsize_t size = 0;
  ASSERT_GE(H5Dget_chunk_storage_size(d, offset, &size), 0);
  std::vector<unsigned char> chunk(size);
  uint32_t mask = 0;
  ASSERT_GE(H5Dread_chunk(d, H5P_DEFAULT, offset, &mask, chunk.data()), 0);
  EXPECT_EQ(mask, 0u);
  const size_t n = 4096 * 3;
  ASSERT_EQ(ZSTD_getFrameContentSize(chunk.data(), chunk.size()), n * 4);
  EXPECT_EQ(ZSTD_findFrameCompressedSize(chunk.data(), chunk.size()), chunk.size());
  std::vector<unsigned char> shuffled(n * 4);
  ASSERT_EQ(ZSTD_decompress(shuffled.data(), shuffled.size(), chunk.data(), chunk.size()), n * 4);
  std::vector<float> back(n);
  auto* out = reinterpret_cast<unsigned char*>(back.data());
  for (size_t i = 0; i < n; ++i)
    for (int b = 0; b < 4; ++b) out[i * 4 + b] = shuffled[b * n + i];
  for (size_t i = 0; i < 4096; ++i)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(back[i * 3 + c], omnidp::test::point_value(2, i, c));
  unsigned flags = 0;
  size_t nvalues = 4;
  unsigned values[4] = {};
  hid_t dcpl = H5Dget_create_plist(d);
  ASSERT_GE(
      H5Pget_filter_by_id2(dcpl, kZstdFilterId, &flags, &nvalues, values, 0, nullptr, nullptr), 0);
  EXPECT_EQ(values[0], 3u);  // cd_values[0] = level
  H5Pclose(dcpl);
  H5Dclose(d);
  H5Fclose(f);
}
