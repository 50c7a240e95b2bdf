#pragma once
// Helpers shared by every test suite: temporary directories, the host clock, polling, DDS
// domains.

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <functional>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace omnidp::test {

/// A fresh directory under the system temp dir, removed with its contents at scope exit.
class TempDir {
 public:
  TempDir() {
    std::random_device rd;
    path_ = std::filesystem::temp_directory_path() /
            ("omnidp-test-" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Host CLOCK_REALTIME [UNIX ns]: omnidp's stamps (omnidp::host_time_ns) equal it to within
/// microseconds while nobody steps the wall clock.
inline int64_t now_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return ts.tv_sec * 1'000'000'000LL + ts.tv_nsec;
}

/// Polls `done` every 10 ms until it holds or `limit` passes; returns its last answer.
template <typename F>
bool wait_for(F&& done, std::chrono::milliseconds limit = std::chrono::milliseconds(5000)) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return done();
}

/// Runs `f(stop)` on a thread; stops and joins it when it goes out of scope, also when an
/// ASSERT leaves the test early.
class Background {
 public:
  explicit Background(std::function<void(const std::atomic<bool>&)> f)
      : thread_([this, f] { f(stop_); }) {}
  ~Background() { join(); }
  void join() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

/// Lines a component reports through a callback (a session's messages, a recorder's
/// warnings), from any thread: sink() is the callback, count(part) how many lines contain `part`.
class MessageLog {
 public:
  std::function<void(const std::string&)> sink() {
    return [this](const std::string& line) {
      std::lock_guard lock(mutex_);
      lines_.push_back(line);
    };
  }
  int count(const std::string& part) const {
    std::lock_guard lock(mutex_);
    int n = 0;
    for (const auto& line : lines_) n += line.find(part) != std::string::npos;
    return n;
  }

 private:
  mutable std::mutex mutex_;
  std::vector<std::string> lines_;
};

/// A DDS domain id no other test process is using, the one allocator of every C++ test: each
/// call takes the next free id of kFirstTestDomain..kLastTestDomain, round-robin over all test
/// processes (a counter shared through a file), and holds it with an flock on
/// /tmp/omnidp-test-domains/<id>.lock until the process exits (the kernel lets go also when it
/// is killed). Round-robin: an id comes back only after all the others, so what a killed test
/// left in its domain (participants until their lease ends) is gone by then. The shell tests
/// keep their own fixed domains below kFirstTestDomain. Throws std::runtime_error when all are
/// taken.
inline constexpr int kFirstTestDomain = 200, kLastTestDomain = 232;  // 232: Fast DDS's last
inline int dds_domain() {
  static std::mutex mutex;
  std::lock_guard guard(mutex);
  const std::string dir = "/tmp/omnidp-test-domains";
  ::mkdir(dir.c_str(), 0777);  // may exist
  const int counter = ::open((dir + "/next").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (counter < 0 || ::flock(counter, LOCK_EX) != 0)
    throw std::runtime_error("dds_domain: cannot use " + dir + "/next");
  char text[16] = {};
  const ssize_t got = ::pread(counter, text, sizeof text - 1, 0);
  const int n = kLastTestDomain - kFirstTestDomain + 1;
  const int start = got > 0 ? std::abs(std::atoi(text)) % n : 0;
  for (int i = 0; i < n; ++i) {
    const int id = kFirstTestDomain + (start + i) % n;
    const int fd = ::open((dir + "/" + std::to_string(id) + ".lock").c_str(),
                          O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      ::close(fd);
      continue;
    }
    // fd stays open: the lock is held until the process exits.
    const std::string next = std::to_string((start + i + 1) % n) + "\n";
    if (::ftruncate(counter, 0) != 0 ||
        ::pwrite(counter, next.data(), next.size(), 0) != static_cast<ssize_t>(next.size()))
      throw std::runtime_error("dds_domain: cannot write " + dir + "/next");
    ::close(counter);  // and its lock
    return id;
  }
  ::close(counter);
  throw std::runtime_error("dds_domain: every test domain " + std::to_string(kFirstTestDomain) +
                           ".." + std::to_string(kLastTestDomain) + " is in use");
}

}  // namespace omnidp::test
