// The viewer's API over real episode files: the list as omnidp info has it, one episode's series
// and events, findings with their times, frames as cloud messages, and bad input.
#include <gtest/gtest.h>

#include <fstream>

#include "omnidp/browse/dataset_browser.hpp"
#include "omnidp/dataset/episode_reader.hpp"
#include "omnidp/dataset/episode_writer.hpp"
#include "omnidp/dataset/h5.hpp"
#include "omnidp/dataset/zstd_filter.hpp"
#include "omnidp/robot/robot_model.hpp"
#include "omnidp/sim/synthetic_episode.hpp"
#include "omnidp/view/view_messages.hpp"
#include "test_support.hpp"

using namespace omnidp;
using json = nlohmann::json;

namespace {
std::filesystem::path write_episode(const std::filesystem::path& dir, double duration_s,
                                    uint64_t seed) {
  sim::SyntheticEpisodeOptions so;
  so.duration_s = duration_s;
  so.seed = seed;
  dataset::EpisodeWriterOptions o;
  o.sync_to_disk = false;
  dataset::EpisodeWriter w(dir, robot::RobotModel::g1().joint_names(), o);
  sim::write_synthetic_episode(w, so);
  return w.finalize();
}

xr::http::Request get(const std::string& target) {
  xr::http::Request r;
  r.method = "GET";
  r.target = target;
  r.path = target.substr(0, target.find('?'));
  return r;
}
}  // namespace

TEST(DatasetBrowser, ListsEpisodesAndServesSeriesFramesAndFindings) {
  test::TempDir dir;
  const auto first = write_episode(dir.path(), 2.0, 1);
  write_episode(dir.path(), 1.5, 2);
  { std::ofstream(dir.path() / "episode_000002.h5") << "not HDF5\n"; }
  browse::DatasetBrowser b(dir.path());

  const json list = b.episodes();
  ASSERT_EQ(list["episodes"].size(), 3u);
  EXPECT_EQ(list["episodes"][0]["file"], "episode_000000.h5");
  EXPECT_EQ(list["episodes"][0]["summary"]["num_frames"], 20);
  EXPECT_TRUE(list["episodes"][0]["errors"].is_null());  // not validated yet: never a made-up 0
  EXPECT_TRUE(list["episodes"][2]["summary"].is_null());
  EXPECT_FALSE(list["episodes"][2]["error"].get<std::string>().empty());

  const json e = b.episode("episode_000000.h5");
  EXPECT_TRUE(e["error"].is_null());
  EXPECT_EQ(e["attributes"]["points_per_frame"], 4096);
  const dataset::EpisodeReader r(first);
  ASSERT_EQ(e["frames"]["t_s"].size(), static_cast<size_t>(r.num_frames()));
  EXPECT_DOUBLE_EQ(e["frames"]["t_s"][3].get<double>(),
                   (r.frame_times()[3] - r.frame_times()[0]) * 1e-9);
  EXPECT_EQ(e["qpos"].size(), 20u);
  EXPECT_EQ(e["qpos"][0].size(), 43u);
  EXPECT_DOUBLE_EQ(e["qpos"][5][20].get<double>(), r.frame(5).qpos[20]);
  EXPECT_EQ(e["action"][0].size(), 28u);
  EXPECT_EQ(e["floor_T_lidar"][0].size(), 16u);
  EXPECT_GT(e["floor_T_lidar"][0][14].get<double>(), 1.0);  // the LiDAR over the floor
  EXPECT_EQ(e["wrists"][0].size(), 6u);
  EXPECT_TRUE(e["events"].empty());  // a clean recording
  EXPECT_GT(e["teleop"]["t_s"].size(), 0u);

  const auto frame = b.frame("episode_000000.h5", 7);
  const auto m = view::decode_cloud({reinterpret_cast<const uint8_t*>(frame.data()), frame.size()});
  EXPECT_EQ(m.t_ns, r.frame_times()[7]);
  const auto f7 = r.frame(7);
  ASSERT_EQ(m.xyz.size(), f7.xyz.size());
  for (size_t i = 0; i < m.xyz.size(); ++i) ASSERT_NEAR(m.xyz[i], f7.xyz[i], 0.00051);

  // Through the HTTP answer: codes for what is wrong.
  EXPECT_EQ(b.answer(get("/api/frame?name=episode_000000.h5&k=7"))->status, "200 OK");
  EXPECT_EQ(b.answer(get("/api/frame?name=episode_000000.h5&k=20"))->status, "404 Not Found");
  EXPECT_EQ(b.answer(get("/api/frame?name=episode_000000.h5&k=x"))->status, "400 Bad Request");
  EXPECT_EQ(b.answer(get("/api/episode?name=../../etc/passwd"))->status, "400 Bad Request");
  EXPECT_EQ(b.answer(get("/api/episode?name=nope.h5"))->status, "404 Not Found");
  EXPECT_FALSE(b.answer(get("/api/other")));
  const auto corrupt = json::parse(b.answer(get("/api/episode?name=episode_000002.h5"))->body);
  EXPECT_FALSE(corrupt["error"].get<std::string>().empty());
  EXPECT_GT(corrupt["size_bytes"].get<int>(), 0);
}

TEST(DatasetBrowser, AGapIsAnEventAndAFindingAtItsTime) {
  test::TempDir dir;
  const auto file = write_episode(dir.path(), 2.0, 1);
  browse::DatasetBrowser b(dir.path());
  // Frames 10.. half a second later, as a LiDAR dropout leaves them (the writer refuses such
  // times: the file is edited).
  {
    std::vector<int64_t> t;
    {
      const dataset::EpisodeReader r(file);
      t = r.frame_times();
    }
    for (size_t i = 10; i < t.size(); ++i) t[i] += 500'000'000;
    dataset::register_zstd_filter();  // the file's chunks are zstd: HDF5 rewrites them with it
    dataset::h5::Handle f(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT));
    dataset::h5::Handle d(H5Dopen2(f.get(), "/observations/t_ns", H5P_DEFAULT));
    ASSERT_GE(H5Dwrite(d.get(), H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data()), 0);
  }
  const json e = b.episode("episode_000000.h5");
  bool gap = false;
  for (const auto& ev : e["events"])
    if (ev["kind"] == "frame gap") {
      gap = true;
      EXPECT_NEAR(ev["t_s"].get<double>(), e["frames"]["t_s"][9].get<double>(), 1e-9);
      EXPECT_NEAR(ev["duration_s"].get<double>(), 0.6, 0.01);
    }
  EXPECT_TRUE(gap) << e["events"].dump();
  const json f = json::parse(b.answer(get("/api/findings?name=episode_000000.h5"))->body);
  bool found = false;
  for (const auto& x : f["findings"])
    if (x["rule"] == "frames.gap") {
      found = true;
      EXPECT_EQ(x["row"], 10);
      EXPECT_NEAR(x["t_s"].get<double>(), e["frames"]["t_s"][10].get<double>(), 1e-9);
    }
  EXPECT_TRUE(found) << f.dump();
  EXPECT_EQ(b.episodes()["episodes"][0]["warnings"].is_number(), true);  // validated now
}
