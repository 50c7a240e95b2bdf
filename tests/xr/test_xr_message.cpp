#include <gtest/gtest.h>

#include <fstream>

#include "omnidp/clock.hpp"
#include "omnidp/xr/xr_message.hpp"
#include "omnidp/xr/xr_trace.hpp"
#include "test_support.hpp"

using namespace omnidp;
using namespace omnidp::xr;
using omnidp::test::TempDir;

namespace {
void expect_frames_equal(const xr::XrFrame& a, const xr::XrFrame& b) {
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(a.world_T_head.valid, b.world_T_head.valid);
  EXPECT_TRUE(a.world_T_head.isometry().isApprox(b.world_T_head.isometry(), 1e-5));
  for (int s = 0; s < 2; ++s) {
    const xr::XrController& x = s ? a.right : a.left;
    const xr::XrController& y = s ? b.right : b.left;
    EXPECT_EQ(x.head_T_controller.valid, y.head_T_controller.valid);
    if (x.head_T_controller.valid) {
      EXPECT_TRUE(x.head_T_controller.isometry().isApprox(y.head_T_controller.isometry(), 1e-5));
    }
    EXPECT_NEAR(x.trigger, y.trigger, 1e-4);
    EXPECT_NEAR(x.grip, y.grip, 1e-4);
    EXPECT_EQ(x.thumb, y.thumb);
    EXPECT_TRUE(x.stick.isApprox(y.stick, 1e-4) || (x.stick - y.stick).norm() < 1e-4);
    EXPECT_EQ(x.button_lower, y.button_lower);
    EXPECT_EQ(x.button_upper, y.button_upper);
    EXPECT_EQ(x.stick_click, y.stick_click);
  }
}
}  // namespace

TEST(XrMessage, ControllersAreRelativeToTheHead) {
  // Head 1.6 m up, turned 90° left (about +y); the right controller 0.5 m in front of the head.
  const char* msg =
      R"({"head": {"p": [0, 1.6, 0], "q": [0, 0.7071067811865476, 0, 0.7071067811865476]},
    "right": {"p": [-0.5, 1.6, 0], "q": [0, 0, 0, 1], "trigger": 0.25, "grip": 1.5, "stick": [0.1, -0.2],
              "lower": true}, "left": null})";
  const xr::XrFrame f = parse_xr_message(msg, 42);
  EXPECT_EQ(f.t_ns, 42);
  ASSERT_TRUE(f.right.head_T_controller.valid);
  EXPECT_TRUE(f.right.head_T_controller.position.isApprox(Eigen::Vector3d(0, 0, -0.5), 1e-9))
      << f.right.head_T_controller.position.transpose();
  EXPECT_FALSE(f.left.head_T_controller.valid);
  EXPECT_EQ(f.right.trigger, 0.25);
  EXPECT_EQ(f.right.grip, 1.0);  // clamped to 0..1
  EXPECT_TRUE(f.right.button_lower);
  EXPECT_EQ(f.right.stick, Eigen::Vector2d(0.1, -0.2));
}

TEST(XrMessage, FormatParseRoundTrip) {
  const XrTrace trace = synthetic_pick_and_place_trace(1'000'000'000);
  ASSERT_GT(trace.frames.size(), 600u);
  for (size_t k = 0; k < trace.frames.size(); k += 37) {
    const auto& f = trace.frames[k];
    expect_frames_equal(parse_xr_message(format_xr_message(f), 0), f);
  }
}

TEST(XrMessage, ErrorsNameTheField) {
  auto message_of = [](const char* text) {
    try {
      parse_xr_message(text, 0);
    } catch (const XrError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message_of("{\"head\": {\"p\": [0, 1], \"q\": [0, 0, 0, 1]}}").find("head.p"),
            std::string::npos);
  EXPECT_NE(message_of("{\"left\": {\"grip\": \"x\"}}").find("left.grip"), std::string::npos);
  EXPECT_NE(
      message_of("{\"right\": {\"p\": [0,0,0], \"q\": [0, 0, 0, 0]}}").find("unit quaternion"),
      std::string::npos);
  EXPECT_NE(message_of("[1, 2]").find("object"), std::string::npos);
  EXPECT_NE(message_of("{not json").find("not JSON"), std::string::npos);
  EXPECT_NE(message_of("{\"left\": {\"lower\": 1}}").find("left.lower"), std::string::npos);
  // Huge positions would overflow the head-relative transform into inf / NaN (found by
  // fuzz_xr_message's finite-pose check): refused, naming the field.
  EXPECT_NE(message_of("{\"head\": {\"p\": [1e308, 0, 0], \"q\": [0, 0, 0, 1]}}").find("head.p[0]"),
            std::string::npos);
  EXPECT_NE(
      message_of("{\"right\": {\"p\": [0, -101, 0], \"q\": [0, 0, 0, 1]}}").find("beyond 100 m"),
      std::string::npos);
  EXPECT_EQ(message_of("{\"right\": {\"p\": [0, -99, 4.9e-324], \"q\": [0, 0, 0, 1]}}"),
            "no error");  // denormal
}

TEST(XrTrace, WriteReadAndReplayInRealTime) {
  TempDir dir;
  const auto path = dir.path() / "session.xrtrace";
  const XrTrace trace = synthetic_pick_and_place_trace(5'000'000'000);
  {
    XrTraceWriter w(path);
    for (const auto& f : trace.frames) w.append(f);
    EXPECT_EQ(w.frames(), trace.frames.size());
  }
  const XrTrace back = read_xr_trace(path);
  ASSERT_EQ(back.frames.size(), trace.frames.size());
  for (size_t k = 0; k < back.frames.size(); k += 53)
    expect_frames_equal(back.frames[k], trace.frames[k]);

  XrTracePlayer player(back, 100);
  EXPECT_FALSE(player.latest(99).has_value());
  auto f = player.latest(100);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->t_ns, 100);
  f = player.latest(100 + 1'000'000'000);  // one second in: the frame of t = 1 s, re-stamped
  ASSERT_TRUE(f.has_value());
  EXPECT_LE(f->t_ns, 100 + 1'000'000'000);
  EXPECT_GT(f->t_ns, 100 + 1'000'000'000 - 14'000'000);
  EXPECT_FALSE(player.finished(100 + 1'000'000'000));
  EXPECT_TRUE(player.finished(100 + trace.duration_ns() + 1));

  // Two plays 0.5 s apart: the second starts over, re-stamped.
  const int64_t d = trace.duration_ns(), pause = 500'000'000;
  XrTracePlayer twice(back, 0, 2, pause);
  EXPECT_EQ(twice.latest(d)->t_ns, d);
  EXPECT_FALSE(twice.latest(d + pause / 2).has_value());
  EXPECT_FALSE(twice.finished(d + pause / 2));
  EXPECT_EQ(twice.latest(d + pause)->t_ns, d + pause);
  EXPECT_EQ(twice.play(), 1);
  EXPECT_FALSE(twice.finished(2 * d + pause));
  EXPECT_TRUE(twice.finished(2 * d + pause + 1));
}

// The player wakes a waiting session as its next frame falls due, not before, and gives up at
// the deadline when none does; a second play's first frame counts as the next one.
TEST(XrTrace, PlayerWaitsForItsNextFrame) {
  XrTrace trace;
  for (int64_t k = 0; k < 3; ++k) {
    XrFrame f;
    f.t_ns = 1'000 + k * 200'000'000;  // 200 ms apart
    trace.frames.push_back(f);
  }
  const int64_t start = omnidp::host_time_ns();
  XrTracePlayer player(trace, start, 2, 100'000'000);
  const auto first = player.latest(omnidp::host_time_ns());
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->t_ns, start);
  // Due in ~200 ms: a 1 ms deadline passes first.
  EXPECT_FALSE(player.wait_for_frame(first->t_ns, omnidp::monotonic_ns() + 1'000'000));
  int64_t after = first->t_ns;
  // The first play's second frame, then the second play's first two (the first play's last
  // frame, at the instant its pause begins, is never current: the pause delivers nothing).
  const int64_t second_play = start + 400'000'000 + 100'000'000;
  for (const int64_t due : {start + 200'000'000, second_play, second_play + 200'000'000}) {
    ASSERT_TRUE(player.wait_for_frame(after, omnidp::monotonic_ns() + 5'000'000'000));
    const int64_t woke = omnidp::host_time_ns();
    const auto f = player.latest(woke);
    ASSERT_TRUE(f.has_value());
    EXPECT_EQ(f->t_ns, due);
    EXPECT_GE(woke, due);
    after = f->t_ns;
  }
  EXPECT_EQ(player.play(), 1);
}

TEST(XrTrace, TheBundledTraceIsTheScriptedOne) {
  const XrTrace bundled = bundled_trace("pick-and-place");
  const XrTrace scripted = synthetic_pick_and_place_trace(0);
  ASSERT_EQ(bundled.frames.size(), scripted.frames.size());
  for (size_t k = 0; k < bundled.frames.size(); k += 7)
    expect_frames_equal(bundled.frames[k], scripted.frames[k]);
  int presses = 0;
  for (size_t k = 1; k < bundled.frames.size(); ++k)
    presses += bundled.frames[k].left.button_lower && !bundled.frames[k - 1].left.button_lower;
  EXPECT_EQ(presses, 2);  // start and save
  EXPECT_THROW(bundled_trace("nope"), XrError);
}

TEST(XrTrace, BadFilesNameFileAndLine) {
  TempDir dir;
  const auto path = dir.path() / "bad.xrtrace";
  auto error_of = [&](const std::string& text) {
    std::ofstream(path) << text;
    try {
      read_xr_trace(path);
    } catch (const XrError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error_of("").find("empty file"), std::string::npos);
  EXPECT_NE(error_of("{\"x\": 1}\n").find("bad.xrtrace:1: not an omnidp XR trace"),
            std::string::npos);
  EXPECT_NE(error_of("{\"omnidp_xr_trace\": 2}\n").find("version 2"), std::string::npos);
  EXPECT_NE(error_of("{\"omnidp_xr_trace\": 1}\n{\"t_ns\": 5}\n{\"t_ns\": 4}\n")
                .find("bad.xrtrace:3: t_ns goes backwards"),
            std::string::npos);
  EXPECT_NE(error_of("{\"omnidp_xr_trace\": 1}\n{\"head\": null}\n").find(":2: t_ns is missing"),
            std::string::npos);
  EXPECT_NE(error_of("{\"omnidp_xr_trace\": 1}\n\n{\"t_ns\": 1, \"left\": {\"stick\": [1]}}\n")
                .find(":3: left.stick"),
            std::string::npos);
  EXPECT_THROW(read_xr_trace("/nonexistent/x"), XrError);
}
