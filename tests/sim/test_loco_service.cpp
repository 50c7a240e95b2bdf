// The simulator's locomotion service (sim/loco_service.hpp): answers as the G1's, directly.
#include <gtest/gtest.h>

#include "omnidp/robot/loco_api.hpp"
#include "omnidp/sim/loco_service.hpp"

using namespace omnidp;
namespace loco = robot::loco;

namespace {
robot::ApiResponse ask(sim::LocoService& s, int64_t api, const std::string& parameter,
                       int64_t now = 0) {
  static int64_t id = 0;
  robot::ApiRequest r;
  r.id = ++id;
  r.api_id = api;
  r.parameter = parameter;
  const auto a = s.handle(r, now);
  EXPECT_TRUE(a);
  EXPECT_EQ(a->id, r.id);
  EXPECT_EQ(a->api_id, api);
  return *a;
}
}  // namespace

TEST(LocoService, WalksForTheDurationOnlyInAWalkingMode) {
  sim::LocoService s;
  EXPECT_EQ(loco::parse_data_number(ask(s, loco::kGetFsmId, "").data), 500.0);
  const int64_t t0 = 1'000'000'000;
  EXPECT_EQ(ask(s, loco::kSetVelocity, R"({"velocity":[0.4,0.1,0.2],"duration":0.3})", t0).code, 0);
  EXPECT_EQ(s.velocity(t0 + 100'000'000), (std::array<double, 3>{0.4, 0.1, 0.2}));
  EXPECT_EQ(s.velocity(t0 + 300'000'000),
            (std::array<double, 3>{0, 0, 0}));  // its duration is over
  EXPECT_EQ(ask(s, loco::kSetVelocity, R"({"velocity":[0.4,0.1],"duration":0.3})").code,
            loco::kErrServerParameter);
  // Damp: walking refused, the velocity in force dropped.
  EXPECT_EQ(ask(s, loco::kSetVelocity, R"({"velocity":[0.4,0,0],"duration":10})", t0).code, 0);
  EXPECT_EQ(ask(s, loco::kSetFsmId, loco::data_parameter(1)).code, 0);
  EXPECT_EQ(s.velocity(t0 + 1), (std::array<double, 3>{0, 0, 0}));
  EXPECT_EQ(ask(s, loco::kSetVelocity, R"({"velocity":[0.4,0,0],"duration":1})", t0).code,
            loco::kErrLocoStateNotAvailable);
  EXPECT_EQ(ask(s, loco::kSetFsmId, loco::data_parameter(1234)).code, loco::kErrInvalidFsmId);
  EXPECT_EQ(s.fsm_id(), 1);
  EXPECT_EQ(ask(s, loco::kSetFsmId, loco::data_parameter(500)).code, 0);
  EXPECT_EQ(s.stats().refused, 3u);
}

TEST(LocoService, StandHeightIsClampedAndOtherCallsAreNamed) {
  sim::LocoService s;
  EXPECT_EQ(loco::parse_data_number(ask(s, loco::kGetStandHeight, "").data), 0.793);
  EXPECT_EQ(ask(s, loco::kSetStandHeight, loco::data_parameter(0.7)).code, 0);
  EXPECT_EQ(s.stand_height_m(), 0.7);
  // The SDK's HighStand and LowStand: UINT32_MAX and 0.
  ask(s, loco::kSetStandHeight, loco::data_parameter(4294967295.0));
  EXPECT_EQ(s.stand_height_m(), 0.793);
  ask(s, loco::kSetStandHeight, loco::data_parameter(0.0));
  EXPECT_EQ(s.stand_height_m(), 0.55);
  EXPECT_EQ(ask(s, loco::kGetSwingHeight, "").code, loco::kErrServerNotImplemented);  // never set
  ask(s, loco::kSetSwingHeight, loco::data_parameter(0.1));
  EXPECT_EQ(loco::parse_data_number(ask(s, loco::kGetSwingHeight, "").data), 0.1);
  EXPECT_EQ(ask(s, loco::kGetFsmMode, "").code, loco::kErrServerNotImplemented);
  EXPECT_EQ(ask(s, loco::kSetArmTask, loco::data_parameter(1)).code,
            loco::kErrServerNotImplemented);
  robot::ApiRequest quiet;
  quiet.api_id = loco::kGetFsmId;
  quiet.noreply = true;
  EXPECT_FALSE(s.handle(quiet, 0));
}
