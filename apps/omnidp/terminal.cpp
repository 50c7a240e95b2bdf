#include "terminal.hpp"

#include <iostream>

namespace omnidp::app {

TerminalPrinter::TerminalPrinter(std::string prog, bool tty) : prog_(std::move(prog)), tty_(tty) {
  thread_ = std::thread([this] { run(); });
}

TerminalPrinter::~TerminalPrinter() {
  {
    std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_one();
  thread_.join();
}

void TerminalPrinter::line(std::string text) {
  {
    std::lock_guard lock(mutex_);
    if (lines_.size() >= kMaxQueued) {
      ++dropped_;
      return;
    }
    lines_.push_back(std::move(text));
  }
  wake_.notify_one();
}

void TerminalPrinter::status(std::string text) {
  if (!tty_) return;
  {
    std::lock_guard lock(mutex_);
    status_ = std::move(text);
    status_fresh_ = true;
  }
  wake_.notify_one();
}

void TerminalPrinter::run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return quit_ || !lines_.empty() || status_fresh_; });
    if (quit_ && lines_.empty() && dropped_ == 0) break;
    std::deque<std::string> lines;
    lines.swap(lines_);
    const uint64_t dropped = dropped_;
    dropped_ = 0;
    const bool draw = status_fresh_ || !lines.empty();
    status_fresh_ = false;
    const std::string status = quit_ ? std::string() : status_;
    lock.unlock();
    std::string out;
    const char* clear = tty_ ? "\r\033[K" : "";
    if (dropped > 0)
      out += clear + prog_ + ": (" + std::to_string(dropped) +
             " lines left out: the terminal did not keep up)\n";
    for (const auto& l : lines) out += clear + prog_ + ": " + l + "\n";
    if (tty_ && draw && !status.empty()) out += "\r" + status;  // redrawn below the new lines
    if (!out.empty()) std::cerr << out << std::flush;
    lock.lock();
  }
  lock.unlock();
  if (tty_) std::cerr << "\r\033[K" << std::flush;
}

}  // namespace omnidp::app
