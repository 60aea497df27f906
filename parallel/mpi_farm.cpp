#include "parallel/mpi_farm.h"

#include "parallel/mpi_c.h"
#include <signal.h>

#include <algorithm>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

namespace dist {

bool launched_by_mpi() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE",
                        "MPI_LOCALNRANKS", "MV2_COMM_WORLD_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

Session::Session(int* argc, char*** argv) {
  int provided = 0;
  MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided);
  if (provided < MPI_THREAD_FUNNELED) {
    MPI_Finalize();
    throw std::runtime_error("the MPI library does not support threads (MPI_THREAD_FUNNELED)");
  }
  // Errors are return codes, not aborts: a send to a dead rank must not take the master down.
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Session::~Session() {
  MPI_Finalize();
}

namespace {
void broadcast_string(std::string& s) {
  long n = static_cast<long>(s.size());
  MPI_Bcast(&n, 1, MPI_LONG, 0, MPI_COMM_WORLD);
  s.resize(static_cast<std::size_t>(n));
  if (n) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, 0, MPI_COMM_WORLD);
}
}  // namespace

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

int serve_assignments(const Session& mpi, const WorkerLoop& w, std::string& message) {
  using wire::Clock;
  using wire::seconds_since;
  const int jobs = std::max(1, w.jobs);
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::pair<std::uint64_t, std::string>> todo;
  std::vector<std::pair<std::uint64_t, std::optional<std::string>>> done;
  bool closing = false;

  std::vector<std::thread> pool;
  for (int t = 0; t < jobs; ++t)
    pool.emplace_back([&] {
      for (;;) {
        std::pair<std::uint64_t, std::string> task;
        {
          std::unique_lock<std::mutex> l(m);
          cv.wait(l, [&] { return closing || !todo.empty(); });
          if (closing) return;
          task = std::move(todo.front());
          todo.pop_front();
        }
        std::optional<std::string> result = w.compute(task.first, task.second);
        std::lock_guard<std::mutex> g(m);
        done.emplace_back(task.first, std::move(result));
      }
    });

  const wire::KillHook kill;
  std::size_t received = 0;
  int assigned = 0;  // tasks on this rank not yet reported
  bool awaiting = false;
  int code = 0;
  auto last_sent = Clock::now(), last_master = Clock::now();
  wire::Backoff backoff;
  const char empty = 0;
  for (bool stop = false; !stop;) {
    if (w.stop_rank && w.stop_rank->load()) {
      code = 1;
      break;
    }
    if (!awaiting && assigned < jobs) {
      MPI_Send(&empty, 0, MPI_BYTE, 0, w.tags.request, MPI_COMM_WORLD);
      awaiting = true;
      last_sent = Clock::now();
    }
    bool any = false;
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(0, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      any = true;
      last_master = Clock::now();
      if (st.MPI_TAG == w.tags.assign) {
        std::uint64_t id = 0;
        std::string task, error;
        const bool ok = w.receive(id, task, error);
        awaiting = false;
        ++received;
        kill.check(mpi.rank(), received);
        if (!ok) {
          message = error;
          code = 1;
          stop = true;
          break;
        }
        ++assigned;
        {
          std::lock_guard<std::mutex> g(m);
          todo.emplace_back(id, std::move(task));
        }
        cv.notify_one();
      } else {
        int value = 0;
        MPI_Recv(&value, 1, MPI_INT, 0, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
        if (st.MPI_TAG == w.tags.stop) {
          code = value;
          stop = true;
          break;
        }
      }
    }
    if (stop) break;
    std::vector<std::pair<std::uint64_t, std::optional<std::string>>> finished;
    {
      std::lock_guard<std::mutex> g(m);
      finished.swap(done);
    }
    for (auto& [id, result] : finished) {
      --assigned;
      if (!result) continue;
      w.send(id, *result);
      last_sent = Clock::now();
      any = true;
    }
    if (seconds_since(last_sent) > w.heartbeat_s) {
      MPI_Send(&empty, 0, MPI_BYTE, 0, w.tags.heartbeat, MPI_COMM_WORLD);
      last_sent = Clock::now();
    }
    if (seconds_since(last_master) > w.timeout_s) {
      message = "rank " + std::to_string(mpi.rank()) + ": no word from rank 0 for " +
                std::to_string(static_cast<int>(w.timeout_s)) + " s; giving up";
      code = 1;
      break;
    }
    if (any)
      backoff.reset();
    else
      backoff.wait();
  }
  if (w.cancel_computes) *w.cancel_computes = true;
  {
    std::lock_guard<std::mutex> g(m);
    closing = true;
  }
  cv.notify_all();
  for (std::thread& t : pool) t.join();
  return code;
}

namespace wire {

void Backoff::wait() {
  std::this_thread::sleep_for(std::chrono::microseconds(us_));
  us_ = std::min(us_ * 2, 20000);
}

std::string receive_bytes(int source, int tag) {
  MPI_Status st;
  MPI_Probe(source, tag, MPI_COMM_WORLD, &st);  // already probed: returns at once
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  std::string b(static_cast<std::size_t>(std::max(count, 0)), '\0');
  MPI_Recv(b.data(), count, MPI_BYTE, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return b;
}

void send_bytes(const std::string& b, int to, int tag) {
  MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, to, tag, MPI_COMM_WORLD);
}

void send_int(int value, int to, int tag) {
  MPI_Send(&value, 1, MPI_INT, to, tag, MPI_COMM_WORLD);
}

void send_stop(int code, int to, int tag) {
  // The buffer must outlive the send, which is never waited for (it may even outlive
  // MPI_Finalize towards a dead rank): static, one value for every rank.
  static int stop_code;
  stop_code = code;
  MPI_Request req;
  if (MPI_Isend(&stop_code, 1, MPI_INT, to, tag, MPI_COMM_WORLD, &req) == MPI_SUCCESS)
    MPI_Request_free(&req);
}

KillHook::KillHook() {
  if (const char* e = std::getenv("ICEDEM_MPI_TEST_KILL")) {
    unsigned long c = 0;
    if (std::sscanf(e, "%d:%lu", &rank, &c) == 2) count = c;
    else rank = -1;
  }
}

void KillHook::check(int me, std::size_t n) const {
  if (me == rank && n >= count) ::raise(SIGKILL);
}

}  // namespace wire
}  // namespace dist
