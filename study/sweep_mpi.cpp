#include "study/sweep_mpi.h"

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace study {
namespace {

using parallel::wire::put_value;
using parallel::wire::Reader;

// ---- rows on the wire: every cell bit for bit ----
std::string encode(std::int64_t index, const io::Row& row) {
  std::string b;
  put_value(b, index);
  put_value(b, static_cast<std::uint32_t>(row.size()));
  for (const io::Cell& c : row) {
    put_value(b, static_cast<std::uint8_t>(c.index()));
    if (const double* d = std::get_if<double>(&c))
      put_value(b, *d);
    else if (const std::int64_t* i = std::get_if<std::int64_t>(&c))
      put_value(b, *i);
    else
      parallel::wire::put_string(b, std::get<std::string>(c));
  }
  return b;
}

io::Row decode(const std::string& b, std::int64_t& index) {
  Reader r{b};
  index = r.value<std::int64_t>();
  const auto n = r.value<std::uint32_t>();
  io::Row row;
  for (std::uint32_t k = 0; k < n; ++k) {
    const auto t = r.value<std::uint8_t>();
    if (t == 0)
      row.emplace_back(r.value<double>());
    else if (t == 1)
      row.emplace_back(r.value<std::int64_t>());
    else if (t == 2)
      row.emplace_back(r.string());
    else
      throw std::runtime_error("bad cell type in result message");
  }
  r.end();
  return row;
}

std::int64_t task_index(const std::string& task) {
  Reader r{task};
  const auto index = r.value<std::int64_t>();
  r.end();
  return index;
}

}  // namespace

parallel::Compute sweep_compute(const Sweep& s, RunPacking packing) {
  return [&s, packing](const std::string& task,
                       const std::atomic<bool>& cancel) -> std::optional<std::string> {
    const std::int64_t index = task_index(task);
    if (index < 0 || static_cast<std::size_t>(index) >= s.runs.size())
      throw std::runtime_error("rank 0 assigned run " + std::to_string(index) +
                               ", not a run of this sweep");
    dem::Hooks hooks;
    hooks.cancel = &cancel;
    const RunPoint& r = s.runs[static_cast<std::size_t>(index)];
    if (packing) hooks.packing = packing(r);
    const std::optional<io::Row> row = run_sweep_point(s, r, hooks);
    if (!row) return std::nullopt;  // cancelled
    return encode(index, *row);
  };
}

SweepExecutor farm_executor(parallel::Farm& farm) {
  return [&farm](const Sweep&, const std::vector<const RunPoint*>& pending, SweepSink& sink) {
    parallel::Farm::Batch b;
    for (const RunPoint* r : pending) {
      std::string task;
      put_value(task, static_cast<std::int64_t>(r->index));
      b.tasks.push_back(std::move(task));
    }
    b.done = [&](std::size_t i, const std::string& result) {
      std::int64_t index = -1;
      const io::Row row = decode(result, index);
      if (index != static_cast<std::int64_t>(pending[i]->index) || row.empty() ||
          !std::holds_alternative<std::int64_t>(row[0]) || std::get<std::int64_t>(row[0]) != index)
        throw std::runtime_error("a malformed row for run " + std::to_string(pending[i]->index));
      sink.finished(*pending[i], row);
    };
    b.stopped = sink.stopped;
    b.running = sink.running;
    farm.run(b);
  };
}

}  // namespace study
