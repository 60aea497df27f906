#include "calibrate/workflow/response_table_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <optional>

#include "calibrate/problem/choices.h"
#include "calibrate/problem/report_text.h"
#include "calibrate/workflow/journal.h"
#include "io/file_seal.h"
#include "io/hdf5_file.h"
#include "io/schema.h"

namespace cal {

namespace {

constexpr const char* kKind = "response table";
constexpr std::int64_t kFormat = 1;

// The table's float64 datasets, in file order, with what their values may be.
enum class Values {
  Grid,      // points of the grid (checked against it)
  Positive,  // finite and > 0: the strengths and the ratio
  Sem,       // standard errors: NaN for single runs, else finite and >= 0
};
struct Column {
  const char* name;
  std::vector<double> ResponseTable::*values;
  Values kind;
};
constexpr Column kColumns[] = {
    {"t", &ResponseTable::t, Values::Grid},
    {"sigma_c_over_sigma_n", &ResponseTable::c_over_sn, Values::Positive},
    {"sigma_c_over_sigma_n_sem", &ResponseTable::c_over_sn_sem, Values::Sem},
    {"sigma_f_over_sigma_n", &ResponseTable::f_over_sn, Values::Positive},
    {"sigma_f_over_sigma_n_sem", &ResponseTable::f_over_sn_sem, Values::Sem},
    {"ratio", &ResponseTable::ratio, Values::Positive},
};

void write_file(const std::string& tmp, const ResponseTable& tab, const std::string& scenes,
                const std::map<std::string, std::string>& options) {
  namespace h5 = io::h5;
  h5::Quiet quiet;
  h5::Handle file = h5::create_file(tmp, io::kSealBytes);
  const TableGrid& g = tab.grid;
  h5::write_attr_str(file, "kind", kKind);
  h5::write_attr_i64(file, "format", kFormat);
  h5::write_attr_str(file, "fingerprint", tab.fingerprint);
  h5::write_attr_str(file, "parameter", to_string(g.shape));
  h5::write_attr_str(file, "fixed", to_string(g.fixed()));
  h5::write_attr_f64(file, "fixed_value", g.fixed_value);
  h5::write_attr_f64(file, "range_lower", g.lower);
  h5::write_attr_f64(file, "range_upper", g.upper);
  h5::write_attr_i64(file, "points", g.points);
  h5::write_attr_f64(file, "sigma_n_ref_MPa", tab.sigma_n_ref);
  h5::write_attr_i64(file, "realizations", tab.realizations);
  h5::write_attr_i64(file, "seed_compression", static_cast<std::int64_t>(tab.seed_c));
  h5::write_attr_i64(file, "seed_bending", static_cast<std::int64_t>(tab.seed_f));
  for (const Column& c : kColumns) h5::write(file, c.name, tab.*c.values);
  h5::write_string(file, "scenes", scenes);
  h5::Handle opts = h5::create_group(file, "options", /*ordered=*/true);
  for (const auto& [k, v] : options) h5::write_attr_str(opts, k, v);
  opts.close();
  file.close();
  io::seal_file(tmp);
}

// The reader's checks, each failure an io::ConfigError naming the file and the object.
struct Reader {
  const std::string& path;
  hid_t file;

  [[noreturn]] void fail(const std::string& object, const std::string& what) const {
    throw io::ConfigError(path, object, what + " (not a table icedem table wrote, or damaged)");
  }
  void need_attr(const std::string& name, H5T_class_t cls) const {
    if (!io::h5::has_attr(file, name)) fail(name, "no such root attribute");
    if (io::h5::attr_class(file, name) != cls) fail(name, "root attribute of the wrong type");
  }
  std::string str(const std::string& name) const {
    need_attr(name, H5T_STRING);
    return io::h5::read_attr_str(file, name);
  }
  double f64(const std::string& name) const {
    need_attr(name, H5T_FLOAT);
    return io::h5::read_attr_f64(file, name);
  }
  std::int64_t i64(const std::string& name) const {
    need_attr(name, H5T_INTEGER);
    return io::h5::read_attr_i64(file, name);
  }
  std::vector<double> column(const std::string& name) const {
    if (!io::h5::exists(file, name) || io::h5::object_type(file, name) != H5I_DATASET)
      fail("/" + name, "no such dataset");
    io::h5::Handle d = io::h5::open_dataset(file, name);
    if (io::h5::dataset_class(d) != H5T_FLOAT || io::h5::shape(d).size() != 1)
      fail("/" + name, "not a 1-D float64 dataset");
    return io::h5::read_f64(file, name);
  }
};

Param param_named(const Reader& r, const std::string& key) {
  const std::string v = r.str(key);
  const std::optional<Param> p = parse_param(v);
  if (p == Param::MuB || p == Param::Alpha) return *p;
  r.fail(key, "\"" + v + "\" is neither mu_b nor alpha");
}

// The root attributes into tab (grid, provenance).
void read_attributes(const Reader& r, ResponseTable& tab) {
  if (r.str("kind") != kKind) r.fail("kind", "\"" + r.str("kind") + "\", not \"" + kKind + "\"");
  if (r.i64("format") != kFormat)
    r.fail("format", std::to_string(r.i64("format")) + ", this icedem reads format 1");
  tab.fingerprint = r.str("fingerprint");
  if (tab.fingerprint.size() != 16 ||
      tab.fingerprint.find_first_not_of("0123456789abcdef") != std::string::npos)
    r.fail("fingerprint", "\"" + tab.fingerprint + "\" is not 16 hex digits");
  TableGrid& g = tab.grid;
  g.shape = param_named(r, "parameter");
  if (param_named(r, "fixed") != g.fixed())
    r.fail("fixed", "must be the parameter the table does not tabulate");
  g.fixed_value = r.f64("fixed_value");
  g.lower = r.f64("range_lower");
  g.upper = r.f64("range_upper");
  const std::int64_t points = r.i64("points");
  g.points = static_cast<int>(std::clamp<std::int64_t>(points, -1, 1000));
  try {
    g.validate();
  } catch (const std::invalid_argument& e) {
    r.fail("range_lower, range_upper, points, fixed_value", e.what());
  }
  tab.sigma_n_ref = r.f64("sigma_n_ref_MPa");
  if (!(tab.sigma_n_ref > 0 && std::isfinite(tab.sigma_n_ref)))
    r.fail("sigma_n_ref_MPa", shown(tab.sigma_n_ref) + " must be a positive number");
  const std::int64_t n = r.i64("realizations");
  if (n < 1 || n > 1000) r.fail("realizations", std::to_string(n) + " must be in [1, 1000]");
  tab.realizations = static_cast<int>(n);
  tab.seed_c = static_cast<std::uint64_t>(r.i64("seed_compression"));
  tab.seed_f = static_cast<std::uint64_t>(r.i64("seed_bending"));
}

// Every column the length of /t; t ascending points of the grid; strengths finite and > 0; the
// standard errors NaN for single runs, else finite and >= 0; the ratio the strengths' quotient.
void check_columns(const Reader& r, const ResponseTable& tab) {
  const size_t n = tab.t.size();
  if (n < 2 || n > static_cast<size_t>(tab.grid.points))
    r.fail("/t", std::to_string(n) +
                     " values, expected 2 to points = " + std::to_string(tab.grid.points));
  const std::vector<double> grid = tab.grid.values();
  for (const Column& c : kColumns) {
    const std::vector<double>& v = tab.*c.values;
    const std::string name = std::string("/") + c.name;
    if (v.size() != n)
      r.fail(name, std::to_string(v.size()) + " values, /t has " + std::to_string(n));
    for (size_t i = 0; i < n; ++i) {
      const std::string at = "value " + std::to_string(i) + " = " + shown(v[i], "%.17g");
      const bool single = tab.realizations == 1;
      if (c.kind == Values::Sem && single && !std::isnan(v[i]))
        r.fail(name, at + ": a single run has no standard error (NaN expected)");
      if (c.kind == Values::Sem && !single && !(std::isfinite(v[i]) && v[i] >= 0))
        r.fail(name, at + ": must be a finite standard error >= 0");
      if (c.kind == Values::Positive && !(std::isfinite(v[i]) && v[i] > 0))
        r.fail(name, at + ": must be finite and > 0");
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (std::find(grid.begin(), grid.end(), tab.t[i]) == grid.end() ||
        (i && tab.t[i - 1] >= tab.t[i]))
      r.fail("/t", "value " + std::to_string(i) + " = " + shown(tab.t[i], "%.17g") +
                       " is not the next point of the grid the range and points give");
    const double q = tab.c_over_sn[i] / tab.f_over_sn[i];
    if (!(std::abs(tab.ratio[i] / q - 1) < 1e-12))
      r.fail("/ratio", "value " + std::to_string(i) + " = " + shown(tab.ratio[i], "%.17g") +
                           " is not sigma_c / sigma_f = " + shown(q, "%.17g"));
  }
}

}  // namespace

std::string scenes_fingerprint(const DemForward& forward) {
  return fingerprint_of(forward.resolved_text());
}

void write_response_table(const std::string& path, const ResponseTable& table,
                          const std::string& scenes,
                          const std::map<std::string, std::string>& options) {
  io::write_atomically(path,
                       [&](const std::string& tmp) { write_file(tmp, table, scenes, options); });
}

ResponseTable read_response_table(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw io::ConfigError(path, "",
                          "no such file (build one with icedem table --out " + path + ")");
  std::string why;
  if (!io::is_hdf5_file(path)) throw io::ConfigError(path, "", "not an HDF5 file");
  if (io::check_seal(path, why) != io::Seal::Intact)
    throw io::ConfigError(
        path, "", "the file's seal does not hold: " + (why.empty() ? std::string("no seal") : why));
  ResponseTable tab;
  try {
    io::h5::Quiet quiet;
    io::h5::Handle file = io::h5::open_file(path);
    const Reader r{path, file.get()};
    read_attributes(r, tab);
    for (const Column& c : kColumns) tab.*c.values = r.column(c.name);
    check_columns(r, tab);
    if (!io::h5::exists(file, "options") || !io::h5::exists(file, "scenes"))
      r.fail("/options, /scenes", "missing");
  } catch (const io::ConfigError&) {
    throw;
  } catch (const std::exception& e) {
    throw io::ConfigError(path, "", std::string("cannot read the table: ") + e.what());
  }
  return tab;
}

void check_table_scenes(const ResponseTable& table, const std::string& path,
                        const DemForward& forward) {
  const std::string own = scenes_fingerprint(forward);
  if (table.fingerprint != own)
    throw io::ConfigError(path, "fingerprint",
                          "the table was built on other scenes (fingerprint " + table.fingerprint +
                              ", the scenes given have " + own +
                              "): rebuild it with icedem table on these scene files and --set "
                              "overrides");
}

}  // namespace cal
