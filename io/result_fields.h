// The output schema of a forward run: every field of dem::Result that an output carries, once,
// with its key, unit, type, the scene it belongs to, the formats that carry it and its meaning.
// The writer of each format walks this table: the JSON of `icedem run --json`
// (result_fields_json), the /summary and /packing attributes of the result file
// (io/result_file.cpp, which reads them back), the sweep table's result columns
// (sweep_result_columns), the Python RunResult's scalars (python/src/run.cpp) and the summary
// `icedem run` prints on stdout (io/result_text.h); `icedem reference` prints it into
// docs/reference.md. So a key, its unit factor and its doc live here.
//
// Values are SI inside (dem/result.h). A key names the unit its value is written in by the JSON,
// the Python dict and the sweep table (peak_stress_MPa); the result file keeps SI and says so in
// its own attribute names (peak_stress_Pa).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "dem/result.h"
#include "io/json.h"

namespace io {

// The unit of a key, and the factor from SI to it (applied in to_key_unit only).
enum class KeyUnit { None, Second, Newton, MetrePerSecond, Joule, Millimetre, MPa, GPa };
std::string_view unit_name(KeyUnit u);  // "" for None
double to_key_unit(KeyUnit u, double si);

enum class FieldType { Float, Int, Text, FloatArray };
// A field's value; the alternative's index is its FieldType.
using FieldValue = std::variant<double, std::int64_t, std::string, std::vector<double>>;

// The scene a field has a value in; in the other one the JSON writes null and Python None.
enum class FieldScene { Any, Compression, Bending };

// The formats that carry a field (bits); the sweep table takes its own list, sweep_result_columns.
enum FieldFormat : unsigned { kJson = 1, kPython = 2, kResultFile = 4 };

// Where the result file keeps a field: an attribute of /summary or /packing, or (an array) a
// dataset in /packing.
enum class FileGroup { Absent, Summary, Packing };

// How a row reads its member of dem::Result: the type, an SI getter and, for the result file's
// reader, a setter (null for a field derived from others).
struct FieldAccess {
  FieldType type = FieldType::Float;
  FieldValue (*get)(const dem::Result&) = nullptr;
  void (*set)(dem::Result&, const FieldValue&) = nullptr;
};

// The line of the stdout summary a field is on; the summary writes its lines in this order, each
// line's fields in table order. None: not in the summary, which stays short (a user reads it).
enum class SummaryLine {
  None,
  Title,  // "compression: ok": the values alone
  Strength,
  Deformation,
  Modulus,
  Sample,
  Broken,
  Steps,
  Span,
  Breaks,
  Reaction,
  Confinement,
  Note,
  Warning,
};

// How the summary shows a field: "label value unit" heading its line, ", label value unit" after.
struct FieldText {
  SummaryLine line = SummaryLine::None;
  std::string_view label = {};
  std::string_view bending_label = {};  // the words in a bending run, when they differ
  FieldScene scene = FieldScene::Any;   // the scene whose summary shows it
  const char* format = "%.4g";          // a number's printf format (in the key's unit)
  bool in_summary() const { return line != SummaryLine::None; }
};

struct ResultField {
  std::string_view key = {};  // JSON and Python key: the CLI contract, never renamed
  KeyUnit unit = KeyUnit::None;
  FieldScene scene = FieldScene::Any;
  unsigned formats = kJson | kPython | kResultFile;
  FileGroup group = FileGroup::Absent;
  std::string_view file_name = {};  // its name in the result file (SI), "" when not there
  FieldAccess access;
  std::string_view doc = {};
  FieldText text = {};
  bool carried_by(FieldFormat f) const { return (formats & f) != 0; }
};

// Every field, in the order of the JSON object (and the Python dict).
std::span<const ResultField> result_fields();

// Whether a field of scene s belongs to the run r (Any: every run).
bool shown_in(FieldScene s, const dem::Result& r);

// The field's value in its key's unit; nullopt in a scene it does not belong to.
std::optional<FieldValue> key_value(const ResultField& f, const dem::Result& r);

// The JSON object of the kJson fields of r, in table order (non-finite numbers as null).
Json result_fields_json(const dem::Result& r);

// A result column of the sweep table: its own name, in its own order (a sweep file's columns are
// compared when it is resumed, so neither may change), its value that of the field.
struct SweepColumn {
  const ResultField* field;
  std::string_view name;
};
std::span<const SweepColumn> sweep_result_columns();

// The result file's status text read back; throws std::runtime_error naming the allowed ones.
dem::Status parse_status(std::string_view text);

// The output reference (docs/reference.md): a markdown table of the fields.
std::string result_fields_reference();

}  // namespace io
