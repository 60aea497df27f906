#include "calibrate/forward_mpi.h"

#include "parallel/mpi_c.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

namespace dist {

using wire::Backoff;
using wire::Clock;
using wire::seconds_since;

namespace {

// Message tags (apart from the sweep's, though the two never share a job).
constexpr int kTagRequest = 21;    // worker -> rank 0: a thread is idle, send a task
constexpr int kTagResult = 22;     // worker -> rank 0: task id (uint64) + result bytes
constexpr int kTagHeartbeat = 23;  // worker -> rank 0: alive
constexpr int kTagAssign = 30;     // rank 0 -> worker: task id (uint64) + task bytes
constexpr int kTagStop = 31;       // rank 0 -> worker: exit code (int); no more tasks
constexpr int kTagPing = 32;       // rank 0 -> worker: alive

}  // namespace

// ---- rank 0 ----

struct Farm::State {
  struct Batch {
    const Done* done = nullptr;
    std::size_t left = 0;  // tasks not yet delivered (or failed)
    std::string error;     // set when the farm could not run them
    std::condition_variable cv;
  };
  struct Task {
    std::string payload;
    Batch* batch = nullptr;
    std::size_t slot = 0;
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

  std::mutex m;  // guards what follows but `workers` (the main thread's alone)
  std::condition_variable work_cv;        // rank 0's compute threads wait here
  std::map<std::uint64_t, Task> tasks;    // not yet delivered, queued or in flight
  std::deque<std::uint64_t> queue;        // waiting for a compute slot, in hand-out order
  std::uint64_t next_id = 0;              // ids never repeat, so a late result is recognised
  bool closing = false;
  std::size_t reassigned = 0;

  std::vector<Worker> workers;  // index = rank; [0] unused
  std::vector<std::thread> pool;

  State(const Session& s, FarmOptions opt, Compute c)
      : mpi(s), o(std::move(opt)), local(std::move(c)), workers(static_cast<std::size_t>(s.size())) {}

  void log(const std::string& line) const {
    if (o.log) o.log(line);
  }

  // The first copy of a task's result wins; a second one (a worker presumed dead came back) is
  // dropped. done runs outside the lock; the batch is released only after it.
  void deliver(std::uint64_t id, const std::string& result) {
    Batch* b = nullptr;
    std::size_t slot = 0;
    {
      std::lock_guard<std::mutex> g(m);
      const auto it = tasks.find(id);
      if (it == tasks.end()) return;
      b = it->second.batch;
      slot = it->second.slot;
      tasks.erase(it);
      // A task taken back from a dead worker may still sit in the queue: drop it.
      const auto q = std::find(queue.begin(), queue.end(), id);
      if (q != queue.end()) queue.erase(q);
    }
    (*b->done)(slot, result);
    std::lock_guard<std::mutex> g(m);
    if (--b->left == 0) b->cv.notify_all();
  }

  // Every task not yet delivered fails (nobody left to run it). Tasks being delivered right now
  // were already taken out of `tasks` and release their batch themselves.
  void fail_all(const std::string& why) {
    std::lock_guard<std::mutex> g(m);
    for (auto& [id, t] : tasks) {
      t.batch->error = why;
      if (--t.batch->left == 0) t.batch->cv.notify_all();
    }
    tasks.clear();
    queue.clear();
  }

  void presume_dead(std::size_t k, const std::string& why) {
    Worker& w = workers[k];
    w.alive = false;
    w.waiting = false;
    std::string ids;
    {
      std::lock_guard<std::mutex> g(m);
      for (auto it = w.in_flight.rbegin(); it != w.in_flight.rend(); ++it) {
        if (!tasks.count(*it)) continue;  // delivered meanwhile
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

  void compute_loop() {
    for (;;) {
      std::uint64_t id = 0;
      std::string payload;
      {
        std::unique_lock<std::mutex> l(m);
        work_cv.wait(l, [&] { return closing || !queue.empty(); });
        if (closing) return;
        id = queue.front();
        queue.pop_front();
        payload = tasks.at(id).payload;
      }
      deliver(id, local(payload));
    }
  }
};

Farm::Farm(const Session& mpi, FarmOptions o, Compute local)
    : st_(std::make_unique<State>(mpi, std::move(o), std::move(local))) {
  int n = std::max(0, st_->o.master_jobs);
  if (mpi.size() == 1) n = std::max(n, 1);  // nobody else to compute
  for (int t = 0; t < n; ++t) st_->pool.emplace_back([this] { st_->compute_loop(); });
}

Farm::~Farm() {
  {
    std::lock_guard<std::mutex> g(st_->m);
    st_->closing = true;
  }
  st_->work_cv.notify_all();
  for (std::thread& t : st_->pool) t.join();
}

std::size_t Farm::reassigned() const {
  std::lock_guard<std::mutex> g(st_->m);
  return st_->reassigned;
}

void Farm::run(const std::vector<std::string>& tasks, const Done& done) {
  if (tasks.empty()) return;
  State& s = *st_;
  State::Batch b;
  b.done = &done;
  b.left = tasks.size();
  {
    std::lock_guard<std::mutex> g(s.m);
    for (std::size_t i = 0; i < tasks.size(); ++i) {
      const std::uint64_t id = s.next_id++;
      s.tasks[id] = State::Task{tasks[i], &b, i};
      s.queue.push_back(id);
    }
  }
  s.work_cv.notify_all();
  std::unique_lock<std::mutex> l(s.m);
  b.cv.wait(l, [&] { return b.left == 0; });
  if (!b.error.empty()) throw std::runtime_error(b.error);
}

void Farm::serve(const std::function<bool()>& finished, const std::function<int()>& code) {
  State& s = *st_;
  Backoff backoff;
  auto last_ping = Clock::now();
  const int local_threads = static_cast<int>(s.pool.size());
  for (;;) {
    bool any = false;
    // Drain every waiting message before judging silence: a rank 0 busy writing the journal
    // must not take the heartbeats still queued for a dead worker's.
    for (;;) {
      int flag = 0;
      MPI_Status st;
      MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
      if (!flag) break;
      any = true;
      const std::string bytes = wire::receive_bytes(st.MPI_SOURCE, st.MPI_TAG);
      const auto k = static_cast<std::size_t>(st.MPI_SOURCE);
      if (k == 0 || k >= s.workers.size()) continue;
      State::Worker& w = s.workers[k];
      w.last_heard = Clock::now();
      if (!w.alive) {
        w.alive = true;
        s.log("rank " + std::to_string(k) + " answered again; using it again");
      }
      if (st.MPI_TAG == kTagRequest) {
        w.waiting = true;
      } else if (st.MPI_TAG == kTagResult) {
        if (bytes.size() < sizeof(std::uint64_t)) {
          s.log("rank " + std::to_string(k) + " sent a truncated result; ignored");
          continue;
        }
        std::uint64_t id = 0;
        std::memcpy(&id, bytes.data(), sizeof id);
        const auto it = std::find(w.in_flight.begin(), w.in_flight.end(), id);
        if (it != w.in_flight.end()) w.in_flight.erase(it);
        s.deliver(id, bytes.substr(sizeof id));
      }
      // kTagHeartbeat: last_heard is all it carries.
    }
    if (finished()) break;

    // Hand tasks to the workers that asked, in queue order.
    for (std::size_t k = 1; k < s.workers.size(); ++k) {
      State::Worker& w = s.workers[k];
      if (!w.alive || !w.waiting) continue;
      std::uint64_t id = 0;
      std::string msg;
      {
        std::lock_guard<std::mutex> g(s.m);
        if (s.queue.empty()) break;
        id = s.queue.front();
        s.queue.pop_front();
        wire::put_value(msg, id);
        msg += s.tasks.at(id).payload;
      }
      if (MPI_Send(msg.data(), static_cast<int>(msg.size()), MPI_BYTE, static_cast<int>(k),
                   kTagAssign, MPI_COMM_WORLD) != MPI_SUCCESS) {
        {
          std::lock_guard<std::mutex> g(s.m);
          s.queue.push_front(id);
        }
        s.presume_dead(k, "cannot send to it");
        continue;
      }
      w.waiting = false;
      w.in_flight.push_back(id);
      any = true;
    }

    // Silent workers are presumed dead; their tasks go back to the front of the queue.
    for (std::size_t k = 1; k < s.workers.size(); ++k)
      if (s.workers[k].alive && seconds_since(s.workers[k].last_heard) > s.o.timeout_s)
        s.presume_dead(k, "silent for " + std::to_string(static_cast<int>(s.o.timeout_s)) + " s");
    const bool anyone =
        local_threads > 0 || std::any_of(s.workers.begin() + 1, s.workers.end(),
                                         [](const State::Worker& w) { return w.alive; });
    if (!anyone)
      s.fail_all("every worker rank is gone and rank 0 has no compute threads (--master-jobs 0)");

    if (seconds_since(last_ping) > s.o.heartbeat_s) {
      last_ping = Clock::now();
      for (std::size_t k = 1; k < s.workers.size(); ++k)
        if (s.workers[k].alive) wire::send_int(0, static_cast<int>(k), kTagPing);
    }
    if (any)
      backoff.reset();
    else
      backoff.wait();
  }
  const int c = code();
  for (int k = 1; k < s.mpi.size(); ++k) wire::send_stop(c, k, kTagStop);
}

int run_master(const Session& mpi, const FarmOptions& o, Farm::Compute local,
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
  if (error) std::rethrow_exception(error);
  return code;
}

// ---- ranks 1..N-1 ----

int serve_tasks(const Session& mpi, const FarmOptions& o, const Farm::Compute& compute,
                std::string& message) {
  WorkerLoop w{.jobs = o.jobs, .heartbeat_s = o.heartbeat_s, .timeout_s = o.timeout_s,
               .tags = {kTagRequest, kTagHeartbeat, kTagAssign, kTagStop}};
  w.receive = [&](std::uint64_t& id, std::string& task, std::string& error) {
    const std::string bytes = wire::receive_bytes(0, kTagAssign);
    if (bytes.size() < sizeof id) {
      error = "rank " + std::to_string(mpi.rank()) + ": a truncated task from rank 0";
      return false;
    }
    std::memcpy(&id, bytes.data(), sizeof id);
    task = bytes.substr(sizeof id);
    return true;
  };
  // A forward run cannot be interrupted: the threads finish the run they are in (a worker
  // told to stop has none, since rank 0 stops the workers only when every batch is done).
  w.compute = [&](std::uint64_t, const std::string& task) { return std::optional<std::string>(compute(task)); };
  w.send = [](std::uint64_t id, const std::string& result) {
    std::string b;
    wire::put_value(b, id);
    b += result;
    wire::send_bytes(b, 0, kTagResult);
  };
  return serve_assignments(mpi, w, message);
}

// ---- scene runs on the wire ----

std::string encode(const cal::SceneTask& t) {
  std::string b;
  wire::put_value(b, t.point.sigma_n_MPa);
  wire::put_value(b, t.point.sigma_s_MPa);
  wire::put_value(b, t.point.mu_b);
  wire::put_value(b, static_cast<std::uint8_t>(t.compression));
  wire::put_value(b, static_cast<std::int32_t>(t.replica));
  return b;
}

cal::SceneTask decode_task(const std::string& b) {
  wire::Reader r{b};
  cal::SceneTask t;
  t.point.sigma_n_MPa = r.value<double>();
  t.point.sigma_s_MPa = r.value<double>();
  t.point.mu_b = r.value<double>();
  t.compression = r.value<std::uint8_t>() != 0;
  t.replica = r.value<std::int32_t>();
  r.end();
  return t;
}

std::string encode(const cal::SceneRun& s) {
  std::string b;
  wire::put_value(b, static_cast<std::int32_t>(s.status));
  wire::put_string(b, s.message);
  wire::put_string(b, s.warning);  // a flagged peak must reject the point on rank 0 too
  wire::put_value(b, s.peak_stress_MPa);
  wire::put_value(b, static_cast<std::int32_t>(s.broken_tension));
  wire::put_value(b, static_cast<std::int32_t>(s.broken_shear));
  wire::put_value(b, s.wall_s);
  return b;
}

cal::SceneRun decode_run(const std::string& b) {
  wire::Reader r{b};
  cal::SceneRun s;
  const auto status = r.value<std::int32_t>();
  if (status < 0 || status > static_cast<std::int32_t>(dem::Status::Cancelled))
    throw std::runtime_error("bad status " + std::to_string(status));
  s.status = static_cast<dem::Status>(status);
  s.message = r.string();
  s.warning = r.string();
  s.peak_stress_MPa = r.value<double>();
  s.broken_tension = r.value<std::int32_t>();
  s.broken_shear = r.value<std::int32_t>();
  s.wall_s = r.value<double>();
  r.end();
  return s;
}

Farm::Compute scene_compute(const cal::DemForward& forward) {
  return [&forward](const std::string& task) {
    cal::SceneTask t;
    try {
      t = decode_task(task);
    } catch (const std::exception& e) {
      cal::SceneRun bad;
      bad.message = std::string("a malformed task message: ") + e.what();
      return encode(bad);
    }
    return encode(forward.run_task(t));
  };
}

cal::BatchExecutor mpi_executor(Farm& farm, const cal::DemForward& forward) {
  return [&farm, &forward](const std::vector<cal::Point>& points, bool need_c, bool need_f, int,
                           const cal::PointDone& done) {
    const std::size_t n = points.size();
    std::vector<std::vector<cal::SceneTask>> tasks(n);
    std::vector<std::vector<cal::SceneRun>> runs(n);
    std::vector<std::size_t> left(n);
    std::vector<std::pair<std::size_t, std::size_t>> where;  // farm task -> (point, its task)
    std::vector<std::string> payloads;
    for (std::size_t i = 0; i < n; ++i) {
      tasks[i] = forward.tasks(points[i], need_c, need_f);
      runs[i].resize(tasks[i].size());
      left[i] = tasks[i].size();
      for (std::size_t j = 0; j < tasks[i].size(); ++j) {
        where.emplace_back(i, j);
        payloads.push_back(encode(tasks[i][j]));
      }
    }
    // The point's strengths exactly as forward(p) makes them; its time as if its two scenes
    // had run side by side (as the threaded forward runs them).
    auto finish = [&](std::size_t i) {
      double wc = 0, wf = 0;
      for (std::size_t j = 0; j < tasks[i].size(); ++j)
        (tasks[i][j].compression ? wc : wf) += runs[i][j].wall_s;
      done(i, forward.combine(tasks[i], runs[i], need_c, need_f), std::max(wc, wf));
    };
    for (std::size_t i = 0; i < n; ++i)
      if (left[i] == 0) finish(i);
    std::mutex m;
    farm.run(payloads, [&](std::size_t t, const std::string& result) {
      const auto [i, j] = where[t];
      cal::SceneRun r;
      try {
        r = decode_run(result);
      } catch (const std::exception& e) {
        r = cal::SceneRun{};
        r.message = std::string("a malformed result message: ") + e.what();
      }
      bool ready = false;
      {
        std::lock_guard<std::mutex> g(m);
        runs[i][j] = std::move(r);
        ready = --left[i] == 0;
      }
      if (ready) finish(i);
    });
  };
}

}  // namespace dist
