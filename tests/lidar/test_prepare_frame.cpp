#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "omnidp/lidar/prepare_frame.hpp"

using namespace omnidp::lidar;

namespace {

// n points, a fraction inside the radius, each point unique (its index is encoded in it).
std::vector<float> cloud(size_t n, double inside_fraction, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<float> xyz;
  for (size_t i = 0; i < n; ++i) {
    const double r = u(rng) < inside_fraction ? 0.05 + 1.2 * u(rng) : 1.35 + 5 * u(rng);
    const double az = 6.283185 * u(rng), el = -0.5 + u(rng);
    xyz.push_back(static_cast<float>(r * std::cos(el) * std::cos(az)));
    xyz.push_back(static_cast<float>(r * std::cos(el) * std::sin(az)));
    xyz.push_back(static_cast<float>(r * std::sin(el)) + 1e-7f * static_cast<float>(i % 7));
  }
  return xyz;
}

using Point = std::array<float, 3>;
std::map<Point, size_t> index_of(const std::vector<float>& xyz) {
  std::map<Point, size_t> m;
  for (size_t i = 0; i < xyz.size() / 3; ++i) m[{xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]}] = i;
  return m;
}

}  // namespace

TEST(PrepareFrame, ExactCountWithinRadiusAndASubsetInScanOrder) {
  const auto in = cloud(20000, 0.4, 1);
  const auto where = index_of(in);
  std::mt19937_64 rng(7);
  const PreparedFrame f = prepare_frame(in, {}, rng);
  ASSERT_EQ(f.xyz.size(), 4096u * 3);
  EXPECT_EQ(f.num_raw_points, 20000);
  EXPECT_GT(f.num_cropped_points, 4096);
  std::set<size_t> used;
  long prev = -1;
  for (size_t i = 0; i < 4096; ++i) {
    const Point p{f.xyz[3 * i], f.xyz[3 * i + 1], f.xyz[3 * i + 2]};
    const double r = std::sqrt(double(p[0]) * p[0] + double(p[1]) * p[1] + double(p[2]) * p[2]);
    ASSERT_LE(r, 1.3);
    auto it = where.find(p);
    ASSERT_NE(it, where.end()) << "output point " << i << " is not an input point";
    EXPECT_TRUE(used.insert(it->second).second) << "input point used twice";
    EXPECT_GT(static_cast<long>(it->second), prev) << "scan order lost";
    prev = static_cast<long>(it->second);
  }
}

TEST(PrepareFrame, KeptPlusDroppedEqualsInput) {
  auto in = cloud(5000, 0.5, 2);
  in[0] = std::numeric_limits<float>::quiet_NaN();
  in[4] = std::numeric_limits<float>::infinity();
  in[6] = in[7] = in[8] = 0.0f;  // no return
  std::mt19937_64 rng(1);
  const PreparedFrame f = prepare_frame(in, {}, rng);
  EXPECT_EQ(f.num_invalid_points, 3);
  size_t outside = 0;
  for (size_t i = 0; i < 5000; ++i) {
    const double r2 = double(in[3 * i]) * in[3 * i] + double(in[3 * i + 1]) * in[3 * i + 1] +
                      double(in[3 * i + 2]) * in[3 * i + 2];
    if (std::isfinite(r2) && r2 > 1.69) ++outside;
  }
  EXPECT_EQ(static_cast<size_t>(f.num_cropped_points + f.num_invalid_points) + outside, 5000u);
}

TEST(PrepareFrame, DeterministicForASeedAndDifferentAcrossSeeds) {
  const auto in = cloud(12000, 0.6, 3);
  std::mt19937_64 a(42), b(42), c(43);
  EXPECT_EQ(prepare_frame(in, {}, a).xyz, prepare_frame(in, {}, b).xyz);
  std::mt19937_64 d(42);
  EXPECT_NE(prepare_frame(in, {}, d).xyz, prepare_frame(in, {}, c).xyz);
}

TEST(PrepareFrame, FewerPointsAreAllKeptThenResampled) {
  const auto in = cloud(3000, 1.0, 4);
  std::mt19937_64 rng(5);
  const PreparedFrame f = prepare_frame(in, {}, rng);
  EXPECT_EQ(f.num_cropped_points, 3000);
  ASSERT_EQ(f.xyz.size(), 4096u * 3);
  const auto where = index_of(in);
  std::set<size_t> seen;
  for (size_t i = 0; i < 4096; ++i) {
    auto it = where.find({f.xyz[3 * i], f.xyz[3 * i + 1], f.xyz[3 * i + 2]});
    ASSERT_NE(it, where.end());
    seen.insert(it->second);
    if (i < 3000) {
      EXPECT_EQ(it->second, i);  // every real point once, in order, first
    }
  }
  EXPECT_EQ(seen.size(), 3000u);
}

TEST(PrepareFrame, NoPointsGiveTheOrigin) {
  const std::vector<float> far{5, 0, 0, 0, 7, 0};
  std::mt19937_64 rng(1);
  const PreparedFrame f = prepare_frame(far, {}, rng);
  EXPECT_EQ(f.num_cropped_points, 0);
  for (float v : f.xyz) ASSERT_EQ(v, 0.0f);
}

TEST(PrepareFrame, SelfFilterRemovesTheBodyBox) {
  PrepareOptions o;
  o.self_filter = true;
  o.points_per_frame = 4;
  const std::vector<float> in{0.0f,  0.0f, 0.5f,   // inside the default box (below the sensor)
                              0.5f,  0.5f, -0.5f,  // outside
                              -0.1f, 0.1f, 0.2f};  // inside
  std::mt19937_64 rng(1);
  const PreparedFrame f = prepare_frame(in, o, rng);
  EXPECT_EQ(f.num_self_points, 2);
  EXPECT_EQ(f.num_cropped_points, 1);
  EXPECT_EQ(f.xyz[0], 0.5f);
}

TEST(PrepareFrame, UniformOverTheInput) {
  // Each of the m kept points must be chosen with probability N/m: chi-square over many seeds.
  PrepareOptions o;
  o.points_per_frame = 64;
  const size_t m = 256;
  std::vector<float> in;
  for (size_t i = 0; i < m; ++i) in.insert(in.end(), {0.001f * (i + 1), 0.0f, 0.0f});
  std::vector<int> hits(m, 0);
  const int trials = 4000;
  std::mt19937_64 rng(11);
  PreparedFrame f;
  for (int t = 0; t < trials; ++t) {
    prepare_frame(in, o, rng, f);
    for (int i = 0; i < 64; ++i)
      hits[static_cast<size_t>(std::lround(f.xyz[3 * i] / 0.001f)) - 1]++;
  }
  // Each count is binomial(trials, p = 64/256): variance trials·p·(1 − p).
  const double p = 64.0 / m;
  const double expected = trials * p;
  const double variance = expected * (1 - p);
  double chi2 = 0;
  for (int h : hits) chi2 += (h - expected) * (h - expected) / variance;
  // About 255 degrees of freedom: mean 255; the 0.001 and 0.999 quantiles are near 190 and 334.
  EXPECT_LT(chi2, 334.0) << "selection frequencies are not uniform";
  EXPECT_GT(chi2, 190.0) << "suspiciously regular";
}

TEST(PrepareOptions, ValidateNamesTheField) {
  PrepareOptions o;
  o.crop_radius_m = -1;
  EXPECT_THROW(o.validate(), std::invalid_argument);
  o = {};
  o.points_per_frame = 0;
  EXPECT_THROW(o.validate(), std::invalid_argument);
}
