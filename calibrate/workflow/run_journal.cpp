#include "calibrate/workflow/run_journal.h"

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal.h"
#include "calibrate/workflow/journal_check.h"

namespace cal {

namespace {

using io::Column;
constexpr const char* kGroup = "runs";

const char* kind_name(RunKind k) {
  return k == RunKind::Point ? "invert run journal" : "validate run journal";
}

// With the confined scene (invert rows with a confined strength) its strength, standard error and
// CV follow sigma_f_cv; a journal without it keeps its layout.
std::vector<Column> point_columns(bool confined) {
  std::vector<Column> c = {{"sigma_n_MPa", Column::Type::Float64, "MPa"},
                           {"sigma_s_MPa", Column::Type::Float64, "MPa"},
                           {"mu_b", Column::Type::Float64, ""},
                           {"need_c", Column::Type::Int64, ""},
                           {"need_f", Column::Type::Int64, ""},
                           {"ok", Column::Type::Int64, ""},
                           {"sigma_c_MPa", Column::Type::Float64, "MPa"},
                           {"sigma_f_MPa", Column::Type::Float64, "MPa"},
                           {"realizations", Column::Type::Int64, ""},
                           {"sigma_c_sem_MPa", Column::Type::Float64, "MPa"},
                           {"sigma_f_sem_MPa", Column::Type::Float64, "MPa"},
                           {"sigma_c_cv", Column::Type::Float64, ""},
                           {"sigma_f_cv", Column::Type::Float64, ""}};
  if (confined)
    for (const Column& k : {Column{"sigma_confined_MPa", Column::Type::Float64, "MPa"},
                            Column{"sigma_confined_sem_MPa", Column::Type::Float64, "MPa"},
                            Column{"sigma_confined_cv", Column::Type::Float64, ""}})
      c.push_back(k);
  c.push_back({"wall_s", Column::Type::Float64, "s"});
  c.push_back({"message", Column::Type::String, ""});
  return c;
}

// The scene run's resolved configuration (`config`) is the key, and `icedem run` input for a
// person who wants to rerun a row.
std::vector<Column> scene_columns() {
  return {{"scene", Column::Type::String, ""},
          {"status", Column::Type::Int64, ""},
          {"peak_stress_MPa", Column::Type::Float64, "MPa"},
          {"realizations", Column::Type::Int64, ""},
          {"peak_stress_sem_MPa", Column::Type::Float64, "MPa"},
          {"peak_stress_cv", Column::Type::Float64, ""},
          {"broken_tension", Column::Type::Int64, ""},
          {"broken_shear", Column::Type::Int64, ""},
          {"wall_s", Column::Type::Float64, "s"},
          {"message", Column::Type::String, ""},
          {"warning", Column::Type::String, ""},
          {"config", Column::Type::String, ""}};
}

io::TableSpec spec(RunKind kind, const std::string& problem, bool confined) {
  io::TableSpec s;
  s.kind = kind_name(kind);
  s.group = kGroup;
  s.fingerprint = fingerprint_of(problem);
  s.texts = {{"problem", problem}};
  s.columns = kind == RunKind::Point ? point_columns(confined) : scene_columns();
  return s;
}

// An Int64 cell as the file holds it: its double (io::cell_number) may not convert back, as
// 2^63 - 1 rounds to 2^63, beyond any long long.
std::int64_t int_cell(const io::Row& r, std::size_t column) {
  return std::get<std::int64_t>(r[column]);
}

// A count of broken bonds is read back into an int: it must fit one (realizations are a
// CellRange::Count, which does).
void check_int(const io::TableFile& t, RunKind kind, std::size_t row, const char* column) {
  const std::int64_t v = int_cell(t.row(row), t.column_index(column));
  if (v > std::numeric_limits<int>::max())
    refuse_cell(
        t, kind_name(kind), row, column,
        std::to_string(v) + " is larger than " + std::to_string(std::numeric_limits<int>::max()));
}

// The cells a row of each kind may hold; the checks across cells follow.
void check_point_rows(const io::TableFile& t, bool confined) {
  using R = CellRange;
  std::vector<CellRule> rules = {{"sigma_n_MPa", R::Positive},
                                 {"sigma_s_MPa", R::Positive},
                                 {"mu_b", R::NonNegative},
                                 {"need_c", R::Flag},
                                 {"need_f", R::Flag},
                                 {"ok", R::Flag},
                                 {"sigma_c_MPa", R::FiniteOrNaN},
                                 {"sigma_f_MPa", R::FiniteOrNaN},
                                 {"realizations", R::Count},
                                 {"sigma_c_sem_MPa", R::FiniteOrNaN},
                                 {"sigma_f_sem_MPa", R::FiniteOrNaN},
                                 {"sigma_c_cv", R::FiniteOrNaN},
                                 {"sigma_f_cv", R::FiniteOrNaN},
                                 {"wall_s", R::NonNegative}};
  if (confined)
    for (const char* k : {"sigma_confined_MPa", "sigma_confined_sem_MPa", "sigma_confined_cv"})
      rules.push_back({k, R::FiniteOrNaN});
  const std::size_t i_ok = t.column_index("ok");
  check_cells(t, kind_name(RunKind::Point), rules, "", [&](std::size_t k) {
    const io::Row& r = t.row(k);
    if (io::cell_number(r[i_ok]) != 1) return;
    // An accepted run measured every strength it was asked for.
    for (const char* test : {"c", "f"}) {
      const std::string strength = std::string("sigma_") + test + "_MPa";
      const double v = io::cell_number(r[t.column_index(strength)]);
      if (io::cell_number(r[t.column_index(std::string("need_") + test)]) == 1 &&
          !(v > 0 && v < INFINITY))
        refuse_cell(t, kind_name(RunKind::Point), k, strength,
                    "an accepted run (ok = 1) without this strength > 0");
    }
  });
}

void check_scene_rows(const io::TableFile& t) {
  using R = CellRange;
  const std::vector<CellRule> rules = {{"status", R::Index},
                                       {"peak_stress_MPa", R::FiniteOrNaN},
                                       {"realizations", R::Count},
                                       {"peak_stress_sem_MPa", R::FiniteOrNaN},
                                       {"peak_stress_cv", R::FiniteOrNaN},
                                       {"broken_tension", R::NonNegative},
                                       {"broken_shear", R::NonNegative},
                                       {"wall_s", R::NonNegative}};
  const char* what = kind_name(RunKind::Scene);
  const std::size_t i_status = t.column_index("status"), i_scene = t.column_index("scene");
  const std::size_t i_peak = t.column_index("peak_stress_MPa");
  const std::size_t i_config = t.column_index("config");
  check_cells(t, what, rules, "", [&](std::size_t k) {
    for (const char* count : {"broken_tension", "broken_shear"})
      check_int(t, RunKind::Scene, k, count);
    const io::Row& r = t.row(k);
    const std::string& scene = std::get<std::string>(r[i_scene]);
    if (scene != scene_name(SceneKind::Compression) && scene != scene_name(SceneKind::Bending))
      refuse_cell(t, what, k, "scene", "'" + scene + "' is not compression or bending");
    const std::int64_t status = int_cell(r, i_status);
    if (status > static_cast<std::int64_t>(dem::Status::Cancelled))
      refuse_cell(t, what, k, "status",
                  std::to_string(status) + " is not a run status (0 to " +
                      std::to_string(static_cast<int>(dem::Status::Cancelled)) + ")");
    if (status == static_cast<std::int64_t>(dem::Status::Ok) &&
        !std::isfinite(io::cell_number(r[i_peak])))
      refuse_cell(t, what, k, "peak_stress_MPa", "a completed run (status 0) without a peak");
    if (std::get<std::string>(r[i_config]).empty())
      refuse_cell(t, what, k, "config", "an empty run configuration");
  });
}

using Key = std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, bool, bool>;

std::optional<Key> key_of(const Point& p, bool need_c, bool need_f) {
  // A point the journal could not read back (non-finite) runs unjournaled.
  if (!std::isfinite(p.sigma_n_MPa) || !std::isfinite(p.sigma_s_MPa) || !std::isfinite(p.mu_b))
    return std::nullopt;
  return std::tuple{std::bit_cast<std::uint64_t>(p.sigma_n_MPa),
                    std::bit_cast<std::uint64_t>(p.sigma_s_MPa),
                    std::bit_cast<std::uint64_t>(p.mu_b), need_c, need_f};
}

}  // namespace

RunJournal::RunJournal(const std::string& path, RunKind kind, const std::string& problem,
                       bool restart, bool confined)
    : kind_(kind),
      confined_(kind == RunKind::Point && confined),
      lock_(path, std::string(kind == RunKind::Point ? "an " : "a ") + kind_name(kind)),
      table_(io::TableFile::open_or_create(path, spec(kind, problem, confined_), restart)) {
  if (kind_ == RunKind::Point)
    check_point_rows(table_, confined_);
  else
    check_scene_rows(table_);
  resumed_ = table_.rows();
  load();
}

void RunJournal::load() {
  for (std::size_t k = 0; k < table_.rows(); ++k) {
    const io::Row& r = table_.row(k);
    auto d = [&](const char* name) { return io::cell_number(r[table_.column_index(name)]); };
    auto text = [&](const char* name) {
      return std::get<std::string>(r[table_.column_index(name)]);
    };
    if (kind_ == RunKind::Point) {
      PointRun run;
      Strengths& s = run.strengths;
      s.ok = d("ok") == 1;
      s.message = text("message");
      s.sigma_c_MPa = d("sigma_c_MPa"), s.sigma_f_MPa = d("sigma_f_MPa");
      s.realizations = static_cast<int>(d("realizations"));
      s.sigma_c_sem_MPa = d("sigma_c_sem_MPa"), s.sigma_f_sem_MPa = d("sigma_f_sem_MPa");
      s.sigma_c_cv = d("sigma_c_cv"), s.sigma_f_cv = d("sigma_f_cv");
      if (confined_) {
        s.sigma_confined_MPa = d("sigma_confined_MPa");
        s.sigma_confined_sem_MPa = d("sigma_confined_sem_MPa");
        s.sigma_confined_cv = d("sigma_confined_cv");
      }
      run.wall_s = d("wall_s");
      const Point p{d("sigma_n_MPa"), d("sigma_s_MPa"), d("mu_b")};
      points_.emplace(*key_of(p, d("need_c") == 1, d("need_f") == 1), std::move(run));
    } else {
      SceneRun s;
      s.status = static_cast<dem::Status>(static_cast<int>(d("status")));
      s.message = text("message"), s.warning = text("warning");
      s.peak_stress_MPa = d("peak_stress_MPa");
      s.realizations = static_cast<int>(d("realizations"));
      s.peak_stress_sem_MPa = d("peak_stress_sem_MPa"), s.peak_stress_cv = d("peak_stress_cv");
      s.broken_tension = static_cast<int>(d("broken_tension"));
      s.broken_shear = static_cast<int>(d("broken_shear"));
      s.wall_s = d("wall_s");
      scenes_.emplace(text("config"), std::move(s));
    }
  }
}

std::size_t RunJournal::rows() const {
  std::lock_guard lock(mutex_);
  return table_.rows();
}

int RunJournal::reused() const {
  std::lock_guard lock(mutex_);
  return reused_;
}

int RunJournal::ran() const {
  std::lock_guard lock(mutex_);
  return ran_;
}

void RunJournal::check_written() const {
  std::lock_guard lock(mutex_);
  if (!write_error_.empty()) throw std::runtime_error(write_error_);
}

std::optional<RunJournal::PointRun> RunJournal::find_point(const PointKey& key) {
  std::lock_guard lock(mutex_);
  const auto it = points_.find(key);
  if (it == points_.end()) return std::nullopt;
  ++reused_;
  return it->second;
}

void RunJournal::append_point(const PointKey& key, const Point& p, const Strengths& s,
                              double wall_s) {
  io::Row r;
  r.emplace_back(p.sigma_n_MPa);
  r.emplace_back(p.sigma_s_MPa);
  r.emplace_back(p.mu_b);
  r.emplace_back(static_cast<std::int64_t>(std::get<3>(key)));
  r.emplace_back(static_cast<std::int64_t>(std::get<4>(key)));
  r.emplace_back(static_cast<std::int64_t>(s.ok));
  r.emplace_back(s.sigma_c_MPa);
  r.emplace_back(s.sigma_f_MPa);
  r.emplace_back(static_cast<std::int64_t>(s.realizations));
  r.emplace_back(s.sigma_c_sem_MPa);
  r.emplace_back(s.sigma_f_sem_MPa);
  r.emplace_back(s.sigma_c_cv);
  r.emplace_back(s.sigma_f_cv);
  if (confined_) {
    r.emplace_back(s.sigma_confined_MPa);
    r.emplace_back(s.sigma_confined_sem_MPa);
    r.emplace_back(s.sigma_confined_cv);
  }
  r.emplace_back(wall_s);
  r.emplace_back(s.message);
  std::lock_guard lock(mutex_);
  ++ran_;
  points_.emplace(key, PointRun{s, wall_s});
  try {
    table_.append(r);
  } catch (const std::exception& e) {
    if (write_error_.empty()) write_error_ = e.what();
  }
}

BatchExecutor RunJournal::executor(BatchExecutor inner) {
  return [this, inner = std::move(inner)](const std::vector<Point>& points, bool need_c,
                                          bool need_f, int threads, const PointDone& done) {
    std::vector<Point> rest;
    std::vector<std::size_t> where;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const auto key = key_of(points[i], need_c, need_f);
      if (const auto hit = key ? find_point(*key) : std::nullopt)
        done(i, hit->strengths, hit->wall_s);
      else
        rest.push_back(points[i]), where.push_back(i);
    }
    if (rest.empty()) return;
    inner(rest, need_c, need_f, threads, [&](std::size_t j, const Strengths& s, double wall_s) {
      if (const auto key = key_of(rest[j], need_c, need_f)) append_point(*key, rest[j], s, wall_s);
      done(where[j], s, wall_s);
    });
    check_written();
  };
}

SceneRun RunJournal::run_scene(const DemForward& forward, SceneKind scene, const Point& p,
                               const SceneEdit& edit) {
  std::string key;
  try {
    key = io::to_toml(forward.config(scene, p, edit));
  } catch (const std::exception&) {
    return forward.run_scene(scene, p, edit);  // refused before it starts: nothing to keep
  }
  {
    std::lock_guard lock(mutex_);
    if (const auto it = scenes_.find(key); it != scenes_.end()) {
      ++reused_;
      return it->second;
    }
  }
  const SceneRun s = forward.run_scene(scene, p, edit);
  io::Row r;
  r.emplace_back(std::string(scene_name(scene)));
  r.emplace_back(static_cast<std::int64_t>(s.status));
  r.emplace_back(s.peak_stress_MPa);
  r.emplace_back(static_cast<std::int64_t>(s.realizations));
  r.emplace_back(s.peak_stress_sem_MPa);
  r.emplace_back(s.peak_stress_cv);
  r.emplace_back(static_cast<std::int64_t>(s.broken_tension));
  r.emplace_back(static_cast<std::int64_t>(s.broken_shear));
  r.emplace_back(s.wall_s);
  r.emplace_back(s.message);
  r.emplace_back(s.warning);
  r.emplace_back(key);
  std::lock_guard lock(mutex_);
  ++ran_;
  scenes_.emplace(std::move(key), s);
  try {
    table_.append(r);
  } catch (const std::exception& e) {
    if (write_error_.empty()) write_error_ = e.what();
  }
  return s;
}

SceneRunner RunJournal::runner() {
  return [this](const DemForward& forward, SceneKind scene, const Point& p, const SceneEdit& edit) {
    return run_scene(forward, scene, p, edit);
  };
}

std::string invert_problem(const CalibrationConfig& c, const DemForward& forward,
                           const std::vector<MeasuredPair>& pairs, const InvertOptions& o,
                           bool posterior) {
  // The tabulated parameter follows c's constraint (written in to_toml(c)).
  std::string s = "# invert\n" + forward.resolved_text() + "\n# calibration\n" + to_toml(c);
  s += "\n# options\nfixed_value " + round_trip(o.fixed_value) + "\nrange " + round_trip(o.lower) +
       " " + round_trip(o.upper) + "\ntable_points " + std::to_string(o.table_points) +
       "\nreference_sigma_n " + round_trip(o.reference_sigma_n) + "\ncheck " +
       std::to_string(o.check) + "\npolish " + std::to_string(o.polish) + "\nrel_tolerance " +
       round_trip(o.rel_tolerance) + "\nsigma_n_bounds " + round_trip(o.sigma_n_lower) + " " +
       round_trip(o.sigma_n_upper) + "\nposterior " + (posterior ? "true" : "false") +
       "\n# pairs\n";
  for (const MeasuredPair& p : pairs)
    s += p.id + "," + round_trip(p.sigma_c_MPa) + "," + round_trip(p.sigma_f_MPa) +
         (p.confined() ? "," + round_trip(p.sigma_confined_MPa) : std::string()) + "\n";
  return s;
}

std::string validate_problem(const CalibrationConfig& c, const DemForward& forward,
                             long long seed_offset) {
  return "# validate\n" + forward.resolved_text() + "\n# calibration\n" + to_toml(c) +
         "\n# fresh seeds\nseed_offset " + std::to_string(seed_offset) + "\n";
}

std::string journal_opened_line(const RunJournal& j) {
  return j.resumed() > 0 ? "journal " + j.path() + ": resuming, " + std::to_string(j.resumed()) +
                               " finished runs"
                         : "journal " + j.path() + ": new";
}

std::string journal_summary_line(const RunJournal& j) {
  return "journal " + j.path() + ": " + std::to_string(j.reused()) + " runs reused, " +
         std::to_string(j.ran()) + " run (" + std::to_string(j.rows()) + " in the journal)";
}

}  // namespace cal
