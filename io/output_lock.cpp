#include "io/output_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace io {

namespace {

std::string read_all(int fd) {
  std::string s;
  char buf[512];
  ::lseek(fd, 0, SEEK_SET);
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;) s.append(buf, static_cast<size_t>(n));
  while (!s.empty() && (s.back() == '\n' || s.back() == '\0')) s.pop_back();
  return s;
}

// Same file: the descriptor still names what is at `path` (the holder before us may have
// removed the lock file between our open and our flock; then we lock a file nobody else sees).
bool still_linked(int fd, const std::string& path) {
  struct stat a {
  }, b{};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev &&
         a.st_ino == b.st_ino;
}

}  // namespace

std::string lock_path(const std::string& output) {
  return output + ".lock";
}

OutputLock::OutputLock(const std::string& output, const std::string& what)
    : path_(lock_path(output)) {
  for (;;) {
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
      throw std::runtime_error("cannot create the lock file " + path_ + " of " + output + ": " +
                               std::strerror(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      const std::string holder = read_all(fd_);
      ::close(fd_);
      fd_ = -1;
      if (err != EWOULDBLOCK)
        throw std::runtime_error("cannot lock " + path_ + ": " + std::strerror(err));
      throw OutputBusy(output + " is being written by another icedem (" +
                       (holder.empty() ? std::string("holder unknown") : holder) + "; lock " +
                       path_ +
                       "): wait until it ends, or write to another file; a killed job leaves "
                       "no lock behind, so its resume is never refused");
    }
    if (still_linked(fd_, path_)) break;
    ::close(fd_);  // locked a removed file: take the new one
  }
  // Who holds it, for the message a second writer gets. The lock is what counts; this text is
  // only information (a holder killed while writing it leaves a stale text behind, not a lock).
  const std::string who = "process " + std::to_string(::getpid()) + " writing " + what + "\n";
  if (::ftruncate(fd_, 0) == 0) (void)!::pwrite(fd_, who.data(), who.size(), 0);
}

OutputLock::~OutputLock() {
  if (fd_ < 0) return;
  // Removed while still held, so that a taker who opened it meanwhile sees it gone
  // (still_linked) and makes a new one; then released.
  ::unlink(path_.c_str());
  ::close(fd_);
}

}  // namespace io
