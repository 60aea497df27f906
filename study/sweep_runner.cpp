#include "study/sweep_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <mutex>

#include "dem/simulate.h"
#include "io/output_lock.h"
#include "io/result_fields.h"
#include "parallel/thread_pool.h"

namespace study {
namespace {

using io::Column;
using Type = io::Column::Type;

Type column_type(io::FieldType t) {
  switch (t) {
    case io::FieldType::Float:
      return Type::Float64;
    case io::FieldType::Int:
      return Type::Int64;
    case io::FieldType::Text:
      break;
    case io::FieldType::FloatArray:
      throw std::logic_error("a sweep column cannot hold an array");
  }
  return Type::String;
}

// The fixed columns after the axis columns, in order: the bond strengths of the point, then the
// sweep's fields of io/result_fields.h.
std::vector<Column> result_columns() {
  std::vector<Column> c = {{"sigma_n_b_MPa", Type::Float64, "MPa"},
                           {"sigma_s_b_MPa", Type::Float64, "MPa"},
                           {"mu_b", Type::Float64, ""}};
  for (const io::SweepColumn& s : io::sweep_result_columns())
    c.push_back({std::string(s.name), column_type(s.field->access.type),
                 std::string(io::unit_name(s.field->unit))});
  return c;
}

Type axis_type(const Axis& a) {
  const auto all = [&](auto pred) { return std::all_of(a.values.begin(), a.values.end(), pred); };
  if (all([](const AxisValue& v) { return std::holds_alternative<std::int64_t>(v); }))
    return Type::Int64;
  if (all([](const AxisValue& v) {
        return std::holds_alternative<std::int64_t>(v) || std::holds_alternative<double>(v);
      }))
    return Type::Float64;
  return Type::String;
}

io::Cell axis_cell(const Axis& a, const AxisValue& v) {
  switch (axis_type(a)) {
    case Type::Int64:
      return std::get<std::int64_t>(v);
    case Type::Float64:
      return std::holds_alternative<double>(v) ? std::get<double>(v)
                                               : static_cast<double>(std::get<std::int64_t>(v));
    case Type::String:
      break;
  }
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  return to_text(v);
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? sep : "") + v[i];
  return s;
}

// Rewrites the table at `path` with `rows`, atomically: a sorted copy is written beside it and
// renamed over it, so a crash leaves the unsorted table or the sorted one.
void rewrite(const io::TableFile& table, const std::vector<io::Row>& rows) {
  const std::string tmp = table.path() + ".sorted";
  io::TableFile sorted = io::TableFile::create(tmp, table.spec());
  sorted.append_many(rows);
  std::error_code ec;
  std::filesystem::rename(tmp, table.path(), ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw std::runtime_error("cannot replace " + table.path() + ": " + ec.message());
  }
}

}  // namespace

const std::vector<std::string>& nondeterministic_columns() {
  static const std::vector<std::string> c = {"wall_s"};
  return c;
}

io::TableSpec sweep_table_spec(const Sweep& s) {
  io::TableSpec spec;
  spec.kind = kSweepTableKind;
  spec.fingerprint = s.fingerprint;
  spec.columns = {
      {"index", Type::Int64, ""}, {"point", Type::Int64, ""}, {"scene", Type::String, ""}};
  std::vector<std::string> keys;
  for (const Axis& a : s.axes) {
    spec.columns.push_back({a.key, axis_type(a), key_unit(a.key)});
    keys.push_back(a.key);
  }
  for (const Column& c : result_columns()) spec.columns.push_back(c);
  spec.attributes = {{"name", s.name},
                     {"sweep_file", s.file},
                     {"scenes", join(s.scenes, "\n")},
                     {"axes", join(keys, "\n")},
                     {"runs", std::to_string(s.runs.size())}};
  spec.texts["sweep_toml"] = s.text;
  for (std::size_t k = 0; k < s.scenes.size(); ++k)
    spec.texts["base_" + s.scenes[k] + "_toml"] = io::to_toml(s.base[k]);
  return spec;
}

io::Row sweep_row(const Sweep& s, const RunPoint& r, const dem::Result& x) {
  io::Row row;
  row.emplace_back(static_cast<std::int64_t>(r.index));
  row.emplace_back(static_cast<std::int64_t>(r.point));
  row.emplace_back(s.scenes[r.scene]);
  for (std::size_t a = 0; a < s.axes.size(); ++a)
    row.push_back(axis_cell(s.axes[a], s.axes[a].values[r.choice[a]]));
  const dem::Material& m = r.config.material;
  // MPa at the edge: the table is read by people and plotting scripts.
  row.emplace_back(m.sigma_n / 1e6);
  row.emplace_back(m.sigma_s / 1e6);
  row.emplace_back(m.mu_b);
  for (const io::SweepColumn& c : io::sweep_result_columns())
    std::visit(
        [&](const auto& v) {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::vector<double>>)
            throw std::logic_error("a sweep column cannot hold an array");
          else
            row.emplace_back(v);
        },
        io::key_value(*c.field, x).value());
  return row;
}

std::optional<io::Row> run_sweep_point(const Sweep& s, const RunPoint& r, const dem::Hooks& hooks) {
  dem::Result res;
  bool threw = false;
  try {
    res = dem::simulate(r.config.scene, r.config.material, r.config.run, hooks);
  } catch (const std::exception& e) {
    res = dem::Result{};
    res.scene = s.scenes[r.scene];
    res.message = e.what();
    threw = true;
  }
  if (res.status == dem::Status::Cancelled) return std::nullopt;
  io::Row row = sweep_row(s, r, res);
  // index, point, scene, the axes, sigma_n_b, sigma_s_b, mu_b, then status.
  if (threw) row[3 + s.axes.size() + 3] = std::string("error");
  return row;
}

namespace {

// The rows already in the table: marks their runs done, counts them into `sum`, and returns the
// runs still to do in run order. A row that is not a run of `s` is a TableMismatch.
std::vector<const RunPoint*> resume(const io::TableFile& table, const Sweep& s,
                                    const std::string& out, std::vector<char>& done,
                                    SweepSummary& sum) {
  const std::size_t ci = table.column_index("index"), cs = table.column_index("scene"),
                    cst = table.column_index("status");
  for (std::size_t i = 0; i < table.rows(); ++i) {
    const io::Row& row = table.row(i);
    const std::int64_t k = std::get<std::int64_t>(row[ci]);
    if (k < 0 || static_cast<std::size_t>(k) >= s.runs.size() ||
        std::get<std::string>(row[cs]) != s.scenes[s.runs[k].scene])
      throw io::TableMismatch("table file " + out + " row " + std::to_string(i) + " (run " +
                              std::to_string(k) + ") is not a run of this sweep; pass --restart " +
                              "to discard it, or choose another output file");
    if (done[k]) continue;
    done[k] = 1;
    ++sum.resumed;
    if (std::get<std::string>(row[cst]) != "ok") ++sum.failed;
  }
  std::vector<const RunPoint*> pending;
  for (const RunPoint& r : s.runs)
    if (!done[r.index]) pending.push_back(&r);
  return pending;
}

// The default executor: the pending runs on o.jobs threads of this process. `stop` is the
// kernel's cancel flag; once the sink stops, the runs not yet started are skipped (a failed
// write stops the sink too).
void run_on_threads(const Sweep& s, const std::vector<const RunPoint*>& pending, SweepSink& sink,
                    const SweepOptions& o, std::atomic<bool>& stop) {
  const auto run = [&](std::size_t j) {
    if (sink.stopped()) return;
    dem::Hooks hooks;
    hooks.cancel = &stop;
    // The kernel polls only its own flag; the progress hook forwards an outside cancel to it.
    hooks.progress_interval_s = 0.2;
    hooks.progress = [&](const dem::Progress&) {
      if (o.cancel && o.cancel->load()) stop = true;
    };
    const RunPoint& r = *pending[j];
    if (o.packing) hooks.packing = o.packing(r);
    sink.running(+1);
    const std::optional<io::Row> row = run_sweep_point(s, r, hooks);
    sink.running(-1);
    if (row) sink.finished(r, *row);
  };
  parallel::for_each_index(pending.size(), parallel::threads_for(o.jobs, pending.size()), run);
}

// Whether every run has a row; if so the table is rewritten in run order, one row per run
// (independent of workers and interruptions), and the failed runs are listed in sum.failures.
void finish(io::TableFile& table, const Sweep& s, SweepSummary& sum) {
  const std::size_t ci = table.column_index("index"), cst = table.column_index("status");
  std::size_t unique = 0;
  std::vector<char> seen(s.runs.size(), 0);
  for (std::size_t i = 0; i < table.rows(); ++i) {
    const auto k = static_cast<std::size_t>(std::get<std::int64_t>(table.row(i)[ci]));
    if (!seen[k]) ++unique;
    seen[k] = 1;
  }
  sum.complete = unique == s.runs.size();
  if (!sum.complete) return;
  std::vector<io::Row> rows(s.runs.size());
  std::fill(seen.begin(), seen.end(), 0);
  bool in_order = table.rows() == s.runs.size();
  for (std::size_t i = 0; i < table.rows(); ++i) {
    const auto k = static_cast<std::size_t>(std::get<std::int64_t>(table.row(i)[ci]));
    if (k != i) in_order = false;
    if (seen[k]) continue;
    seen[k] = 1;
    rows[k] = table.row(i);
  }
  if (!in_order) rewrite(table, rows);
  for (const io::Row& row : rows) {
    const std::string& status = std::get<std::string>(row[cst]);
    if (status == "ok") continue;
    const RunPoint& r = s.runs[static_cast<std::size_t>(std::get<std::int64_t>(row[ci]))];
    std::string line = "run " + std::to_string(r.index) + " (" + s.scenes[r.scene];
    for (std::size_t a = 0; a < s.axes.size(); ++a)
      line += ", " + s.axes[a].key + " = " + to_text(s.axes[a].values[r.choice[a]]);
    line += "): " + status;
    const std::string& msg = std::get<std::string>(row[table.column_index("message")]);
    if (!msg.empty()) line += ": " + msg;
    sum.failures.push_back(line);
  }
}

}  // namespace

SweepSummary run_sweep(const Sweep& s, const std::string& out, const SweepOptions& o) {
  using Clock = std::chrono::steady_clock;
  const auto start = Clock::now();
  const auto elapsed = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };

  const io::OutputLock one_writer(out, "a sweep table");
  io::TableFile table = io::TableFile::open_or_create(out, sweep_table_spec(s), o.restart);
  std::error_code ec;
  std::filesystem::remove(out + ".sorted", ec);  // left by a crash during the final rewrite

  const std::size_t cst = table.column_index("status");
  std::vector<char> done(s.runs.size(), 0);
  SweepSummary sum;
  sum.total = s.runs.size();
  const std::vector<const RunPoint*> pending = resume(table, s, out, done, sum);

  std::mutex lock;
  std::atomic<bool> stop{false};
  std::exception_ptr write_error;
  std::vector<char> delivered(s.runs.size(), 0);
  SweepProgress p;
  p.total = s.runs.size();
  p.done = p.resumed = sum.resumed;
  p.failed = sum.failed;
  if (o.progress) o.progress(p);

  const auto cancelled = [&] { return o.cancel && o.cancel->load(); };
  SweepSink sink;
  sink.running = [&](int delta) {
    std::lock_guard<std::mutex> g(lock);
    p.running = static_cast<std::size_t>(static_cast<long>(p.running) + delta);
  };
  sink.stopped = [&] { return stop.load() || cancelled(); };
  sink.finished = [&](const RunPoint& r, const io::Row& row) {
    std::lock_guard<std::mutex> g(lock);
    if (write_error) return false;
    if (r.index >= s.runs.size() || done[r.index] || delivered[r.index]) return true;  // twice
    try {
      table.append(row);
    } catch (...) {
      write_error = std::current_exception();
      stop = true;
      return false;
    }
    delivered[r.index] = 1;
    ++sum.ran;
    ++p.done;
    const std::string status = std::get<std::string>(row[cst]);
    if (status != "ok") ++p.failed;
    p.elapsed_s = elapsed();
    p.eta_s = p.elapsed_s / static_cast<double>(sum.ran) * static_cast<double>(p.total - p.done);
    p.last = &r;
    p.last_status = status;
    if (o.progress) o.progress(p);
    return true;
  };

  if (o.executor)
    o.executor(s, pending, sink);
  else
    run_on_threads(s, pending, sink, o, stop);
  if (write_error) std::rethrow_exception(write_error);

  sum.cancelled = cancelled();
  sum.failed = p.failed;
  finish(table, s, sum);
  sum.wall_s = elapsed();
  return sum;
}

SweepSummary run_sweep_table(const Sweep& s, const std::string& out, const SweepOptions& options) {
  try {
    return run_sweep(s, out, options);
  } catch (const io::TableMismatch& e) {
    throw io::TableMismatch(out + ": " + e.what());
  } catch (const io::OutputBusy& e) {
    throw io::OutputBusy(std::string("sweep: --out ") + e.what());
  }
}

io::Json sweep_summary_json(const Sweep& s, const SweepSummary& sum, const std::string& out) {
  io::Json j;
  j.add("sweep", s.name)
      .add("runs", static_cast<long long>(sum.total))
      .add("points", static_cast<long long>(s.points()))
      .add("scenes", s.scenes)
      .add("resumed", static_cast<long long>(sum.resumed))
      .add("ran", static_cast<long long>(sum.ran))
      .add("failed", static_cast<long long>(sum.failed))
      .add("complete", sum.complete)
      .add("wall_s", sum.wall_s)
      .add("out", out)
      .add("fingerprint", s.fingerprint)
      .add("failures", sum.failures);
  return j;
}

}  // namespace study
