// What the MPI sweep (dist/mpi_sweep.h) and the MPI forward runs of calibrate and invert
// (dist/mpi_forward.h) share: the session, the launcher test, the start-up agreement of all
// ranks, and the small pieces of the protocol (idle polling, byte messages, the test-only kill
// hook). Only rank 0 talks to the workers and each worker only to rank 0; after the start-up
// agreement everything is point to point, so a dead rank cannot hang a collective.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>
#include <stdexcept>
#include <string>

namespace dist {

// True when this process was started by an MPI launcher (mpirun, mpiexec, srun with PMI/PMIx):
// the MPI path is taken only then, so a plain `icedem sweep` never initialises MPI.
bool launched_by_mpi();

// MPI_Init_thread (funneled: only the main thread calls MPI) and MPI_Finalize.
class Session {
 public:
  Session(int* argc = nullptr, char*** argv = nullptr);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

 private:
  int rank_ = 0, size_ = 1;
};

// The start-up agreement, collective (every rank calls it once, before any point-to-point
// message): rank 0's verdict on its input (load_code 0, or the exit code of its load error),
// then every rank's fingerprint of what it loaded compared with rank 0's. Returns 0 when all
// agree, else the exit code every rank should leave with (rank 0's load code, or 2 when a
// worker could not load its input or loaded another one); `message` is set for rank 0 (its load
// message or which ranks differ) and for a worker that failed itself. `input` names what was
// loaded ("the sweep file"), `files` what every rank must see ("sweep and base files").
int agree(const Session& mpi, int load_code, const std::string& load_message,
          const std::string& fingerprint, const std::string& input, const std::string& files,
          std::string& message);

// A worker rank (1..N-1) of either protocol: asks rank 0 for work whenever one of its `jobs`
// threads is idle, runs what it is given on those threads, sends the results back, says it is
// alive every heartbeat_s, and ends on rank 0's stop (returning its code), on `stop_rank` (1),
// on a malformed assignment or on rank 0's silence for timeout_s (1 with `message`).
struct WorkerLoop {
  int jobs = 1;
  double heartbeat_s = 1, timeout_s = 30;
  struct {
    int request, heartbeat, assign, stop;  // the protocol's message tags
  } tags{};
  const std::atomic<bool>* stop_rank = nullptr;  // e.g. SIGINT
  // Receives the probed tags.assign message: false with `error` if it is not a task of this job.
  std::function<bool(std::uint64_t& id, std::string& task, std::string& error)> receive{};
  // Runs one task on a pool thread; nullopt: nothing to report (a cancelled run).
  std::function<std::optional<std::string>(std::uint64_t id, const std::string& task)> compute{};
  // Sends one result to rank 0 (main thread).
  std::function<void(std::uint64_t id, const std::string& result)> send{};
  // Set when the loop ends, before the threads are joined: runs that can stop early do.
  std::atomic<bool>* cancel_computes = nullptr;
};
int serve_assignments(const Session& mpi, const WorkerLoop& w, std::string& message);

namespace wire {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Idle polling: MPI_Iprobe and a short sleep instead of a blocking receive, which in Open MPI
// spins a core at 100 % (and rank 0 shares its cores with compute threads).
class Backoff {
 public:
  void reset() { us_ = 200; }
  void wait();

 private:
  int us_ = 200;
};

// Bytes of a message, values copied bit for bit (every rank runs the same binary).
inline void put(std::string& b, const void* p, std::size_t n) {
  b.append(static_cast<const char*>(p), n);
}
template <class T>
void put_value(std::string& b, const T& v) {
  put(b, &v, sizeof v);
}
inline void put_string(std::string& b, const std::string& s) {
  put_value(b, static_cast<std::uint32_t>(s.size()));
  b += s;
}
struct Reader {
  const std::string& b;
  std::size_t at = 0;
  void get(void* p, std::size_t n) {
    if (at + n > b.size()) throw std::runtime_error("truncated message");
    std::memcpy(p, b.data() + at, n);
    at += n;
  }
  template <class T>
  T value() {
    T v;
    get(&v, sizeof v);
    return v;
  }
  std::string string() {
    const auto n = value<std::uint32_t>();
    std::string s(n, '\0');
    if (n) get(s.data(), n);
    return s;
  }
  void end() const {
    if (at != b.size()) throw std::runtime_error("trailing bytes in message");
  }
};

// The probed message (MPI_Iprobe's status, passed as its source and tag), received as bytes.
std::string receive_bytes(int source, int tag);
void send_bytes(const std::string& b, int to, int tag);
void send_int(int value, int to, int tag);
// Non-blocking, never waited for: a dead rank must not hold up the others. The buffer is static.
void send_stop(int code, int to, int tag);

// A fault-injection hook for the tests: ICEDEM_MPI_TEST_KILL="rank:count" makes that rank SIGKILL
// itself when check(rank, n) sees n >= count (a worker: on receiving its count-th task, which is
// then lost in flight; the sweep's rank 0: once count rows are written). Never set outside tests.
struct KillHook {
  int rank = -1;
  std::size_t count = 0;
  KillHook();
  void check(int me, std::size_t n) const;
};

}  // namespace wire
}  // namespace dist
