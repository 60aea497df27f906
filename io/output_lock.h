// One writer per output file. A command that writes a journal or a result table takes an
// exclusive lock on it for as long as it runs: flock(2) on a lock file beside the output
// (<output>.lock). The kernel drops the lock when the holder's process ends, however it ends
// (SIGKILL included), so a lock is never stale: a killed job's resume takes it at once. A
// second command on the same output while the first runs is refused (OutputBusy) before it
// reads or writes anything.
//
// Why a lock file and not the output itself: the output is replaced by rename on every write
// (io::TableFile), so a lock on it would be on an inode that is gone a moment later. Why not
// HDF5's own file locking: it holds only while the file is open, and the tables are opened for
// a moment per write. flock is local to one machine (and, on NFS, emulated through fcntl
// locks): jobs on two hosts writing one shared output are not guarded apart from that.
#pragma once

#include <stdexcept>
#include <string>

namespace io {

// The output is being written by another process: the message names the output, the lock file
// and, when the holder wrote it, its process id and command.
struct OutputBusy : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class OutputLock {
 public:
  // Takes the lock on `output` for `what` (e.g. "a calibration journal"); throws OutputBusy when
  // another process holds it, std::runtime_error when the lock file cannot be made (naming it).
  OutputLock(const std::string& output, const std::string& what);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  const std::string& path() const { return path_; }  // the lock file

 private:
  std::string path_;
  int fd_ = -1;
};

// The lock file of an output: the output's path plus ".lock".
std::string lock_path(const std::string& output);

}  // namespace io
