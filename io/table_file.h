// An appendable results table (sweeps, calibration journals) that survives SIGKILL at any
// moment. Rows live in memory; every append rewrites the whole HDF5 file atomically (temporary,
// fsync, rename), so the file on disk is always the last complete table. Rewriting is cheap at
// the sizes meant here (up to ~1e4 rows) and needs no journal or recovery code.
//
// File layout: root attributes `fingerprint`, `kind` and the caller's extra attributes; the
// caller's extra text datasets at the root; the table group (default /table) holding one 1-D
// dataset per column in declaration order (float64, int64 or variable-length UTF-8 string),
// each with a `unit` attribute; beside the group, /<group>_row_checksums (int64, one per row:
// FNV-1a 64 of the row's cells), checked when the file is read, so a torn or edited row is
// found.
//
// Not synchronised: appends from several threads must hold a caller mutex. There is no static
// state, so distinct tables need no common lock.
#pragma once

#include <cstdint>
#include <map>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

namespace io {

struct Column {
  enum class Type { Float64, Int64, String };
  std::string name;
  Type type = Type::Float64;
  std::string unit;  // e.g. "Pa"; empty for dimensionless numbers and text
  bool operator==(const Column&) const = default;
};

using Cell = std::variant<double, std::int64_t, std::string>;  // index matches Column::Type
using Row = std::vector<Cell>;

// A Float64 or Int64 cell as a double; std::bad_variant_access for text.
inline double cell_number(const Cell& c) {
  return std::holds_alternative<double>(c) ? std::get<double>(c)
                                           : static_cast<double>(std::get<std::int64_t>(c));
}

// Everything that identifies a table file apart from its rows.
struct TableSpec {
  std::vector<Column> columns;
  std::string fingerprint;  // identifies the sweep / calibration the file belongs to
  std::string kind;         // e.g. "sweep", "calibration journal"
  std::map<std::string, std::string> attributes;  // extra string attributes on the root
  std::map<std::string, std::string> texts;       // extra string datasets, e.g. the sweep file
  std::string group = "table";
};

// An existing file belongs to another sweep or calibration (or cannot be resumed).
struct TableMismatch : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// An existing file fails its own checksums or bookkeeping: torn or edited after it was written.
// A TableMismatch, so callers that refuse a foreign table refuse a damaged one too.
struct TableDamaged : TableMismatch {
  using TableMismatch::TableMismatch;
};

// The root dataset holding the row checksums of table group `group`.
inline std::string checksum_dataset(const std::string& group) {
  return group + "_row_checksums";
}

class TableFile {
 public:
  // Writes an empty table, replacing any file at `path`.
  static TableFile create(const std::string& path, TableSpec spec);
  // Reads an existing table; throws std::runtime_error naming the path if it is missing,
  // unreadable or not a table, TableDamaged naming the row if a row fails its checksum.
  static TableFile open(const std::string& path, const std::string& group = "table");
  // Resumes the table at `path` if it has the same fingerprint, kind and columns, creates it if
  // absent; throws TableMismatch otherwise. restart = true discards any existing file.
  static TableFile open_or_create(const std::string& path, TableSpec spec, bool restart);

  std::size_t rows() const { return rows_.size(); }
  const Row& row(std::size_t i) const { return rows_.at(i); }
  const std::vector<Column>& columns() const { return spec_.columns; }
  const TableSpec& spec() const { return spec_; }
  const std::string& fingerprint() const { return spec_.fingerprint; }
  const std::string& path() const { return path_; }
  std::size_t column_index(const std::string& name) const;  // throws if absent
  // Float64 and Int64 columns as doubles; throws for a String column.
  std::vector<double> column_doubles(const std::string& name) const;
  std::vector<std::string> column_strings(const std::string& name) const;

  // Type-checked (std::invalid_argument on a wrong width or cell type), then written through.
  // If the write fails the table is unchanged and std::runtime_error is thrown.
  void append(const Row& row);
  void append_many(const std::vector<Row>& rows);

 private:
  TableFile(std::string path, TableSpec spec) : path_(std::move(path)), spec_(std::move(spec)) {}
  void check(const Row& row) const;
  void save() const;

  std::string path_;
  TableSpec spec_;
  std::vector<Row> rows_;
};

}  // namespace io
