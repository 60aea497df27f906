#include "study/sweep_mpi.h"

#include "parallel/mpi_c.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

namespace dist {
namespace {

// Message tags. Workers only ever talk to rank 0 and rank 0 to each worker.
constexpr int kTagRequest = 1;    // worker -> master: a thread is idle, send a run
constexpr int kTagResult = 2;     // worker -> master: a finished run (index + row)
constexpr int kTagHeartbeat = 3;  // worker -> master: alive
constexpr int kTagAssign = 10;    // master -> worker: run index (int64)
constexpr int kTagStop = 11;      // master -> worker: exit code (int); no more runs
constexpr int kTagPing = 12;      // master -> worker: alive

using wire::Backoff;
using wire::Clock;
using wire::put;
using wire::Reader;
using wire::seconds_since;
using wire::send_int;

// ---- rows on the wire: every cell bit for bit ----
std::string encode(std::int64_t index, const io::Row& row) {
  std::string b;
  put(b, &index, sizeof index);
  const auto n = static_cast<std::uint32_t>(row.size());
  put(b, &n, sizeof n);
  for (const io::Cell& c : row) {
    const auto t = static_cast<std::uint8_t>(c.index());
    put(b, &t, 1);
    if (const double* d = std::get_if<double>(&c)) {
      put(b, d, sizeof *d);
    } else if (const std::int64_t* i = std::get_if<std::int64_t>(&c)) {
      put(b, i, sizeof *i);
    } else {
      const std::string& s = std::get<std::string>(c);
      const auto len = static_cast<std::uint32_t>(s.size());
      put(b, &len, sizeof len);
      b += s;
    }
  }
  return b;
}
io::Row decode(const std::string& b, std::int64_t& index) {
  Reader r{b};
  r.get(&index, sizeof index);
  std::uint32_t n = 0;
  r.get(&n, sizeof n);
  io::Row row;
  for (std::uint32_t k = 0; k < n; ++k) {
    std::uint8_t t = 0;
    r.get(&t, 1);
    if (t == 0) {
      double d;
      r.get(&d, sizeof d);
      row.emplace_back(d);
    } else if (t == 1) {
      std::int64_t i;
      r.get(&i, sizeof i);
      row.emplace_back(i);
    } else if (t == 2) {
      std::uint32_t len = 0;
      r.get(&len, sizeof len);
      std::string s(len, '\0');
      if (len) r.get(s.data(), len);
      row.emplace_back(std::move(s));
    } else {
      throw std::runtime_error("bad cell type in result message");
    }
  }
  if (r.at != b.size()) throw std::runtime_error("trailing bytes in result message");
  return row;
}

std::string receive_bytes(const MPI_Status& st) {
  return wire::receive_bytes(st.MPI_SOURCE, st.MPI_TAG);
}

// ICEDEM_MPI_TEST_KILL (dist/mpi_common.h): a worker kills itself on its count-th run, rank 0
// once count rows are written.
using wire::KillHook;

// ---- rank 0 ----
struct WorkerState {
  bool alive = true;
  bool waiting = false;  // has asked for a run that it has not got yet
  Clock::time_point last_heard = Clock::now();
  std::vector<std::size_t> in_flight;  // run indices
};

class Master {
 public:
  Master(const Session& mpi, const MpiSweepOptions& o, MpiSweepResult& result)
      : mpi_(mpi), o_(o), result_(result) {}

  void execute(const cal::Sweep& s, const std::vector<const cal::RunPoint*>& pending,
               cal::SweepSink& sink) {
    s_ = &s;
    for (const cal::RunPoint* r : pending) queue_.push_back(r);
    got_.assign(s.runs.size(), 0);
    std::size_t remaining = pending.size();
    std::vector<WorkerState> workers(static_cast<std::size_t>(mpi_.size()));
    int local = o_.master_jobs < 0 ? o_.jobs : o_.master_jobs;
    if (mpi_.size() == 1) local = std::max(local, 1);  // nobody else to compute
    std::atomic<bool> cancel_local{false};

    // The master's own compute threads pull from the same queue.
    std::vector<std::thread> pool;
    for (int t = 0; t < local && !pending.empty(); ++t)
      pool.emplace_back([&] {
        dem::Hooks hooks;
        hooks.cancel = &cancel_local;
        hooks.progress_interval_s = 0.2;
        hooks.progress = [&](const dem::Progress&) {
          if (sink.stopped()) cancel_local = true;
        };
        for (;;) {
          const cal::RunPoint* r = nullptr;
          {
            std::unique_lock<std::mutex> l(m_);
            cv_.wait(l, [&] { return closing_ || !queue_.empty(); });
            if (closing_) return;
            r = queue_.front();
            queue_.pop_front();
          }
          sink.running(+1);
          const std::optional<io::Row> row = cal::run_sweep_point(s, *r, hooks);
          sink.running(-1);
          if (!row) {  // cancelled: only when stopping
            std::lock_guard<std::mutex> g(m_);
            queue_.push_front(r);
            continue;
          }
          deliver(s, *r, *row, sink);
        }
      });

    // The pool is joined however the loop ends (a malformed message throws).
    struct Joiner {
      Master& m;
      std::atomic<bool>& cancel;
      std::vector<std::thread>& pool;
      ~Joiner() {
        if (pool.empty() || !pool.front().joinable()) return;
        cancel = true;
        {
          std::lock_guard<std::mutex> g(m.m_);
          m.closing_ = true;
        }
        m.cv_.notify_all();
        for (std::thread& t : pool) t.join();
      }
    } joiner{*this, cancel_local, pool};

    const KillHook kill;
    Backoff backoff;
    auto last_ping = Clock::now();
    while (!sink.stopped()) {
      std::size_t delivered = 0;
      {
        std::lock_guard<std::mutex> g(m_);
        delivered = delivered_;
        remaining = pending.size() - delivered_;
      }
      kill.check(0, delivered);
      if (remaining == 0) break;
      bool any = false;
      // Drain every waiting message before judging silence: a master busy writing the table
      // must not take the heartbeats still queued for a dead worker's.
      for (;;) {
        int flag = 0;
        MPI_Status st;
        MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
        if (!flag) break;
        any = true;
        const std::string bytes = receive_bytes(st);
        WorkerState& w = workers[static_cast<std::size_t>(st.MPI_SOURCE)];
        w.last_heard = Clock::now();
        if (!w.alive) {
          w.alive = true;
          log("rank " + std::to_string(st.MPI_SOURCE) + " answered again; using it again");
        }
        if (st.MPI_TAG == kTagRequest) {
          w.waiting = true;
        } else if (st.MPI_TAG == kTagResult) {
          std::int64_t index = -1;
          io::Row row;
          try {
            row = decode(bytes, index);
          } catch (const std::exception& e) {
            throw std::runtime_error("rank " + std::to_string(st.MPI_SOURCE) + ": " + e.what());
          }
          if (index < 0 || static_cast<std::size_t>(index) >= s.runs.size())
            throw std::runtime_error("rank " + std::to_string(st.MPI_SOURCE) +
                                     " sent a result for run " + std::to_string(index) +
                                     ", which is not a run of this sweep");
          if (row.empty() || !std::holds_alternative<std::int64_t>(row[0]) ||
              std::get<std::int64_t>(row[0]) != index)
            throw std::runtime_error("rank " + std::to_string(st.MPI_SOURCE) +
                                     " sent a malformed row for run " + std::to_string(index));
          const auto i = static_cast<std::size_t>(index);
          const auto it = std::find(w.in_flight.begin(), w.in_flight.end(), i);
          if (it != w.in_flight.end()) {
            w.in_flight.erase(it);
            sink.running(-1);
          }
          deliver(s, s.runs[i], row, sink);
        }
        // kTagHeartbeat: last_heard is all it carries.
      }

      // Hand runs to the workers that asked.
      for (std::size_t k = 1; k < workers.size(); ++k) {
        WorkerState& w = workers[k];
        if (!w.alive || !w.waiting) continue;
        const cal::RunPoint* r = nullptr;
        {
          std::lock_guard<std::mutex> g(m_);
          if (queue_.empty()) break;
          r = queue_.front();
          queue_.pop_front();
        }
        const std::int64_t index = static_cast<std::int64_t>(r->index);
        if (MPI_Send(&index, 1, MPI_INT64_T, static_cast<int>(k), kTagAssign, MPI_COMM_WORLD) !=
            MPI_SUCCESS) {
          std::lock_guard<std::mutex> g(m_);
          queue_.push_front(r);
          presume_dead(k, w, "cannot send to it", sink);
          continue;
        }
        w.waiting = false;
        w.in_flight.push_back(r->index);
        sink.running(+1);
      }

      // Silent workers are presumed dead; their runs go back to the front of the queue.
      for (std::size_t k = 1; k < workers.size(); ++k) {
        WorkerState& w = workers[k];
        if (w.alive && seconds_since(w.last_heard) > o_.timeout_s)
          presume_dead(k, w,
                       "silent for " + std::to_string(static_cast<int>(o_.timeout_s)) + " s",
                       sink);
      }
      const bool anyone = local > 0 || std::any_of(workers.begin() + 1, workers.end(),
                                                    [](const WorkerState& w) { return w.alive; });
      if (!anyone) {
        lost_all_ = true;
        break;
      }

      if (seconds_since(last_ping) > o_.heartbeat_s) {
        last_ping = Clock::now();
        for (std::size_t k = 1; k < workers.size(); ++k)
          if (workers[k].alive) send_int(0, static_cast<int>(k), kTagPing);
      }
      if (any)
        backoff.reset();
      else
        backoff.wait();
    }

    if (sink.stopped() || lost_all_) cancel_local = true;
    {
      std::lock_guard<std::mutex> g(m_);
      closing_ = true;
    }
    cv_.notify_all();
    for (std::thread& t : pool) t.join();
  }

  bool lost_all() const { return lost_all_; }

 private:
  void log(const std::string& line) const {
    if (o_.log) o_.log(line);
  }

  void deliver(const cal::Sweep& s, const cal::RunPoint& r, const io::Row& row,
               cal::SweepSink& sink) {
    {
      std::lock_guard<std::mutex> g(m_);
      if (got_[r.index]) return;  // a second copy (a worker presumed dead came back)
      got_[r.index] = 1;
      // A run taken back from a dead worker may still sit in the queue: drop it.
      const auto it = std::find(queue_.begin(), queue_.end(), &s.runs[r.index]);
      if (it != queue_.end()) queue_.erase(it);
    }
    sink.finished(r, row);
    std::lock_guard<std::mutex> g(m_);
    ++delivered_;
  }

  void presume_dead(std::size_t k, WorkerState& w, const std::string& why, cal::SweepSink& sink) {
    w.alive = false;
    w.waiting = false;
    std::string runs;
    {
      std::lock_guard<std::mutex> g(m_);
      for (auto it = w.in_flight.rbegin(); it != w.in_flight.rend(); ++it) {
        if (got_[*it]) continue;
        queue_.push_front(&s_->runs[*it]);
        runs = std::to_string(*it) + (runs.empty() ? "" : ", ") + runs;
        ++result_.reassigned;
      }
    }
    for (std::size_t n = 0; n < w.in_flight.size(); ++n) sink.running(-1);
    w.in_flight.clear();
    cv_.notify_all();
    log("rank " + std::to_string(k) + " presumed dead (" + why + ")" +
        (runs.empty() ? "" : "; its runs " + runs + " go to other ranks"));
  }

 private:
  const cal::Sweep* s_ = nullptr;
  const Session& mpi_;
  const MpiSweepOptions& o_;
  MpiSweepResult& result_;
  std::mutex m_;
  std::condition_variable cv_;
  std::deque<const cal::RunPoint*> queue_;
  std::vector<char> got_;
  std::size_t delivered_ = 0;
  bool closing_ = false;
  bool lost_all_ = false;
};

// ---- ranks 1..N-1 ----
int work(const Session& mpi, const cal::Sweep& s, const MpiSweepOptions& o, std::string& message) {
  std::atomic<bool> cancel_runs{false};
  WorkerLoop w{.jobs = o.jobs, .heartbeat_s = o.heartbeat_s, .timeout_s = o.timeout_s,
               .tags = {kTagRequest, kTagHeartbeat, kTagAssign, kTagStop}};
  w.stop_rank = o.cancel;
  w.cancel_computes = &cancel_runs;
  w.receive = [&](std::uint64_t& id, std::string&, std::string& error) {
    std::int64_t index = -1;
    MPI_Recv(&index, 1, MPI_INT64_T, 0, kTagAssign, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (index < 0 || static_cast<std::size_t>(index) >= s.runs.size()) {
      error = "rank 0 assigned run " + std::to_string(index) + ", not a run of this sweep";
      return false;
    }
    id = static_cast<std::uint64_t>(index);
    return true;
  };
  w.compute = [&](std::uint64_t id, const std::string&) -> std::optional<std::string> {
    dem::Hooks hooks;
    hooks.cancel = &cancel_runs;
    const std::optional<io::Row> row = cal::run_sweep_point(s, s.runs[id], hooks);
    if (!row) return std::nullopt;  // cancelled
    return encode(static_cast<std::int64_t>(id), *row);
  };
  w.send = [](std::uint64_t, const std::string& b) {
    MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, 0, kTagResult, MPI_COMM_WORLD);
  };
  return serve_assignments(mpi, w, message);
}

}  // namespace

MpiSweepResult run_sweep_mpi(const Session& mpi, int load_code, const std::string& load_message,
                             const cal::Sweep& s, const std::string& out,
                             const MpiSweepOptions& o) {
  MpiSweepResult result;
  const bool master = mpi.rank() == 0;

  // 1. The start-up agreement on the sweep file (collective, the last one).
  result.exit_code = agree(mpi, load_code, load_message, load_code == 0 ? s.fingerprint : "",
                           "the sweep file", "sweep and base files", result.message);
  if (result.exit_code != 0) return result;

  // 2. Point to point from here on.
  if (!master) {
    result.exit_code = work(mpi, s, o, result.message);
    return result;
  }
  Master m(mpi, o, result);
  cal::SweepOptions so;
  so.restart = o.restart;
  so.progress = o.progress;
  so.cancel = o.cancel;
  so.executor = [&](const cal::Sweep& sw, const std::vector<const cal::RunPoint*>& pending,
                    cal::SweepSink& sink) { m.execute(sw, pending, sink); };
  const auto stop_all = [&](int code) {
    for (int k = 1; k < mpi.size(); ++k) wire::send_stop(code, k, kTagStop);
  };
  try {
    result.summary = cal::run_sweep(s, out, so);
  } catch (const io::TableMismatch& e) {
    stop_all(2);
    result.exit_code = 2;
    result.message = out + ": " + e.what();
    return result;
  } catch (const std::exception& e) {
    stop_all(1);
    result.exit_code = 1;
    result.message = std::string("sweep: ") + e.what();
    return result;
  }
  const bool ok = result.summary.complete && !result.summary.cancelled;
  stop_all(ok ? 0 : 1);
  if (m.lost_all()) {
    result.exit_code = 1;
    result.message = "sweep: every worker rank is gone and rank 0 has no compute threads "
                     "(--master-jobs 0); run the same command again to resume";
  }
  return result;
}

}  // namespace dist
