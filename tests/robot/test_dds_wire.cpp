// DdsWire's locking against Fast DDS's: two participants of one process on loopback, where
// Fast DDS delivers a sample to the other participant's reader on the writing thread.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>

#include "omnidp/robot/dds_wire.hpp"
#include "robot_test_util.hpp"

using namespace omnidp::robot;
using omnidp::test::dds_domain;
using omnidp::test::loopback_options;
using omnidp::test::wait_for;

// A service that answers in its reader's callback (as the simulator's loco service does) while
// its own thread publishes topics for the first time (each first publish creates a writer, which
// Fast DDS matches with the process's readers under their locks). With the wire's lock held
// across that creation, the two threads waited for each other for ever (seen in omnidp eval).
TEST(DdsWire, AnswersInACallbackWhileItsOwnThreadCreatesWriters) {
  const int domain = dds_domain();
  const std::string request = "rt/api/test/request", response = "rt/api/test/response";
  DdsWire service(loopback_options(domain));
  DdsWire client(loopback_options(domain));
  std::atomic<int> answered{0}, received{0};
  service.advertise_api_response(response);
  service.on_api_request(request, [&](const ApiRequest& r, int64_t) {
    ApiResponse a;
    a.id = r.id;
    a.api_id = r.api_id;
    service.publish(response, a);
    ++answered;
  });
  client.advertise_api_request(request);
  client.on_api_response(response, [&](const ApiResponse&, int64_t) { ++received; });
  // Both ends of both topics: a reader that has matched the writer is not enough, the writer
  // sends to the readers it has matched itself (under TSan the two sides matched seconds apart,
  // and every request went nowhere).
  ASSERT_TRUE(wait_for([&] {
    return service.stats(request).matched_writers >= 1 &&
           client.stats(request).matched_readers >= 1 &&
           client.stats(response).matched_writers >= 1 &&
           service.stats(response).matched_readers >= 1;
  })) << "the two participants never matched";

  constexpr int kTopics = 40;
  std::atomic<int> created{0};
  std::atomic<bool> done{false};
  // A deadlock cannot be joined: a watchdog ends the test with a message instead of a hang.
  std::thread watchdog([&] {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (!done && std::chrono::steady_clock::now() < until)
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!done) {
      std::fprintf(stderr, "deadlock: %d of %d writers created, %d requests answered\n",
                   created.load(), kTopics, answered.load());
      std::abort();
    }
  });
  std::thread maker([&] {
    for (int i = 0; i < kTopics; ++i) {
      service.publish("rt/test/first_" + std::to_string(i), ApiResponse{});
      ++created;
    }
  });
  int64_t id = 0;
  while (created < kTopics) {
    ApiRequest r;
    r.id = ++id;
    r.api_id = 1;
    client.publish(request, r);
  }
  maker.join();
  done = true;
  watchdog.join();
  EXPECT_EQ(created.load(), kTopics);
  EXPECT_GT(answered.load(), 0) << "no request was answered while the writers were made";
  EXPECT_TRUE(wait_for([&] { return received.load() > 0; }));
}
