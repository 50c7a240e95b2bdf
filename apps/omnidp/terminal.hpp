#pragma once
// The operator's terminal: event lines and the live status line, written by one thread of its
// own. A terminal that stops taking output (Ctrl-S with flow control on, a stalled pipe or
// ssh session) then stalls only that thread, never a control loop, recorder or server thread.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>

namespace omnidp::app {

class TerminalPrinter {
 public:
  /// `prog` prefixes every line ("omnidp teleop"); `tty`: stderr is a terminal (the status line
  /// is drawn, and cleared before each event line).
  TerminalPrinter(std::string prog, bool tty);
  /// Writes what is still queued, clears the status line, then ends the thread.
  ~TerminalPrinter();
  TerminalPrinter(const TerminalPrinter&) = delete;
  TerminalPrinter& operator=(const TerminalPrinter&) = delete;

  /// Queues one event line; never blocks. Beyond kMaxQueued lines waiting, lines are dropped
  /// and counted (the next line written says how many).
  void line(std::string text);
  /// Replaces the status line (drawn on a terminal only); never blocks.
  void status(std::string text);

  static constexpr size_t kMaxQueued = 1000;

 private:
  void run();

  const std::string prog_;
  const bool tty_;
  std::mutex mutex_;  // guards the queue only; never held while writing
  std::condition_variable wake_;
  std::deque<std::string> lines_;
  std::string status_;
  bool status_fresh_ = false, quit_ = false;
  uint64_t dropped_ = 0;
  std::thread thread_;
};

}  // namespace omnidp::app
