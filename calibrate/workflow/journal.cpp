#include "calibrate/workflow/journal.h"

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "calibrate/workflow/calibration_config.h"
#include "calibrate/workflow/journal_check.h"
#include "io/file_seal.h"
#include "io/hdf5_file.h"
#include "io/schema.h"
#include "io/toml_text.h"

namespace cal {

namespace {

using io::Column;
constexpr const char* kKind = "calibration journal";
constexpr const char* kGroup = "journal";

}  // namespace

std::string fingerprint_of(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

io::TableSpec JournalFile::spec(const ParameterSpace& space, const Targets& targets,
                                const std::string& fingerprint,
                                std::map<std::string, std::string> texts) {
  io::TableSpec s;
  s.kind = kKind;
  s.group = kGroup;
  s.fingerprint = fingerprint;
  s.texts = std::move(texts);
  s.columns = {{"index", Column::Type::Int64, ""},
               {"phase", Column::Type::String, ""},
               {"sigma_n_MPa", Column::Type::Float64, "MPa"},
               {"sigma_s_MPa", Column::Type::Float64, "MPa"},
               {"mu_b", Column::Type::Float64, ""},
               {"alpha", Column::Type::Float64, ""}};
  for (const std::string& n : space.free_names())
    s.columns.push_back({"u_" + n, Column::Type::Float64, "unit box"});
  s.columns.push_back({"ok", Column::Type::Int64, ""});
  s.columns.push_back({"run_ok", Column::Type::Int64, ""});
  s.columns.push_back({"sigma_c_MPa", Column::Type::Float64, "MPa"});
  s.columns.push_back({"sigma_f_MPa", Column::Type::Float64, "MPa"});
  // An ensemble point's standard errors, so that a resumed calibration judges it by its noise
  // as the first run did (NaN for a single run).
  s.columns.push_back({"realizations", Column::Type::Int64, ""});
  s.columns.push_back({"sigma_c_sem_MPa", Column::Type::Float64, "MPa"});
  s.columns.push_back({"sigma_f_sem_MPa", Column::Type::Float64, "MPa"});
  s.columns.push_back({"sigma_c_cv", Column::Type::Float64, ""});
  s.columns.push_back({"sigma_f_cv", Column::Type::Float64, ""});
  // Only a problem with the confined target has its column: a two-target journal keeps its layout.
  if (targets.sigma_confined_MPa) {
    s.columns.push_back({"sigma_confined_MPa", Column::Type::Float64, "MPa"});
    s.columns.push_back({"sigma_confined_sem_MPa", Column::Type::Float64, "MPa"});
    s.columns.push_back({"sigma_confined_cv", Column::Type::Float64, ""});
  }
  for (const std::string& n : targets.names())
    s.columns.push_back({"r_" + n, Column::Type::Float64, "relative"});
  s.columns.push_back({"cost", Column::Type::Float64, ""});
  s.columns.push_back({"wall_s", Column::Type::Float64, "s"});
  s.columns.push_back({"elapsed_s", Column::Type::Float64, "s"});
  s.columns.push_back({"message", Column::Type::String, ""});
  return s;
}

JournalFile::JournalFile(const std::string& path, const ParameterSpace& space,
                         const Targets& targets, const std::string& fingerprint,
                         std::map<std::string, std::string> texts, bool restart)
    : lock_(path, "a calibration journal"),
      table_(io::TableFile::open_or_create(
          path, spec(space, targets, fingerprint, std::move(texts)), restart)),
      free_names_(space.free_names()),
      target_names_(targets.names()),
      confined_(targets.sigma_confined_MPa.has_value()) {
  check_journal_rows(table_, space);
}

std::size_t JournalFile::rows() const {
  std::lock_guard lock(mutex_);
  return table_.rows();
}

void JournalFile::set_phase(const std::string& phase) {
  std::lock_guard lock(mutex_);
  phase_ = phase;
}

void JournalFile::append(const Evaluation& e, double elapsed_s) {
  std::lock_guard lock(mutex_);
  io::Row r;
  r.emplace_back(static_cast<std::int64_t>(e.index));
  r.emplace_back(phase_);
  r.emplace_back(e.point.sigma_n_MPa);
  r.emplace_back(e.point.sigma_s_MPa);
  r.emplace_back(e.point.mu_b);
  r.emplace_back(e.point.alpha());
  for (std::size_t i = 0; i < free_names_.size(); ++i)
    r.emplace_back(i < e.unit.size() ? e.unit[i] : kNaN);
  r.emplace_back(static_cast<std::int64_t>(e.ok));
  r.emplace_back(static_cast<std::int64_t>(e.strengths.ok));
  r.emplace_back(e.strengths.sigma_c_MPa);
  r.emplace_back(e.strengths.sigma_f_MPa);
  r.emplace_back(static_cast<std::int64_t>(e.strengths.realizations));
  r.emplace_back(e.strengths.sigma_c_sem_MPa);
  r.emplace_back(e.strengths.sigma_f_sem_MPa);
  r.emplace_back(e.strengths.sigma_c_cv);
  r.emplace_back(e.strengths.sigma_f_cv);
  if (confined_) {
    r.emplace_back(e.strengths.sigma_confined_MPa);
    r.emplace_back(e.strengths.sigma_confined_sem_MPa);
    r.emplace_back(e.strengths.sigma_confined_cv);
  }
  for (std::size_t i = 0; i < target_names_.size(); ++i)
    r.emplace_back(e.ok && i < e.residuals.size() ? e.residuals[i] : kNaN);
  r.emplace_back(e.cost);
  r.emplace_back(e.wall_s);
  r.emplace_back(elapsed_s);
  r.emplace_back(e.strengths.message);
  table_.append(r);
}

std::vector<Evaluation> JournalFile::evaluations() const {
  std::lock_guard lock(mutex_);
  const std::size_t i_index = table_.column_index("index");
  const std::size_t i_sn = table_.column_index("sigma_n_MPa");
  const std::size_t i_ss = table_.column_index("sigma_s_MPa");
  const std::size_t i_mu = table_.column_index("mu_b");
  const std::size_t i_ok = table_.column_index("ok"), i_run = table_.column_index("run_ok");
  const std::size_t i_c = table_.column_index("sigma_c_MPa");
  const std::size_t i_f = table_.column_index("sigma_f_MPa");
  const std::size_t i_n = table_.column_index("realizations");
  const std::size_t i_c_sem = table_.column_index("sigma_c_sem_MPa");
  const std::size_t i_f_sem = table_.column_index("sigma_f_sem_MPa");
  const std::size_t i_c_cv = table_.column_index("sigma_c_cv");
  const std::size_t i_f_cv = table_.column_index("sigma_f_cv");
  const std::size_t i_cost = table_.column_index("cost"), i_wall = table_.column_index("wall_s");
  const std::size_t i_msg = table_.column_index("message");
  const std::size_t i_k = confined_ ? table_.column_index("sigma_confined_MPa") : 0;
  const std::size_t i_k_sem = confined_ ? table_.column_index("sigma_confined_sem_MPa") : 0;
  const std::size_t i_k_cv = confined_ ? table_.column_index("sigma_confined_cv") : 0;
  std::vector<std::size_t> i_u, i_r;
  for (const std::string& n : free_names_) i_u.push_back(table_.column_index("u_" + n));
  for (const std::string& n : target_names_) i_r.push_back(table_.column_index("r_" + n));

  std::vector<Evaluation> out;
  for (std::size_t k = 0; k < table_.rows(); ++k) {
    const io::Row& r = table_.row(k);
    Evaluation e;
    e.index = static_cast<int>(std::get<std::int64_t>(r[i_index]));
    e.point = {io::cell_number(r[i_sn]), io::cell_number(r[i_ss]), io::cell_number(r[i_mu])};
    for (std::size_t i : i_u) e.unit.push_back(io::cell_number(r[i]));
    e.ok = std::get<std::int64_t>(r[i_ok]) != 0;
    e.strengths.ok = std::get<std::int64_t>(r[i_run]) != 0;
    e.strengths.sigma_c_MPa = io::cell_number(r[i_c]);
    e.strengths.sigma_f_MPa = io::cell_number(r[i_f]);
    e.strengths.realizations = static_cast<int>(std::get<std::int64_t>(r[i_n]));
    e.strengths.sigma_c_sem_MPa = io::cell_number(r[i_c_sem]);
    e.strengths.sigma_f_sem_MPa = io::cell_number(r[i_f_sem]);
    e.strengths.sigma_c_cv = io::cell_number(r[i_c_cv]);
    e.strengths.sigma_f_cv = io::cell_number(r[i_f_cv]);
    if (confined_) {
      e.strengths.sigma_confined_MPa = io::cell_number(r[i_k]);
      e.strengths.sigma_confined_sem_MPa = io::cell_number(r[i_k_sem]);
      e.strengths.sigma_confined_cv = io::cell_number(r[i_k_cv]);
    }
    e.strengths.message = std::get<std::string>(r[i_msg]);
    if (e.ok)
      for (std::size_t i : i_r) e.residuals.push_back(io::cell_number(r[i]));
    e.cost = io::cell_number(r[i_cost]);
    e.wall_s = io::cell_number(r[i_wall]);
    out.push_back(std::move(e));
  }
  return out;
}

std::vector<std::string> JournalFile::phases() const {
  std::lock_guard lock(mutex_);
  return table_.column_strings("phase");
}

std::vector<double> JournalFile::elapsed() const {
  std::lock_guard lock(mutex_);
  return table_.column_doubles("elapsed_s");
}

void JournalFile::finish(const ResultRecord& result) {
  std::lock_guard lock(mutex_);
  const std::string path = table_.path();
  // The journal and /result go to a temporary in the same directory, then replace the file in
  // one rename: a reader (or a crash) sees the old journal or the finished file.
  const std::string tmp = path + ".result.tmp." + std::to_string(::getpid());
  try {
    io::TableFile t = io::TableFile::create(tmp, table_.spec());
    std::vector<io::Row> rows;
    for (std::size_t k = 0; k < table_.rows(); ++k) rows.push_back(table_.row(k));
    if (!rows.empty()) t.append_many(rows);
    {
      io::h5::Quiet quiet;
      io::h5::Handle file = io::h5::open_file(tmp, /*writable=*/true);
      io::h5::Handle g = io::h5::create_group(file, "result", /*ordered=*/true);
      for (const auto& [k, v] : result.attributes) io::h5::write_attr_str(g, k, v);
      for (const auto& [k, v] : result.texts) io::h5::write_string(g, k, v);
      for (const auto& [k, a] : result.arrays) {
        std::vector<hsize_t> dims(a.dims.begin(), a.dims.end());
        io::h5::write(g, k, a.values, dims);
      }
      g.close();
      file.close();
    }
    io::seal_file(tmp);  // /result changed the bytes the table's seal covers
    std::filesystem::rename(tmp, path);
  } catch (const std::exception& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("cannot write the calibration result to " + path + ": " + e.what());
  }
}

std::map<std::string, std::string> read_result_texts(const std::string& path) {
  io::h5::Quiet quiet;
  try {
    if (!std::filesystem::exists(path)) throw std::runtime_error("no such file");
    std::string why;
    if (io::check_seal(path, why) == io::Seal::Broken) throw std::runtime_error(why);
    io::h5::Handle file = io::h5::open_file(path);
    if (!io::h5::exists(file, "result"))
      throw std::runtime_error(
          "no /result group (not a finished calibration: an interrupted one holds only its "
          "journal; resume it with icedem calibrate --out " +
          path + ")");
    io::h5::Handle g = io::h5::open_group(file, "result");
    std::map<std::string, std::string> out;
    for (const std::string& name : io::h5::members(g)) {
      if (io::h5::object_type(g, name) != H5I_DATASET) continue;
      io::h5::Handle d = io::h5::open_dataset(g, name);
      if (io::h5::dataset_class(d) == H5T_STRING && io::h5::shape(d).empty())
        out[name] = io::h5::read_string(g, name);
    }
    return out;
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot read the calibration result " + path + ": " + e.what());
  }
}

CalibrationConfig read_result_calibration(const std::string& path) {
  std::map<std::string, std::string> texts;
  try {
    texts = read_result_texts(path);
  } catch (const std::exception& e) {
    throw io::ConfigError("", "", e.what());  // what() names the path
  }
  const auto it = texts.find("result_toml");
  if (it == texts.end())
    throw io::ConfigError(path, "", "/result has no result_toml (not an icedem calibration)");
  const std::string source = path + ":/result/result_toml";
  if (const auto at = io::non_ascii_outside_strings(it->second))
    throw io::ConfigError(source, "",
                          "syntax error: a non-ASCII character outside a string or comment",
                          at->line, at->column);
  toml::table t;
  try {
    t = toml::parse(it->second, source);
  } catch (const toml::parse_error& e) {
    throw io::ConfigError(source, "", "syntax error: " + std::string(e.description()),
                          static_cast<int>(e.source().begin.line),
                          static_cast<int>(e.source().begin.column));
  }
  return parse_calibration(t, source);
}

}  // namespace cal
