#pragma once
// Advisory lock telling recovery that a live writer still owns a .partial file.

#include <sys/types.h>

#include <filesystem>
#include <optional>

namespace omnidp::dataset::detail {

/// Holds a POSIX write lock on a file for its lifetime.
class WriterLock {
 public:
  WriterLock() = default;
  explicit WriterLock(const std::filesystem::path& file);  // throws EpisodeError
  WriterLock(WriterLock&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  WriterLock& operator=(WriterLock&& o) noexcept;
  ~WriterLock();
  /// Descriptor of the locked file (usable for fsync), -1 when none.
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
};

/// PID of another process holding the writer lock of `file`, if any; -1 when a writer (maybe in
/// this process) still holds it but its PID is no longer known (it is finalizing).
std::optional<pid_t> lock_owner(const std::filesystem::path& file);

}  // namespace omnidp::dataset::detail
