#include "parallel/mpi_farm.h"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <utility>

#include "parallel/launcher.h"
#include "parallel/mpi_c.h"
#include "parallel/thread_pool.h"

namespace parallel {

using wire::Backoff;
using wire::Clock;
using wire::seconds_since;

namespace {

// Message tags. Workers only ever talk to rank 0 and rank 0 to each worker.
constexpr int kTagRequest = 1;    // worker -> rank 0: a thread is idle, send a task
constexpr int kTagResult = 2;     // worker -> rank 0: task id (uint64) + result bytes
constexpr int kTagHeartbeat = 3;  // worker -> rank 0: alive
constexpr int kTagAssign = 10;    // rank 0 -> worker: task id (uint64) + task bytes
constexpr int kTagStop = 11;      // rank 0 -> worker: exit code, ranks lost (2 ints); no more tasks
constexpr int kTagPing = 12;      // rank 0 -> worker: alive

// The probed message (MPI_Iprobe's status, passed as its source and tag), received as bytes.
std::string receive_bytes(int source, int tag) {
  MPI_Status st;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &st);  // already probed: returns at once
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  std::string b(static_cast<std::size_t>(std::max(count, 0)), '\0');
  MPI_Recv(b.data(), count, MPI_BYTE, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return b;
}

int send_bytes(const std::string& b, int to, int tag) {
  return MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD);
}

// An id and the bytes it belongs to, as a task or a result travels.
std::string with_id(std::uint64_t id, const std::string& bytes) {
  std::string b;
  wire::put_value(b, id);
  return b + bytes;
}
bool split_id(const std::string& b, std::uint64_t& id, std::string& rest) {
  if (b.size() < sizeof id) return false;
  std::memcpy(&id, b.data(), sizeof id);
  rest = b.substr(sizeof id);
  return true;
}

void send_int(int value, int to, int tag) {
  MPI_Send(&value, 1, MPI_INT, to, tag, MPI_COMM_WORLD);
}

// Non-blocking, never waited for: a dead rank must not hold up the others. The buffer must
// outlive the send (it may even outlive MPI_Finalize towards a dead rank): static, one value for
// every rank.
void send_stop(int code, int lost, int to) {
  static int stop[2];
  stop[0] = code;
  stop[1] = lost;
  MPI_Request req;
  if (MPI_Isend(stop, 2, MPI_INT, to, kTagStop, MPI_COMM_WORLD, &req) == MPI_SUCCESS)
    MPI_Request_free(&req);
}

// A fault-injection hook for the tests: ICEDEM_MPI_TEST_KILL="rank:count" makes that rank SIGKILL
// itself when check(rank, n) sees n >= count (a worker: on receiving its count-th task, which is
// then lost in flight; rank 0: once count results are delivered). Never set outside tests.
struct KillHook {
  int rank = -1;
  std::size_t count = 0;
  KillHook() {
    if (const char* e = std::getenv("ICEDEM_MPI_TEST_KILL")) {
      unsigned long c = 0;
      if (std::sscanf(e, "%d:%lu", &rank, &c) == 2)
        count = c;
      else
        rank = -1;
    }
  }
  void check(int me, std::size_t n) const {
    if (me == rank && n >= count) ::raise(SIGKILL);
  }
};

void broadcast_string(std::string& s) {
  long n = static_cast<long>(s.size());
  MPI_Bcast(&n, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  s.resize(static_cast<std::size_t>(n));
  if (n) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}

}  // namespace

void wire::Backoff::wait() {
  std::this_thread::sleep_for(std::chrono::microseconds(us_));
  us_ = std::min(us_ * 2, 20000);
}

Session::Session(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("the MPI library does not support threads (MPI_THREAD_FUNNELED)");
  }
  // Errors are return codes, not aborts: a send to a dead rank must not take rank 0 down.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() {
  MPI_Finalize();
}

void Session::leave(int code) const {
  std::fflush(stdout);
  std::fflush(stderr);
  ::_exit(code);
}

StartupWatchdog::StartupWatchdog(double limit_s) {
  thread_ = std::thread([this, limit_s] {
    std::unique_lock<std::mutex> l(m_);
    if (cv_.wait_for(l, std::chrono::duration<double>(limit_s), [this] { return !armed_; })) return;
    std::fprintf(stderr,
                 "icedem: rank %d: the job did not start within %.0f s (a rank that died while "
                 "the ranks were starting leaves the others waiting); run the same command "
                 "again to resume\n",
                 launched_rank(), limit_s);
    std::fflush(stderr);
    ::_exit(1);
  });
}

StartupWatchdog::~StartupWatchdog() {
  disarm();
}

void StartupWatchdog::disarm() {
  {
    std::lock_guard<std::mutex> g(m_);
    armed_ = false;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

int agree(const Session& mpi, int load_code, const std::string& load_message,
          const std::string& fingerprint, const std::string& input, const std::string& files,
          std::string& message) {
  const bool master = mpi.rank() == 0;
  message.clear();
  // 1. Rank 0's verdict on its input and its fingerprint.
  int master_code = load_code;
  MPI_Bcast(&master_code, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (master_code != 0) {
    if (master) message = load_message;
    return master_code;
  }
  std::string theirs = master ? fingerprint : std::string();
  broadcast_string(theirs);

  // 2. Every rank must have loaded the same thing (same files, same code).
  const int mine = load_code != 0 ? 1 : (fingerprint != theirs ? 2 : 0);
  std::vector<int> all(master ? static_cast<std::size_t>(mpi.size()) : 1, 0);
  MPI_Gather(&mine, 1, MPI_INT, all.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  int verdict = 0;
  if (master) {
    for (int k = 1; k < mpi.size(); ++k) {
      const int v = all[static_cast<std::size_t>(k)];
      if (v == 0) continue;
      verdict = 2;
      message += std::string(message.empty() ? "" : "; ") + "rank " + std::to_string(k) +
                 (v == 1 ? " cannot read " + input + " (its message is above)"
                         : " expanded " + input + " differently (fingerprint)") +
                 "; every rank must see the same " + files;
    }
  }
  MPI_Bcast(&verdict, 1, MPI_INT, 0, MPI_COMM_WORLD);
  if (verdict != 0 && !master) {
    if (load_code != 0)
      message = "rank " + std::to_string(mpi.rank()) + ": " + load_message;
    else if (mine == 2)
      message = "rank " + std::to_string(mpi.rank()) + ": fingerprint " + fingerprint +
                ", rank 0 has " + theirs;
  }
  return verdict;
}

// ---- rank 0 ----

struct Farm::State {
  // A batch being run (lives in run()'s frame until every task is released and no compute
  // thread of rank 0 still runs one of its tasks).
  struct Active {
    const Batch* batch = nullptr;
    std::size_t left = 0;  // tasks not yet delivered or dropped
    int local_runs = 0;    // tasks of it on rank 0's compute threads right now
    bool stopped = false;  // stopped() said so, done threw, or nobody is left
    bool no_ranks = false;
    std::string error;
    std::atomic<bool> cancel{false};
    std::condition_variable cv;
    void running(int delta) const {
      if (batch->running) batch->running(delta);
    }
  };
  enum class Where { Queued, Local, Remote };
  struct Task {
    std::string payload;
    Active* batch = nullptr;
    std::size_t slot = 0;
    Where where = Where::Queued;
  };
  struct Worker {
    bool alive = true;
    bool waiting = false;  // has asked for a task that it has not got yet
    Clock::time_point last_heard = Clock::now();
    std::vector<std::uint64_t> in_flight;
  };

  const Session& mpi;
  FarmOptions o;
  Compute local;

  std::mutex m;                     // guards what follows but `workers` (the main thread's alone)
  std::condition_variable work_cv;  // rank 0's compute threads wait here
  std::map<std::uint64_t, Task> tasks;  // not yet delivered: queued, on a thread or in flight
  std::deque<std::uint64_t> queue;      // waiting for a compute slot, in hand-out order
  std::vector<Active*> active;
  std::uint64_t next_id = 0;  // ids never repeat, so a late result is recognised
  bool closing = false;
  std::size_t reassigned = 0, delivered = 0;

  std::vector<Worker> workers;  // index = rank; [0] unused
  std::unique_ptr<Threads> pool;

  State(const Session& s, FarmOptions opt, Compute c)
      : mpi(s),
        o(std::move(opt)),
        local(std::move(c)),
        workers(static_cast<std::size_t>(s.size())) {}

  void log(const std::string& line) const {
    if (o.log) o.log(line);
  }
  static void release(Active& a, std::size_t n) {  // under m
    a.left -= n;
    if (a.left == 0) a.cv.notify_all();
  }

  // Under m: drops every task of `a` not on a compute thread of rank 0 (those finish, and are
  // delivered if they were not cancelled), and cancels rank 0's runs of it.
  void withdraw(Active& a) {
    a.stopped = true;
    a.cancel = true;
    std::size_t dropped = 0;
    for (auto it = tasks.begin(); it != tasks.end();) {
      if (it->second.batch != &a || it->second.where == Where::Local) {
        ++it;
        continue;
      }
      if (it->second.where == Where::Remote) a.running(-1);
      const auto q = std::find(queue.begin(), queue.end(), it->first);
      if (q != queue.end()) queue.erase(q);
      it = tasks.erase(it);
      ++dropped;
    }
    release(a, dropped);
  }

  void deliver(std::uint64_t id, const std::string& result, std::size_t from, bool counted);
  void finish_local(std::uint64_t id, Active& a, const std::optional<std::string>& result);
  void compute_loop();
  void presume_dead(std::size_t k, const std::string& why);
  bool drain();
  bool hand_out();
  void check_workers();
  void poll_batches();
  void roll_call();
};

// The first copy of a task's result wins; a second one (a worker presumed dead came back) is
// dropped. `counted`: the task's handing out was counted in running (it comes back now). done
// runs outside the lock; the batch is released only after it.
void Farm::State::deliver(std::uint64_t id, const std::string& result, std::size_t from,
                          bool counted) {
  Task t;
  {
    std::lock_guard<std::mutex> g(m);
    const auto it = tasks.find(id);
    if (it == tasks.end()) return;
    t = std::move(it->second);
    tasks.erase(it);
    // A task taken back from a dead worker may still sit in the queue: drop it.
    const auto q = std::find(queue.begin(), queue.end(), id);
    if (q != queue.end()) queue.erase(q);
    if (counted) t.batch->running(-1);
  }
  std::string error;
  try {
    t.batch->batch->done(t.slot, result);
  } catch (const std::exception& e) {
    error = from ? "rank " + std::to_string(from) + ": " + e.what() : e.what();
  }
  std::lock_guard<std::mutex> g(m);
  ++delivered;
  if (!error.empty() && t.batch->error.empty()) {
    t.batch->error = error;
    withdraw(*t.batch);
  }
  release(*t.batch, 1);
}

// A run of rank 0's compute threads is over: delivered, or (cancelled) dropped with its stopped
// batch or queued again.
void Farm::State::finish_local(std::uint64_t id, Active& a,
                               const std::optional<std::string>& result) {
  {
    std::lock_guard<std::mutex> g(m);
    a.running(-1);
    const auto it = tasks.find(id);
    if (it == tasks.end()) return;  // a worker presumed dead delivered it meanwhile
    if (!result) {
      if (a.stopped) {
        tasks.erase(it);
        release(a, 1);
      } else {
        it->second.where = Where::Queued;
        queue.push_front(id);
        work_cv.notify_one();
      }
      return;
    }
  }
  deliver(id, *result, 0, false);
}

void Farm::State::compute_loop() {
  for (;;) {
    std::uint64_t id = 0;
    std::string payload;
    Active* a = nullptr;
    {
      std::unique_lock<std::mutex> l(m);
      work_cv.wait(l, [&] { return closing || !queue.empty(); });
      if (closing) return;
      id = queue.front();
      queue.pop_front();
      Task& t = tasks.at(id);
      t.where = Where::Local;
      payload = t.payload;
      a = t.batch;
      ++a->local_runs;
      a->running(+1);
    }
    finish_local(id, *a, local(payload, a->cancel));
    std::lock_guard<std::mutex> g(m);
    if (--a->local_runs == 0) a->cv.notify_all();
  }
}

void Farm::State::presume_dead(std::size_t k, const std::string& why) {
  Worker& w = workers[k];
  w.alive = false;
  w.waiting = false;
  std::string ids;
  {
    std::lock_guard<std::mutex> g(m);
    for (auto it = w.in_flight.rbegin(); it != w.in_flight.rend(); ++it) {
      const auto t = tasks.find(*it);
      if (t == tasks.end() || t->second.where != Where::Remote) continue;  // delivered meanwhile
      t->second.where = Where::Queued;
      t->second.batch->running(-1);
      queue.push_front(*it);
      ids = std::to_string(*it) + (ids.empty() ? "" : ", ") + ids;
      ++reassigned;
    }
  }
  w.in_flight.clear();
  work_cv.notify_all();
  log("rank " + std::to_string(k) + " presumed dead (" + why + ")" +
      (ids.empty() ? "" : "; its runs " + ids + " go to other ranks"));
}

// Every waiting message, before any silence is judged. True when there was one.
bool Farm::State::drain() {
  bool any = false;
  for (;;) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return any;
    any = true;
    const std::string bytes = receive_bytes(st.MPI_SOURCE, st.MPI_TAG);
    const auto k = static_cast<std::size_t>(st.MPI_SOURCE);
    if (k == 0 || k >= workers.size()) continue;
    Worker& w = workers[k];
    w.last_heard = Clock::now();
    if (!w.alive) {
      w.alive = true;
      log("rank " + std::to_string(k) + " answered again; using it again");
    }
    if (st.MPI_TAG == kTagRequest) {
      w.waiting = true;
    } else if (st.MPI_TAG == kTagResult) {
      std::uint64_t id = 0;
      std::string result;
      if (!split_id(bytes, id, result)) {
        log("rank " + std::to_string(k) + " sent a truncated result; ignored");
        continue;
      }
      const auto it = std::find(w.in_flight.begin(), w.in_flight.end(), id);
      const bool mine = it != w.in_flight.end();
      if (mine) w.in_flight.erase(it);
      deliver(id, result, k, mine);
    }
    // kTagHeartbeat: last_heard is all it carries.
  }
}

// Tasks to the workers that asked, in queue order. True when one was handed out.
bool Farm::State::hand_out() {
  bool any = false;
  for (std::size_t k = 1; k < workers.size(); ++k) {
    Worker& w = workers[k];
    if (!w.alive || !w.waiting) continue;
    std::uint64_t id = 0;
    std::string msg;
    {
      std::lock_guard<std::mutex> g(m);
      if (queue.empty()) break;
      id = queue.front();
      queue.pop_front();
      Task& t = tasks.at(id);
      t.where = Where::Remote;
      t.batch->running(+1);
      msg = with_id(id, t.payload);
    }
    if (send_bytes(msg, static_cast<int>(k), kTagAssign) != MPI_SUCCESS) {
      {
        std::lock_guard<std::mutex> g(m);
        const auto t = tasks.find(id);  // gone if its batch failed meanwhile
        if (t != tasks.end()) {
          t->second.where = Where::Queued;
          t->second.batch->running(-1);
          queue.push_front(id);
        }
      }
      presume_dead(k, "cannot send to it");
      continue;
    }
    w.waiting = false;
    w.in_flight.push_back(id);
    any = true;
  }
  return any;
}

// Silent workers are presumed dead; with nobody left to compute, every batch fails.
void Farm::State::check_workers() {
  for (std::size_t k = 1; k < workers.size(); ++k)
    if (workers[k].alive && seconds_since(workers[k].last_heard) > o.timeout_s)
      presume_dead(k, "silent for " + std::to_string(static_cast<int>(o.timeout_s)) + " s");
  const bool anyone = pool->size() > 0 || std::any_of(workers.begin() + 1, workers.end(),
                                                      [](const Worker& w) { return w.alive; });
  if (anyone) return;
  std::lock_guard<std::mutex> g(m);
  for (Active* a : active) {
    if (a->stopped) continue;
    a->no_ranks = true;
    a->error = "every worker rank is gone and rank 0 has no compute threads (--master-jobs 0)";
    withdraw(*a);
  }
}

// The job's end: every worker still counted alive must be heard within two heartbeats, or it is
// presumed dead now. A worker killed shortly before the end, not yet silent for timeout_s, would
// otherwise be waited on by every other rank's MPI_Finalize (Session).
void Farm::State::roll_call() {
  const auto start = Clock::now();
  Backoff backoff;
  const auto all_heard = [&] {
    return std::all_of(workers.begin() + 1, workers.end(),
                       [&](const Worker& w) { return !w.alive || w.last_heard > start; });
  };
  while (!all_heard() && seconds_since(start) < 2 * o.heartbeat_s)
    if (drain())
      backoff.reset();
    else
      backoff.wait();
  for (std::size_t k = 1; k < workers.size(); ++k)
    if (workers[k].alive && workers[k].last_heard <= start)
      presume_dead(k, "silent at the end of the job");
}

void Farm::State::poll_batches() {
  std::lock_guard<std::mutex> g(m);
  for (Active* a : active)
    if (!a->stopped && a->batch->stopped && a->batch->stopped()) withdraw(*a);
}

Farm::Farm(const Session& mpi, FarmOptions o, Compute local)
    : st_(std::make_unique<State>(mpi, std::move(o), std::move(local))) {
  int n = std::max(0, st_->o.master_jobs);
  if (mpi.size() == 1) n = std::max(n, 1);  // nobody else to compute
  st_->pool = std::make_unique<Threads>(n, [this](int) { st_->compute_loop(); });
}

Farm::~Farm() {
  {
    std::lock_guard<std::mutex> g(st_->m);
    st_->closing = true;
  }
  st_->work_cv.notify_all();
  st_->pool->join();
}

std::size_t Farm::reassigned() const {
  std::lock_guard<std::mutex> g(st_->m);
  return st_->reassigned;
}

int Farm::lost_ranks() const {
  // workers is the main thread's alone: called once serve() has returned.
  return static_cast<int>(std::count_if(st_->workers.begin() + 1, st_->workers.end(),
                                        [](const State::Worker& w) { return !w.alive; }));
}

void Farm::run(const Batch& batch) {
  if (batch.tasks.empty()) return;
  State& s = *st_;
  State::Active a;
  a.batch = &batch;
  a.left = batch.tasks.size();
  {
    std::lock_guard<std::mutex> g(s.m);
    for (std::size_t i = 0; i < batch.tasks.size(); ++i) {
      const std::uint64_t id = s.next_id++;
      s.tasks[id] = State::Task{batch.tasks[i], &a, i, State::Where::Queued};
      s.queue.push_back(id);
    }
    s.active.push_back(&a);
  }
  s.work_cv.notify_all();
  std::unique_lock<std::mutex> l(s.m);
  a.cv.wait(l, [&] { return a.left == 0 && a.local_runs == 0; });
  s.active.erase(std::find(s.active.begin(), s.active.end(), &a));
  if (a.no_ranks) throw NoRanksLeft(a.error);
  if (!a.error.empty()) throw std::runtime_error(a.error);
}

void Farm::serve(const std::function<bool()>& finished, const std::function<int()>& code) {
  State& s = *st_;
  const KillHook kill;
  Backoff backoff;
  auto last_ping = Clock::now();
  for (;;) {
    {
      std::unique_lock<std::mutex> l(s.m);
      const std::size_t delivered = s.delivered;
      l.unlock();
      kill.check(0, delivered);
    }
    bool any = s.drain();
    if (finished()) break;
    s.poll_batches();
    any = s.hand_out() || any;
    s.check_workers();
    if (seconds_since(last_ping) > s.o.heartbeat_s) {
      last_ping = Clock::now();
      for (std::size_t k = 1; k < s.workers.size(); ++k)
        if (s.workers[k].alive) send_int(0, static_cast<int>(k), kTagPing);
    }
    if (any)
      backoff.reset();
    else
      backoff.wait();
  }
  s.roll_call();
  const int c = code();
  const int lost = lost_ranks();
  for (int k = 1; k < s.mpi.size(); ++k) send_stop(c, lost, k);
}

int run_master(Session& mpi, const FarmOptions& o, Compute local,
               const std::function<int(Farm&)>& client) {
  Farm farm(mpi, o, std::move(local));
  std::atomic<bool> finished{false};
  int code = 1;
  std::exception_ptr error;
  std::thread t([&] {
    try {
      code = client(farm);
    } catch (...) {
      error = std::current_exception();
      code = 1;
    }
    finished = true;
  });
  farm.serve([&] { return finished.load(); }, [&] { return code; });
  t.join();
  mpi.set_lost_ranks(farm.lost_ranks());
  if (error) std::rethrow_exception(error);
  return code;
}

// ---- ranks 1..N-1 ----

namespace {

// A worker rank's compute threads and what they share with its main thread (the only one that
// calls MPI).
struct WorkerPool {
  struct Finished {
    std::uint64_t id;
    std::optional<std::string> result;
    std::string error;  // compute threw
  };
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::pair<std::uint64_t, std::string>> todo;
  std::vector<Finished> done;
  bool closing = false;
  std::atomic<bool> cancel{false};  // set when the rank leaves: runs that can stop early do

  void compute_loop(const Compute& compute) {
    for (;;) {
      std::pair<std::uint64_t, std::string> task;
      {
        std::unique_lock<std::mutex> l(m);
        cv.wait(l, [&] { return closing || !todo.empty(); });
        if (closing) return;
        task = std::move(todo.front());
        todo.pop_front();
      }
      Finished f{task.first, std::nullopt, {}};
      try {
        f.result = compute(task.second, cancel);
      } catch (const std::exception& e) {
        f.error = e.what();
      }
      std::lock_guard<std::mutex> g(m);
      done.push_back(std::move(f));
    }
  }
  void add(std::uint64_t id, std::string task) {
    {
      std::lock_guard<std::mutex> g(m);
      todo.emplace_back(id, std::move(task));
    }
    cv.notify_one();
  }
  std::vector<Finished> take_done() {
    std::vector<Finished> out;
    std::lock_guard<std::mutex> g(m);
    out.swap(done);
    return out;
  }
  void close() {
    cancel = true;
    {
      std::lock_guard<std::mutex> g(m);
      closing = true;
    }
    cv.notify_all();
  }
};

// The worker's side of the protocol, on its main thread.
struct WorkerLink {
  const Session& mpi;
  WorkerPool& pool;
  const KillHook kill{};
  std::size_t received = 0;
  int assigned = 0;  // tasks on this rank not yet reported
  int lost = 0;      // ranks rank 0 lost, as its stop says
  bool awaiting = false;
  Clock::time_point last_sent = Clock::now(), last_master = Clock::now();

  void send_empty(int tag) {
    const char empty = 0;
    MPI_Send(&empty, 0, MPI_BYTE, 0, tag, MPI_COMM_WORLD);
    last_sent = Clock::now();
  }
  // Every waiting message from rank 0: tasks go to the pool. Returns false when the rank must
  // leave (code and message set).
  bool receive(bool& any, int& code, std::string& message) {
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) return true;
      any = true;
      last_master = Clock::now();
      if (st.MPI_TAG == kTagAssign) {
        std::uint64_t id = 0;
        std::string task;
        const bool ok = split_id(receive_bytes(0, kTagAssign), id, task);
        awaiting = false;
        kill.check(mpi.rank(), ++received);
        if (!ok) {
          message = "rank " + std::to_string(mpi.rank()) + ": a truncated task from rank 0";
          code = 1;
          return false;
        }
        ++assigned;
        pool.add(id, std::move(task));
      } else if (st.MPI_TAG == kTagStop) {
        int stop[2] = {1, 0};
        MPI_Recv(stop, 2, MPI_INT, 0, kTagStop, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        code = stop[0];
        lost = stop[1];
        return false;
      } else {
        int value = 0;
        MPI_Recv(&value, 1, MPI_INT, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
      }
    }
  }
  // The results of finished tasks to rank 0. False (code 1, message) when a compute threw.
  bool report(bool& any, int& code, std::string& message) {
    for (WorkerPool::Finished& f : pool.take_done()) {
      --assigned;
      if (!f.error.empty()) {
        message = f.error;
        code = 1;
        return false;
      }
      if (!f.result) continue;  // cancelled
      send_bytes(with_id(f.id, *f.result), 0, kTagResult);
      last_sent = Clock::now();
      any = true;
    }
    return true;
  }
};

}  // namespace

int serve_tasks(Session& mpi, const FarmOptions& o, const Compute& compute, std::string& message) {
  const int jobs = std::max(1, o.jobs);
  WorkerPool pool;
  Threads threads(jobs, [&](int) { pool.compute_loop(compute); });
  WorkerLink link{mpi, pool};
  Backoff backoff;
  int code = 0;
  for (;;) {
    if (o.stop_workers && o.stop_workers->load()) {
      code = 1;
      break;
    }
    if (!link.awaiting && link.assigned < jobs) {
      link.send_empty(kTagRequest);
      link.awaiting = true;
    }
    bool any = false;
    if (!link.receive(any, code, message) || !link.report(any, code, message)) break;
    if (seconds_since(link.last_sent) > o.heartbeat_s) link.send_empty(kTagHeartbeat);
    if (seconds_since(link.last_master) > o.timeout_s) {
      message = "rank " + std::to_string(mpi.rank()) + ": no word from rank 0 for " +
                std::to_string(static_cast<int>(o.timeout_s)) + " s; giving up";
      code = 1;
      break;
    }
    if (any)
      backoff.reset();
    else
      backoff.wait();
  }
  pool.close();
  threads.join();
  mpi.set_lost_ranks(link.lost);
  return code;
}

}  // namespace parallel
