#include "io/table_file.h"

#include <cstring>
#include <filesystem>
#include <set>

#include "io/file_seal.h"
#include "io/hdf5_file.h"

namespace io {
namespace {

const char* type_name(Column::Type t) {
  switch (t) {
    case Column::Type::Float64:
      return "float64";
    case Column::Type::Int64:
      return "int64";
    case Column::Type::String:
      return "string";
  }
  return "?";
}

std::string describe(const std::vector<Column>& columns) {
  std::string s = "(";
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const Column& c = columns[i];
    s += (i ? ", " : "") + c.name + " " + type_name(c.type) +
         (c.unit.empty() ? "" : " [" + c.unit + "]");
  }
  return s + ")";
}

// A name becomes an HDF5 link or attribute: '/' would silently create nested groups.
void require_name(const std::string& name, const std::string& what) {
  if (name.empty() || name.find('/') != std::string::npos || name == ".")
    throw std::invalid_argument("table " + what + " '" + name + "' must be non-empty, without '/'");
}

void validate(const TableSpec& spec) {
  require_name(spec.group, "group");
  std::set<std::string> seen;
  for (const Column& c : spec.columns) {
    require_name(c.name, "column");
    if (!seen.insert(c.name).second)
      throw std::invalid_argument("table column '" + c.name + "' is declared twice");
  }
  if (spec.texts.count(checksum_dataset(spec.group)))
    throw std::invalid_argument("table text dataset '" + checksum_dataset(spec.group) +
                                "' is reserved");
  for (const auto& [name, value] : spec.attributes) {
    require_name(name, "attribute");
    if (name == "fingerprint" || name == "kind")
      throw std::invalid_argument("table attribute '" + name + "' is reserved");
  }
  for (const auto& [name, value] : spec.texts) {
    require_name(name, "text dataset");
    if (name == spec.group)
      throw std::invalid_argument("table text dataset '" + name + "' clashes with the group");
  }
}

// Reads one column dataset into `cells`, returning its declared Column.
Column read_column(hid_t group, const std::string& name, std::vector<Cell>& cells) {
  h5::Handle d = h5::open_dataset(group, name);
  if (h5::shape(d).size() != 1) throw std::runtime_error("column " + name + " is not 1-D");
  Column c{name, Column::Type::Float64, ""};
  if (h5::has_attr(d, "unit")) c.unit = h5::read_attr_str(d, "unit");
  switch (h5::dataset_class(d)) {
    case H5T_FLOAT:
      for (double v : h5::read_f64(group, name)) cells.emplace_back(v);
      break;
    case H5T_INTEGER:
      c.type = Column::Type::Int64;
      for (std::int64_t v : h5::read_i64(group, name)) cells.emplace_back(v);
      break;
    case H5T_STRING:
      c.type = Column::Type::String;
      for (std::string& v : h5::read_strings(group, name)) cells.emplace_back(std::move(v));
      break;
    default:
      throw std::runtime_error("column " + name + " is neither number nor text");
  }
  return c;
}

void write_column(hid_t group, const Column& c, std::size_t index, const std::vector<Row>& rows) {
  switch (c.type) {
    case Column::Type::Float64: {
      std::vector<double> v;
      for (const Row& r : rows) v.push_back(std::get<double>(r[index]));
      h5::write(group, c.name, v);
      break;
    }
    case Column::Type::Int64: {
      std::vector<std::int64_t> v;
      for (const Row& r : rows) v.push_back(std::get<std::int64_t>(r[index]));
      h5::write(group, c.name, v);
      break;
    }
    case Column::Type::String: {
      std::vector<std::string> v;
      for (const Row& r : rows) v.push_back(std::get<std::string>(r[index]));
      h5::write_strings(group, c.name, v);
      break;
    }
  }
  h5::Handle d = h5::open_dataset(group, c.name);
  h5::write_attr_str(d, "unit", c.unit);
}

// FNV-1a 64 over a row's cells: a double or an int64 as its 8 bytes, a string as its length
// and bytes, so a changed bit, a moved cell or a cut string all change it.
std::uint64_t row_checksum(const Row& row) {
  std::uint64_t h = kFnvOffset;
  auto mix = [&h](const void* data, std::size_t n) { h = fnv1a64(h, data, n); };
  for (const Cell& c : row) {
    const unsigned char tag = static_cast<unsigned char>(c.index());
    mix(&tag, 1);
    if (const double* d = std::get_if<double>(&c)) mix(d, sizeof *d);
    if (const std::int64_t* i = std::get_if<std::int64_t>(&c)) mix(i, sizeof *i);
    if (const std::string* t = std::get_if<std::string>(&c)) {
      const std::uint64_t n = t->size();
      mix(&n, sizeof n);
      mix(t->data(), t->size());
    }
  }
  return h;
}

std::int64_t as_stored(std::uint64_t h) {
  std::int64_t v;
  std::memcpy(&v, &h, sizeof v);
  return v;
}

// The rows against the checksums written beside them. A file without checksums (written before
// they were kept) is taken as it is: the caller's value checks still apply, and the next write
// adds them.
void verify_checksums(hid_t file, const std::string& group, const std::vector<Row>& rows) {
  const std::string name = checksum_dataset(group);
  if (!h5::exists(file, name)) return;
  const std::vector<std::int64_t> sums = h5::read_i64(file, name);
  if (sums.size() != rows.size())
    throw TableDamaged("/" + name + " holds " + std::to_string(sums.size()) + " checksums for " +
                       std::to_string(rows.size()) + " rows (a torn or edited file)");
  for (std::size_t r = 0; r < rows.size(); ++r)
    if (sums[r] != as_stored(row_checksum(rows[r])))
      throw TableDamaged("row " + std::to_string(r) +
                         " does not match its checksum (a torn or edited file)");
}

bool file_exists(const std::string& path) {
  std::error_code ec;
  return std::filesystem::exists(path, ec);
}

}  // namespace

TableFile TableFile::create(const std::string& path, TableSpec spec) {
  validate(spec);
  remove_stale_temporaries(path);
  TableFile t(path, std::move(spec));
  t.save();
  return t;
}

TableFile TableFile::open(const std::string& path, const std::string& group) {
  h5::Quiet quiet;
  try {
    if (!file_exists(path)) throw std::runtime_error("no such file");
    std::string why;
    if (check_seal(path, why) == Seal::Broken) throw TableDamaged(why);
    h5::Handle file = h5::open_file(path);
    if (!h5::has_attr(file, "fingerprint") || !h5::exists(file, group))
      throw std::runtime_error("not a table file (needs a fingerprint attribute and /" + group +
                               ")");
    TableFile t(path, TableSpec{});
    TableSpec& spec = t.spec_;
    spec.group = group;
    for (const std::string& name : h5::attribute_names(file)) {
      if (h5::attr_class(file, name) != H5T_STRING) continue;
      std::string v = h5::read_attr_str(file, name);
      if (name == "fingerprint")
        spec.fingerprint = std::move(v);
      else if (name == "kind")
        spec.kind = std::move(v);
      else
        spec.attributes[name] = std::move(v);
    }
    for (const std::string& name : h5::members(file)) {
      if (name == group || h5::object_type(file, name) != H5I_DATASET) continue;
      h5::Handle d = h5::open_dataset(file, name);
      if (h5::dataset_class(d) == H5T_STRING && h5::shape(d).empty())
        spec.texts[name] = h5::read_string(file, name);
    }

    h5::Handle g = h5::open_group(file, group);
    std::vector<std::vector<Cell>> columns;
    for (const std::string& name : h5::members(g)) {
      columns.emplace_back();
      spec.columns.push_back(read_column(g, name, columns.back()));
      if (columns.back().size() != columns.front().size())
        throw TableDamaged("column " + name + " has " + std::to_string(columns.back().size()) +
                           " rows, " + spec.columns.front().name + " has " +
                           std::to_string(columns.front().size()));
    }
    const std::size_t n = columns.empty() ? 0 : columns.front().size();
    t.rows_.assign(n, Row(columns.size()));
    for (std::size_t c = 0; c < columns.size(); ++c)
      for (std::size_t r = 0; r < n; ++r) t.rows_[r][c] = std::move(columns[c][r]);
    verify_checksums(file, group, t.rows_);
    return t;
  } catch (const TableDamaged& e) {
    throw TableDamaged("table file " + path + ": " + e.what());
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot open table file " + path + ": " + e.what());
  }
}

TableFile TableFile::open_or_create(const std::string& path, TableSpec spec, bool restart) {
  validate(spec);
  if (restart || !file_exists(path)) return create(path, std::move(spec));
  remove_stale_temporaries(path);
  const std::string advice = "; pass --restart to discard it, or choose another output file";
  TableFile t = [&] {
    try {
      return open(path, spec.group);
    } catch (const TableDamaged& e) {
      throw TableDamaged(e.what() + advice);
    } catch (const std::exception& e) {
      throw TableMismatch(e.what() + advice);
    }
  }();
  const TableSpec& old = t.spec_;
  std::string why;
  if (old.fingerprint != spec.fingerprint)
    why = "its fingerprint '" + old.fingerprint + "' is not '" + spec.fingerprint + "'";
  else if (old.kind != spec.kind)
    why = "it is a '" + old.kind + "' table, not '" + spec.kind + "'";
  else if (old.columns != spec.columns)
    why = "its columns " + describe(old.columns) + " are not " + describe(spec.columns);
  if (!why.empty())
    throw TableMismatch("table file " + path + " belongs to another run: " + why + advice);
  return t;
}

std::size_t TableFile::column_index(const std::string& name) const {
  for (std::size_t i = 0; i < spec_.columns.size(); ++i)
    if (spec_.columns[i].name == name) return i;
  throw std::invalid_argument("table " + path_ + " has no column '" + name + "'");
}

std::vector<double> TableFile::column_doubles(const std::string& name) const {
  const std::size_t c = column_index(name);
  if (spec_.columns[c].type == Column::Type::String)
    throw std::invalid_argument("table column '" + name + "' holds text, not numbers");
  std::vector<double> v;
  v.reserve(rows_.size());
  for (const Row& r : rows_) v.push_back(cell_number(r[c]));
  return v;
}

std::vector<std::string> TableFile::column_strings(const std::string& name) const {
  const std::size_t c = column_index(name);
  if (spec_.columns[c].type != Column::Type::String)
    throw std::invalid_argument("table column '" + name + "' holds numbers, not text");
  std::vector<std::string> v;
  v.reserve(rows_.size());
  for (const Row& r : rows_) v.push_back(std::get<std::string>(r[c]));
  return v;
}

void TableFile::check(const Row& row) const {
  if (row.size() != spec_.columns.size())
    throw std::invalid_argument("table " + path_ + ": row has " + std::to_string(row.size()) +
                                " cells, expected " + std::to_string(spec_.columns.size()));
  for (std::size_t i = 0; i < row.size(); ++i) {
    const Column& c = spec_.columns[i];
    if (row[i].index() != static_cast<std::size_t>(c.type))
      throw std::invalid_argument("table " + path_ + ": column '" + c.name + "' expects " +
                                  type_name(c.type) + ", got " +
                                  type_name(static_cast<Column::Type>(row[i].index())));
  }
}

void TableFile::append(const Row& row) {
  append_many({row});
}

void TableFile::append_many(const std::vector<Row>& rows) {
  for (const Row& r : rows) check(r);
  const std::size_t before = rows_.size();
  rows_.insert(rows_.end(), rows.begin(), rows.end());
  try {
    save();
  } catch (...) {
    rows_.resize(before);
    throw;
  }
}

void TableFile::save() const {
  h5::Quiet quiet;
  write_atomically(path_, [&](const std::string& tmp) {
    h5::Handle file = h5::create_file(tmp, kSealBytes);
    h5::write_attr_str(file, "fingerprint", spec_.fingerprint);
    h5::write_attr_str(file, "kind", spec_.kind);
    for (const auto& [name, value] : spec_.attributes) h5::write_attr_str(file, name, value);
    for (const auto& [name, value] : spec_.texts) h5::write_string(file, name, value);
    h5::Handle g = h5::create_group(file, spec_.group, /*ordered=*/true);
    for (std::size_t c = 0; c < spec_.columns.size(); ++c)
      write_column(g, spec_.columns[c], c, rows_);
    g.close();
    std::vector<std::int64_t> sums;
    sums.reserve(rows_.size());
    for (const Row& r : rows_) sums.push_back(as_stored(row_checksum(r)));
    h5::write(file, checksum_dataset(spec_.group), sums);
    file.close();
    seal_file(tmp);
  });
}

}  // namespace io
