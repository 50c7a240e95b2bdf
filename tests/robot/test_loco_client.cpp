// The loco service client (robot/loco_client.hpp) and its pure parts (robot/loco_api.hpp),
// against a DDS service played by a second participant on loopback.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "omnidp/clock.hpp"
#include "omnidp/robot/loco_api.hpp"
#include "omnidp/robot/loco_client.hpp"
#include "omnidp/robot/robot_link.hpp"
#include "robot_test_util.hpp"

using namespace omnidp::robot;
using omnidp::test::dds_domain;
using omnidp::test::loopback_options;
using omnidp::test::wait_for;

TEST(LocoApi, ParametersAsTheSdkWritesThem) {
  // The SDK's JsonizeVelocityCommand: {"velocity":[vx,vy,omega],"duration":d}.
  const std::string p = loco::velocity_parameter({{0.4, -0.1, 0.2}, 0.3});
  const auto back = loco::parse_velocity_parameter(p);
  ASSERT_TRUE(back) << p;
  EXPECT_EQ(back->velocity[0], 0.4);
  EXPECT_EQ(back->velocity[1], -0.1);
  EXPECT_EQ(back->velocity[2], 0.2);
  EXPECT_EQ(back->duration_s, 0.3);
  // Integers are numbers too (a hand-written request).
  EXPECT_TRUE(loco::parse_velocity_parameter(R"({"velocity":[1,0,0],"duration":1})"));
  std::string why;
  EXPECT_FALSE(loco::parse_velocity_parameter(R"({"velocity":[1,0],"duration":1})", &why));
  EXPECT_NE(why.find("velocity"), std::string::npos) << why;
  EXPECT_FALSE(loco::parse_velocity_parameter(R"({"velocity":[1,0,0]})", &why));
  EXPECT_NE(why.find("duration"), std::string::npos) << why;
  EXPECT_FALSE(loco::parse_velocity_parameter(R"({"velocity":[1,0,0],"duration":-1})"));
  EXPECT_FALSE(loco::parse_velocity_parameter("not json"));
  EXPECT_EQ(loco::parse_data_number(loco::data_parameter(500)), 500.0);
  EXPECT_EQ(loco::parse_data_number(loco::data_parameter(0.7)), 0.7);
  EXPECT_FALSE(loco::parse_data_number(R"({"data":"x"})"));
  EXPECT_FALSE(loco::parse_data_number(""));
  EXPECT_EQ(loco::request_topic(), topic::kSportRequest);
  EXPECT_EQ(loco::response_topic(), topic::kSportResponse);
}

TEST(LocoApi, FailuresAreOneClearLine) {
  const std::string s =
      loco::describe_failure(loco::kSetVelocity, loco::kErrLocoStateNotAvailable, 1);
  EXPECT_NE(s.find("SetVelocity (7105)"), std::string::npos) << s;
  EXPECT_NE(s.find("7301"), std::string::npos) << s;
  EXPECT_NE(s.find("not in a walking mode (FSM id 1, damp)"), std::string::npos) << s;
  EXPECT_NE(s.find("use the remote"), std::string::npos) << s;
  EXPECT_EQ(s.find('\n'), std::string::npos);
  // In a walking mode no FSM hint; a time-out names the topic.
  EXPECT_EQ(loco::describe_failure(loco::kSetVelocity, loco::kErrServerParameter, 500)
                .find("walking mode"),
            std::string::npos);
  EXPECT_NE(loco::describe_failure(loco::kGetFsmId, loco::kErrClientTimeout)
                .find("rt/api/sport/response"),
            std::string::npos);
  EXPECT_EQ(loco::code_text(loco::kErrInvalidFsmId), "Invalid fsm id.");
  EXPECT_TRUE(loco::is_walking_fsm(500));
  EXPECT_FALSE(loco::is_walking_fsm(1));
}

namespace {
// A loco service on its own participant: answers GetFsmId with `fsm`, refuses SetVelocity
// outside walking modes with 7301, and first sends an answer for an id nobody asked.
struct FakeService {
  DdsWire wire;
  std::atomic<int> fsm{500};
  std::atomic<bool> answer{true};
  std::mutex mutex;
  std::vector<ApiRequest> requests;
  explicit FakeService(int domain) : wire(loopback_options(domain)) {
    wire.advertise_api_response(topic::kSportResponse);
    wire.on_api_request(topic::kSportRequest, [this](const ApiRequest& r, int64_t) {
      {
        std::lock_guard lock(mutex);
        requests.push_back(r);
      }
      if (!answer) return;
      ApiResponse decoy{r.id + 1, r.api_id, 0, "{\"data\":-1}", {}};
      wire.publish(topic::kSportResponse, decoy);
      ApiResponse a{r.id, r.api_id, 0, "", {}};
      if (r.api_id == loco::kGetFsmId) a.data = loco::data_parameter(fsm.load());
      if (r.api_id == loco::kSetVelocity && !loco::is_walking_fsm(fsm))
        a.code = loco::kErrLocoStateNotAvailable;
      wire.publish(topic::kSportResponse, a);
    });
  }
  size_t count(int64_t api) {
    std::lock_guard lock(mutex);
    size_t n = 0;
    for (const auto& r : requests) n += r.api_id == api;
    return n;
  }
};

}  // namespace

TEST(LocoClient, MatchesAnswersByIdAndSaysWhyWalkingIsRefused) {
  const int domain = dds_domain();
  FakeService service(domain);
  DdsWire wire(loopback_options(domain));
  LocoClient client(wire);
  ASSERT_EQ(client.wait_for_service(5'000'000'000).code, loco::kOk);
  EXPECT_EQ(client.fsm_id(), 500);  // the decoy (another id, data -1) is not taken
  EXPECT_GT(client.stats().other_answers, 0u);
  client.set_velocity(0.3, 0, 0, 0.3);
  service.fsm = 1;  // damp
  try {
    client.set_velocity(0.3, 0, 0, 0.3);
    FAIL() << "a refused SetVelocity must throw";
  } catch (const LocoError& e) {
    EXPECT_EQ(e.code, loco::kErrLocoStateNotAvailable);
    EXPECT_NE(std::string(e.what()).find("not in a walking mode (FSM id 1"), std::string::npos)
        << e.what();
  }
  // Non-blocking sends: the replies come from poll(), oldest first.
  const int64_t a = client.send(loco::kSetVelocity, loco::velocity_parameter({{0.1, 0, 0}, 0.3}));
  const int64_t b = client.send(loco::kGetFsmId, "");
  std::vector<LocoReply> got;
  ASSERT_TRUE(wait_for([&] {
    for (auto& r : client.poll(omnidp::host_time_ns())) got.push_back(r);
    return got.size() >= 2;
  }));
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].id, a);
  EXPECT_EQ(got[0].code, loco::kErrLocoStateNotAvailable);
  EXPECT_EQ(got[1].id, b);
  EXPECT_EQ(loco::parse_data_number(got[1].data), 1.0);
}

TEST(LocoClient, AnUnansweredRequestTimesOutWithOneLine) {
  const int domain = dds_domain();
  FakeService service(domain);
  service.answer = false;
  DdsWire wire(loopback_options(domain));
  LocoClientOptions o;
  o.timeout_ns = 200'000'000;
  LocoClient client(wire, o);
  // There (discovery on both sides), but silent: wait_for_service gives up.
  ASSERT_TRUE(wait_for([&] {
    return wire.stats(topic::kSportRequest).matched_readers > 0 &&
           wire.stats(topic::kSportResponse).matched_writers > 0;
  }));
  EXPECT_EQ(client.wait_for_service(300'000'000).code, loco::kErrClientTimeout);
  const LocoReply r = client.call(loco::kGetFsmId, "");
  EXPECT_EQ(r.code, loco::kErrClientTimeout);
  try {
    client.set_stand_height(0.7);
    FAIL() << "an unanswered call must throw";
  } catch (const LocoError& e) {
    EXPECT_EQ(e.code, loco::kErrClientTimeout);
    EXPECT_NE(std::string(e.what()).find("no answer on rt/api/sport/response"), std::string::npos)
        << e.what();
  }
  // A sent request nobody answers comes back from poll() once its time is up.
  const int64_t id = client.send(loco::kSetVelocity, loco::velocity_parameter({{0, 0, 0}, 0.3}));
  std::vector<LocoReply> got;
  ASSERT_TRUE(wait_for([&] {
    for (auto& x : client.poll(omnidp::host_time_ns()))
      if (x.id == id) got.push_back(x);
    return !got.empty();
  }));
  EXPECT_EQ(got[0].code, loco::kErrClientTimeout);
  EXPECT_GE(client.stats().timed_out, 2u);
}

namespace {
RobotLinkOptions unitree_loco_options(int domain) {
  RobotLinkOptions o;
  o.dds = loopback_options(domain);
  o.loco_output = LocoOutput::kUnitree;
  return o;
}
}  // namespace

// RobotLink's loco output: a keep-alive stream of short SetVelocity requests while moving,
// zero at once on release, the height only when it changes, refusals as one line.
TEST(RobotLink, StreamsVelocityToTheLocoServiceAndStopsAtOnce) {
  const int domain = dds_domain();
  FakeService service(domain);
  const RobotLinkOptions o = unitree_loco_options(domain);
  RobotLink link(o);
  EXPECT_EQ(link.check_loco_service(), std::nullopt);  // waits for discovery, then asks
  // 1 s at 100 Hz of 0.3 m/s: far fewer requests than steps, but at least the keep-alive.
  for (int i = 0; i < 100; ++i) {
    ASSERT_TRUE(link.send(LocoCommand{0.3, 0, 0, 0.74}));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_TRUE(wait_for([&] { return service.count(loco::kSetVelocity) >= 9; }));
  const size_t moving = service.count(loco::kSetVelocity);
  std::printf("100 control steps over 1 s at 0.3 m/s: %zu SetVelocity requests\n", moving);
  EXPECT_LE(moving, 15u);
  EXPECT_EQ(service.count(loco::kSetStandHeight), 0u);  // the first height is the robot's own
  // Release: zero goes out with the very next call.
  ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.74}));
  ASSERT_TRUE(wait_for([&] { return service.count(loco::kSetVelocity) == moving + 1; }));
  {
    std::lock_guard lock(service.mutex);
    const auto p = loco::parse_velocity_parameter(service.requests.back().parameter);
    ASSERT_TRUE(p);
    EXPECT_EQ(p->velocity, (std::array<double, 3>{0, 0, 0}));
    EXPECT_EQ(p->duration_s, o.loco_velocity_duration_s);
  }
  // A new height goes out once.
  ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.70}));
  ASSERT_TRUE(wait_for([&] { return service.count(loco::kSetStandHeight) == 1; }));
  // Refused: one line with the FSM id.
  service.fsm = 1;
  std::vector<std::string> problems;
  ASSERT_TRUE(wait_for([&] {
    link.send(LocoCommand{0.2, 0, 0, 0.70});
    for (auto& p : link.take_loco_problems()) problems.push_back(p);
    return !problems.empty();
  }));
  EXPECT_NE(problems[0].find("not in a walking mode (FSM id 1, damp)"), std::string::npos)
      << problems[0];
  EXPECT_NE(link.check_loco_service(), std::nullopt);
  EXPECT_FALSE(link.send(LocoCommand{NAN, 0, 0, 0.7}));
}

// A stream that begins without a height (a replay's, a policy's): its first height is a
// command and goes out at once; a stream that begins with one takes it for the robot's own
// (the test above).
TEST(RobotLink, SendsTheFirstHeightAfterCommandsWithoutOne) {
  const int domain = dds_domain();
  FakeService service(domain);
  RobotLink link(unitree_loco_options(domain));
  EXPECT_EQ(link.check_loco_service(), std::nullopt);
  ASSERT_TRUE(link.send(LocoCommand{}));  // standing, no height
  ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.72}));
  ASSERT_TRUE(wait_for([&] { return service.count(loco::kSetStandHeight) == 1; }));
  {
    std::lock_guard lock(service.mutex);
    for (const auto& r : service.requests) {
      if (r.api_id == loco::kSetStandHeight) {
        EXPECT_EQ(loco::parse_data_number(r.parameter), 0.72);
      }
    }
  }
  // The same height again, or none, is no new request: checked once a later velocity request
  // (the same writer, so in order) has arrived.
  const size_t velocities = service.count(loco::kSetVelocity);
  ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.72}));
  ASSERT_TRUE(link.send(LocoCommand{}));
  ASSERT_TRUE(wait_for([&] {  // a changed velocity goes out 20 ms after the last
    link.send(LocoCommand{0.1, 0, 0, 0.72});
    return service.count(loco::kSetVelocity) > velocities;
  }));
  EXPECT_EQ(service.count(loco::kSetStandHeight), 1u);
}

// A height is sent once (the velocity is kept alive): a SetStandHeight that gets no answer (a
// request lost, or sent before the service discovered the link) goes out again after the
// client's time-out, and an answered one does not.
TEST(RobotLink, SendsAHeightAgainWhenItsRequestGetsNoAnswer) {
  const int domain = dds_domain();
  FakeService service(domain);
  RobotLinkOptions o = unitree_loco_options(domain);
  o.loco_timeout_s = 0.3;
  RobotLink link(o);
  EXPECT_EQ(link.check_loco_service(), std::nullopt);
  service.answer = false;
  ASSERT_TRUE(link.send(LocoCommand{}));  // standing, no height: the next one is a command
  ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.72}));
  ASSERT_TRUE(wait_for([&] { return service.count(loco::kSetStandHeight) == 1; }));
  service.answer = true;
  // The same height on every command: sent again once the first request has timed out.
  ASSERT_TRUE(wait_for([&] {
    link.send(LocoCommand{0, 0, 0, 0.72});
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // a 100 Hz control loop
    return service.count(loco::kSetStandHeight) == 2;
  }));
  {
    std::lock_guard lock(service.mutex);
    EXPECT_EQ(loco::parse_data_number(service.requests.back().parameter), 0.72);
  }
  // The lost one is said (with the velocity requests of that time, unanswered too).
  const std::vector<std::string> problems = link.take_loco_problems();
  EXPECT_TRUE(std::any_of(problems.begin(), problems.end(), [](const std::string& p) {
    return p.find("SetStandHeight (7104): no answer") != std::string::npos;
  })) << ::testing::PrintToString(problems);
  // Answered: past two more time-outs, still two requests (checked once a later velocity
  // request, on the same writer, has arrived).
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(700);
  while (std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE(link.send(LocoCommand{0, 0, 0, 0.72}));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const size_t velocities = service.count(loco::kSetVelocity);
  ASSERT_TRUE(wait_for([&] {
    link.send(LocoCommand{0.1, 0, 0, 0.72});
    return service.count(loco::kSetVelocity) > velocities;
  }));
  EXPECT_EQ(service.count(loco::kSetStandHeight), 2u);
}
