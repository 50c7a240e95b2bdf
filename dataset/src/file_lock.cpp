#include "file_lock.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "omnidp/dataset/errors.hpp"

namespace omnidp::dataset::detail {

namespace {
// Two locks: a classic POSIX lock on byte 0 names the writer's PID to others, but the kernel drops
// it when any descriptor of the file in this process closes (HDF5 closes its own at finalize,
// the compact copy opens and closes another). An open-file-description lock on byte 1 belongs to
// our descriptor alone and lasts until finalize is completely done.
constexpr off_t kPidByte = 0, kHeldByte = 1;

struct flock write_lock(off_t byte) {
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = byte;
  fl.l_len = 1;
  return fl;
}
}  // namespace

WriterLock::WriterLock(const std::filesystem::path& file) {
  fd_ = ::open(file.c_str(), O_RDWR | O_CLOEXEC);
  if (fd_ < 0)
    throw EpisodeError(file.string() + ": cannot open for locking: " + std::strerror(errno));
  struct flock held = write_lock(kHeldByte), pid = write_lock(kPidByte);
  if (::fcntl(fd_, F_OFD_SETLK, &held) != 0 || ::fcntl(fd_, F_SETLK, &pid) != 0) {
    const int err = errno;
    ::close(fd_);
    fd_ = -1;
    throw EpisodeError(file.string() + ": already locked by another writer: " + std::strerror(err));
  }
}

WriterLock& WriterLock::operator=(WriterLock&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

WriterLock::~WriterLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<pid_t> lock_owner(const std::filesystem::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  std::optional<pid_t> owner;
  struct flock pid = write_lock(kPidByte), held = write_lock(kHeldByte);
  if (::fcntl(fd, F_GETLK, &pid) == 0 && pid.l_type != F_UNLCK)
    owner = pid.l_pid;
  else if (::fcntl(fd, F_OFD_GETLK, &held) == 0 && held.l_type != F_UNLCK)
    owner = -1;  // finalizing
  ::close(fd);
  return owner;
}

}  // namespace omnidp::dataset::detail
