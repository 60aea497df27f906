// The task farm over MPI ranks that sweeps (study/sweep_mpi.h) and the forward runs of calibrate
// and invert (calibrate/dem/forward_mpi.h) run on. Tasks and results are opaque byte strings: the
// farm knows nothing of what it runs.
//
// Rank 0 runs the command on a client thread, which hands batches of tasks to the Farm; the
// Farm's service loop, on rank 0's main thread (the only thread that calls MPI), hands the tasks
// to the worker ranks as they ask for work (dynamic scheduling: runs differ in length) and runs
// some on rank 0's own compute threads, so N ranks are N compute slots. Only rank 0 talks to the
// workers and each worker only to rank 0; after the start-up agreement (agree) everything is
// point to point, so a dead rank cannot hang a collective.
//
// Failure handling. Every worker sends a heartbeat every heartbeat_s; one silent for timeout_s is
// presumed dead and its tasks in flight go back to the front of the queue (a late result of a
// task already delivered is dropped: the first copy wins, the copies are equal). Rank 0 pings the
// workers likewise, and a worker that hears nothing from rank 0 for timeout_s gives up. Before
// judging silence rank 0 drains every waiting message, so a rank 0 busy writing its output does
// not take the heartbeats still queued for a dead worker's. Whether the job survives a rank's
// death at all is the launcher's choice: Open MPI 4.1's mpirun aborts the whole job unless
// started with `--enable-recovery` (docs/distributed.md).
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace parallel {

// MPI_Init_thread (funneled: only the main thread calls MPI) and MPI_Finalize.
//
// A job that lost a rank cannot finalize: Open MPI 4.1's MPI_Finalize starts with a PMIx fence
// over every process of the job, and under --enable-recovery the fence waits for the dead one
// for ever (the job hangs after its work is done; seen as rank 0 and the surviving workers
// spinning in ompi_mpi_finalize). So once rank 0 has presumed a worker dead and not heard from
// it again, it tells every rank with the stop message, and each of them leaves with leave(),
// which flushes stdio and ends the process with _exit(code), skipping MPI_Finalize (and the
// library's exit handlers, which would wait on the same fence). Every result is written before:
// rank 0 has written and closed its output when the client returns.
class Session {
 public:
  Session(int* argc = nullptr, char*** argv = nullptr);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }

  // Ranks presumed dead at the end (rank 0: its own count; a worker: what the stop said).
  int lost_ranks() const { return lost_; }
  void set_lost_ranks(int n) { lost_ = n; }
  // Without MPI_Finalize, when lost_ranks() > 0: stdout and stderr flushed, then _exit(code).
  [[noreturn]] void leave(int code) const;

 private:
  int rank_ = 0, size_ = 1;
  int lost_ = 0;
};

// Ends the process (exit 1, a message naming the rank on stderr) unless disarm() comes within
// limit_s. A rank that dies while the job starts leaves the others waiting for ever in calls
// that need every rank (MPI_Init's fence, the agreement's collectives): this turns that hang
// into a failed job, which the same command resumes.
class StartupWatchdog {
 public:
  explicit StartupWatchdog(double limit_s);
  ~StartupWatchdog();  // disarms
  StartupWatchdog(const StartupWatchdog&) = delete;
  StartupWatchdog& operator=(const StartupWatchdog&) = delete;
  void disarm();

 private:
  std::mutex m_;
  std::condition_variable cv_;
  bool armed_ = true;
  std::thread thread_;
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

struct FarmOptions {
  int jobs = 1;              // compute threads per worker rank
  int master_jobs = 1;       // compute threads on rank 0 (0: it only schedules)
  double heartbeat_s = 1.0;  // a worker's heartbeat and rank 0's ping period
  double timeout_s = 60.0;   // silence after which a worker (or rank 0) is presumed dead
  const std::atomic<bool>* stop_workers = nullptr;  // e.g. SIGINT: a worker rank leaves (code 1)
  std::function<void(const std::string&)> log;      // rank 0: events (a rank presumed dead, back)
};

// One task's computation, on every rank: pure and thread-safe. It may return nullopt (nothing
// to report) only once `cancel` is set, which happens when its batch stops or its rank leaves.
// On a worker rank an exception ends the rank (exit code 1, its message).
using Compute = std::function<std::optional<std::string>(const std::string& task,
                                                         const std::atomic<bool>& cancel)>;

// Thrown by Farm::run when nobody is left to compute (every worker presumed dead and no
// compute thread on rank 0).
struct NoRanksLeft : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Rank 0's task farm. run() may be called from any thread but the main one, which runs serve().
class Farm {
 public:
  struct Batch {
    std::vector<std::string> tasks;
    // Once per task as it finishes, from the main thread or a compute thread of rank 0 (not
    // necessarily one at a time). An exception fails the batch: run() rethrows its message.
    std::function<void(std::size_t i, const std::string& result)> done;
    // Polled by the service loop: once true, the tasks not yet done are dropped and rank 0's
    // runs of them cancelled (optional).
    std::function<bool()> stopped;
    // +1 when a task is handed out (to a rank or a thread of rank 0), -1 when it comes back or
    // is taken back (optional).
    std::function<void(int)> running;
  };

  // local: what rank 0's compute threads run (o.master_jobs of them; at least one when there
  // is no other rank).
  Farm(const Session& mpi, FarmOptions o, Compute local);
  ~Farm();
  Farm(const Farm&) = delete;
  Farm& operator=(const Farm&) = delete;

  // Runs the batch; returns when every task is done or the batch stopped. Throws NoRanksLeft,
  // or std::runtime_error with done's message.
  void run(const Batch& batch);

  // The main thread: serves the workers until finished() is true (polled), then tells every
  // worker to stop with exit code `code()`.
  void serve(const std::function<bool()>& finished, const std::function<int()>& code);

  std::size_t reassigned() const;  // tasks taken back from presumed-dead workers
  int lost_ranks() const;          // workers presumed dead and not heard from since

 private:
  struct State;  // queue, batches, workers, compute threads (parallel/mpi_farm.cpp)
  std::unique_ptr<State> st_;
};

// Runs client(farm) on a thread of its own while this (the main) thread serves the farm; then
// stops the workers with client's return value, which run_master returns, and the number of
// ranks lost (also set in mpi.set_lost_ranks). An exception of the client is rethrown after the
// workers are stopped (with code 1).
int run_master(Session& mpi, const FarmOptions& o, Compute local,
               const std::function<int(Farm&)>& client);

// A worker rank (1..N-1): asks rank 0 for a task whenever one of its o.jobs threads is idle,
// computes it, sends the result back, says it is alive every heartbeat_s, and returns rank 0's
// stop code; 1 with `message` when rank 0 was silent for o.timeout_s, a task was malformed or
// compute threw; 1 when o.stop_workers is set. The stop also says how many ranks rank 0 lost
// (mpi.set_lost_ranks).
int serve_tasks(Session& mpi, const FarmOptions& o, const Compute& compute, std::string& message);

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

}  // namespace wire
}  // namespace parallel
