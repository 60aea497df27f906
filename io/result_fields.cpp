#include "io/result_fields.h"

#include <iterator>
#include <limits>
#include <stdexcept>
#include <type_traits>

#include "io/schema.h"

namespace io {
namespace {

using R = dem::Result;

// A member's value as a FieldValue and back: counters widen to int64, the status is its text.
template <class T>
FieldValue to_value(const T& v) {
  if constexpr (std::is_same_v<T, dem::Status>)
    return std::string(dem::to_string(v));
  else if constexpr (std::is_integral_v<T>)
    return static_cast<std::int64_t>(v);
  else
    return v;
}

template <class T>
void from_value(T& out, const FieldValue& v) {
  if constexpr (std::is_same_v<T, dem::Status>)
    out = parse_status(std::get<std::string>(v));
  else if constexpr (std::is_integral_v<T>)
    out = static_cast<T>(std::get<std::int64_t>(v));
  else
    out = std::get<T>(v);
}

template <class T>
constexpr FieldType type_of() {
  if constexpr (std::is_same_v<T, double>) return FieldType::Float;
  if constexpr (std::is_integral_v<T>) return FieldType::Int;
  if constexpr (std::is_same_v<T, std::vector<double>>) return FieldType::FloatArray;
  return FieldType::Text;  // std::string, dem::Status
}

// The row's type, getter and setter for a member of dem::Result.
template <auto M>
constexpr FieldAccess member() {
  using T = std::remove_cvref_t<decltype(std::declval<const R&>().*M)>;
  return {type_of<T>(), [](const R& r) { return to_value(r.*M); },
          [](R& r, const FieldValue& v) { from_value(r.*M, v); }};
}

// The result file's unit of `modulus`, which depends on the scene.
FieldValue modulus_unit(const R& r) {
  if (r.scene == "compression") return std::string("Pa");
  if (r.scene == "bending") return std::string("N/m");
  return std::string();
}

// The time step over the critical one, for the summary (run.dt_fraction as it came out).
FieldValue dt_over_critical(const R& r) {
  return r.dt_critical > 0 ? r.dt / r.dt_critical : std::numeric_limits<double>::quiet_NaN();
}

constexpr unsigned kEdges = kJson | kPython;  // the formats that carry the key's unit
constexpr unsigned kAll = kJson | kPython | kResultFile;
using enum KeyUnit;
using enum FileGroup;
constexpr FieldScene kCompression = FieldScene::Compression, kBending = FieldScene::Bending;
using L = SummaryLine;

// clang-format off
// One row per field; the JSON's key order is this order. Docs are one line (docs/reference.md).
const ResultField kFields[] = {
  {.key = "scene", .group = Summary, .file_name = "scene", .access = member<&R::scene>(),
   .doc = "the scene run: \"compression\" or \"bending\"",
   .text = {.line = L::Title, .label = "scene"}},
  {.key = "status", .group = Summary, .file_name = "status", .access = member<&R::status>(),
   .doc = "\"ok\" (peak passed and load fell), \"no_peak\", \"diverged\", \"refused\" or \"cancelled\"",
   .text = {.line = L::Title, .label = "status"}},
  {.key = "peak_stress_MPa", .unit = MPa, .group = Summary, .file_name = "peak_stress_Pa",
   .access = member<&R::peak_stress>(), .doc = "sigma_c (Eq. 10) or sigma_f (Eq. 11)",
   .text = {.line = L::Strength, .label = "sigma_c", .bending_label = "sigma_f"}},
  {.key = "peak_force_N", .unit = Newton, .group = Summary, .file_name = "peak_force_N",
   .access = member<&R::peak_force>(), .doc = "P_max, the largest reaction on the moving tool",
   .text = {.line = L::Strength, .label = "P_max"}},
  {.key = "strain_at_peak", .group = Summary, .file_name = "strain_at_peak",
   .access = member<&R::strain_at_peak>(), .doc = "compression: platen displacement / H1 at the peak",
   .text = {.line = L::Deformation, .label = "strain at peak", .scene = kCompression}},
  {.key = "deflection_at_peak_mm", .unit = Millimetre, .group = Summary,
   .file_name = "deflection_at_peak_m", .access = member<&R::deflection_at_peak>(),
   .doc = "tool displacement at the peak",
   .text = {.line = L::Deformation, .label = "peak deflection", .scene = kBending}},
  {.key = "modulus_GPa", .unit = GPa, .group = Summary, .file_name = "modulus",
   .access = member<&R::modulus>(),
   .doc = "compression: Young's modulus from the initial slope; bending: P / delta in GN/m "
          "(the file: Pa or N/m, see modulus_unit)",
   .text = {.line = L::Modulus, .label = "modulus", .bending_label = "E_flex"}},
  {.key = "sample_modulus_GPa", .unit = GPa, .scene = kCompression, .group = Summary,
   .file_name = "sample_modulus_Pa", .access = member<&R::sample_modulus>(),
   .doc = "the same against the strain gauged inside the sample (no tool springs)",
   .text = {.line = L::Modulus, .label = "inside the sample"}},
  {.key = "section", .group = Summary, .file_name = "section", .access = member<&R::section>(),
   .doc = "section rule the stress divides by: \"nominal\", \"envelope\" or \"tributary\""},
  {.key = "section_width_mm", .unit = Millimetre, .group = Summary, .file_name = "section_width_m",
   .access = member<&R::section_width>(), .doc = "section side: a1 (compression) or b1 (bending)"},
  {.key = "section_height_mm", .unit = Millimetre, .group = Summary,
   .file_name = "section_height_m", .access = member<&R::section_height>(),
   .doc = "section side: a2 (compression) or h1 (bending)"},
  {.key = "loading_speed_m_s", .unit = MetrePerSecond, .group = Summary,
   .file_name = "loading_speed_m_s", .access = member<&R::loading_speed>(),
   .doc = "tool speed used, after the loading-rate scaling"},
  {.key = "approach_speed_m_s", .unit = MetrePerSecond, .group = Summary,
   .file_name = "approach_speed_m_s", .access = member<&R::approach_speed>(),
   .doc = "tool speed before contact, after the approach cap"},
  {.key = "particles", .group = Summary, .file_name = "particles", .access = member<&R::particles>(),
   .doc = "spheres in the sample",
   .text = {.line = L::Sample, .label = "particles"}},
  {.key = "bonds", .group = Summary, .file_name = "bonds", .access = member<&R::bonds>(),
   .doc = "parallel bonds at the start",
   .text = {.line = L::Sample, .label = "bonds"}},
  {.key = "porosity", .group = Packing, .file_name = "porosity", .access = member<&R::porosity>(),
   .doc = "void fraction of the nominal box"},
  {.key = "coordination", .group = Packing, .file_name = "coordination",
   .access = member<&R::coordination>(), .doc = "bonds per sphere"},
  {.key = "fabric_anisotropy", .group = Packing, .file_name = "fabric_anisotropy",
   .access = member<&R::fabric_anisotropy>(), .doc = "deviatoric fabric of the bond directions"},
  {.key = "coordination_by_wall_distance", .group = Packing,
   .file_name = "coordination_by_wall_distance", .access = member<&R::coordination_by_wall>(),
   .doc = "random packing: bonds per sphere at 0-0.5 D, 0.5-1 D, ... from the nearest wall "
          "(empty for a lattice)"},
  {.key = "solid_fraction", .group = Packing, .file_name = "solid_fraction",
   .access = member<&R::solid_fraction>(), .doc = "random packing: solid fraction of its box (null for a lattice)"},
  {.key = "interior_solid_fraction", .group = Packing, .file_name = "interior_solid_fraction",
   .access = member<&R::interior_solid_fraction>(),
   .doc = "random packing: solid fraction beyond 2 D from every wall (null for a lattice)"},
  {.key = "packing_draw_fraction", .group = Packing, .file_name = "draw_fraction",
   .access = member<&R::packing_draw_fraction>(),
   .doc = "random packing: draw fraction the bisection reached (null for a lattice)"},
  {.key = "packing_trials", .group = Packing, .file_name = "trials",
   .access = member<&R::packing_trials>(), .doc = "random packing: quenches tried (0 for a lattice)"},
  {.key = "packing_fire_iterations", .group = Packing, .file_name = "fire_iterations",
   .access = member<&R::packing_fire_iterations>(),
   .doc = "random packing: FIRE iterations of all quenches (0 for a lattice)"},
  {.key = "broken_tension", .group = Summary, .file_name = "broken_tension",
   .access = member<&R::broken_tension>(), .doc = "bonds broken in tension",
   .text = {.line = L::Broken, .label = "broken tension"}},
  {.key = "broken_shear", .group = Summary, .file_name = "broken_shear",
   .access = member<&R::broken_shear>(), .doc = "bonds broken in shear",
   .text = {.line = L::Broken, .label = "shear"}},
  {.key = "broken_shear_softened", .group = Summary, .file_name = "broken_shear_softened",
   .access = member<&R::broken_shear_softened>(),
   .doc = "of broken_shear: bonds softened and stretched in tension when shear broke them"},
  {.key = "steps", .group = Summary, .file_name = "steps", .access = member<&R::steps>(),
   .doc = "time steps run",
   .text = {.line = L::Steps, .label = "steps"}},
  {.key = "dt_s", .unit = Second, .group = Summary, .file_name = "dt_s", .access = member<&R::dt>(),
   .doc = "time step",
   .text = {.line = L::Steps, .label = "dt"}},
  {.key = "dt_critical_s", .unit = Second, .group = Summary, .file_name = "dt_critical_s",
   .access = member<&R::dt_critical>(), .doc = "damped critical time step (Eq. 8)",
   .text = {.line = L::Steps, .label = "critical"}},
  {.key = "dt_over_critical", .formats = 0, .access = {FieldType::Float, &dt_over_critical, nullptr},
   .doc = "dt_s / dt_critical_s (the summary only)",
   .text = {.line = L::Steps, .label = "dt / critical", .format = "%.2f"}},
  {.key = "wall_s", .unit = Second, .group = Summary, .file_name = "wall_s",
   .access = member<&R::wall_s>(), .doc = "wall-clock time of the run (not reproducible)",
   .text = {.line = L::Steps, .label = "wall", .format = "%.2f"}},
  {.key = "failed_step", .group = Summary, .file_name = "failed_step",
   .access = member<&R::failed_step>(), .doc = "step at which a divergence was found, -1 if none"},
  {.key = "message", .group = Summary, .file_name = "message", .access = member<&R::message>(),
   .doc = "why the run is not \"ok\" (empty when it is)",
   .text = {.line = L::Note, .label = "note"}},
  {.key = "contact_lost_step", .group = Summary, .file_name = "contact_lost_step",
   .access = member<&R::contact_lost_step>(),
   .doc = "step at which the loading tool lost a softening sample before any break, -1 if never"},
  {.key = "warning", .group = Summary, .file_name = "warning", .access = member<&R::warning>(),
   .doc = "why the measurement is suspect (empty unless it is)",
   .text = {.line = L::Warning, .label = "WARNING"}},
  {.key = "softening_step", .formats = kEdges, .access = member<&R::softening_step>(),
   .doc = "step at which the first bond started to soften (the approach's end), -1 if none did"},
  {.key = "softening_speed_m_s", .unit = MetrePerSecond, .formats = kEdges,
   .access = member<&R::softening_speed>(), .doc = "the loading tool's speed over that step"},
  {.key = "span_mm", .unit = Millimetre, .scene = kBending, .formats = kEdges,
   .access = member<&R::span>(), .doc = "support span of Eq. 11: the whole number of D nearest the one asked",
   .text = {.line = L::Span, .label = "span"}},
  {.key = "span_requested_mm", .unit = Millimetre, .scene = kBending, .formats = kEdges,
   .access = member<&R::span_requested>(), .doc = "support span asked for",
   .text = {.line = L::Span, .label = "asked"}},
  {.key = "max_horizontal_reaction_fraction", .formats = kEdges,
   .access = member<&R::max_horizontal_reaction_fraction>(),
   .doc = "largest net tool force across the load up to the peak, over P_max (bending: along the beam)",
   .text = {.line = L::Reaction, .label = "reaction across", .bending_label = "reaction along", .format = "%.3g of P_max"}},
  {.key = "max_transverse_reaction_fraction", .formats = kEdges,
   .access = member<&R::max_transverse_reaction_fraction>(),
   .doc = "bending: the same across the beam's width (null for compression)",
   .text = {.line = L::Reaction, .label = "across", .format = "%.3g of P_max"}},
  {.key = "breaks_before_peak", .formats = kEdges, .access = member<&R::breaks_before_peak>(),
   .doc = "bonds broken at or before the peak's step",
   .text = {.line = L::Breaks, .label = "breaks to peak"}},
  {.key = "tension_zone_break_fraction", .formats = kEdges,
   .access = member<&R::tension_zone_break_fraction>(),
   .doc = "bending: fraction of those in the tension half within one height of mid-span (null if none)",
   .text = {.line = L::Breaks, .label = "in the tension zone", .format = "%.2f of them"}},
  {.key = "breaks_near_platens", .scene = kCompression, .formats = kEdges,
   .access = member<&R::breaks_near_platens>(), .doc = "bonds broken within one D of a platen",
   .text = {.line = L::Breaks, .label = "near a platen"}},
  {.key = "breaks_near_platens_before_peak", .scene = kCompression, .formats = kEdges,
   .access = member<&R::breaks_near_platens_before_peak>(), .doc = "of those, up to the peak",
   .text = {.line = L::Breaks, .label = "of those to peak"}},
  {.key = "confining_stress_at_peak_MPa", .unit = MPa, .group = Summary,
   .file_name = "confining_stress_at_peak_Pa", .access = member<&R::confining_stress_at_peak>(),
   .doc = "confined compression: mean stress of the side plates at the peak (null without)",
   .text = {.line = L::Confinement, .label = "confinement"}},
  {.key = "confining_target_at_peak_MPa", .unit = MPa, .group = Summary,
   .file_name = "confining_target_at_peak_Pa", .access = member<&R::confining_target_at_peak>(),
   .doc = "confined compression: the stress they were driven to there (null without)",
   .text = {.line = L::Confinement, .label = "target"}},
  {.key = "servo_error", .group = Summary, .file_name = "servo_error",
   .access = member<&R::servo_error>(),
   .doc = "confined compression: largest plate stress error up to the peak, over the target (null without)",
   .text = {.line = L::Confinement, .label = "servo error", .format = "%.3g"}},
  {.key = "work_input_J", .unit = Joule, .formats = kPython | kResultFile, .group = Summary,
   .file_name = "work_input_J", .access = member<&R::work_input>(), .doc = "work of the tools"},
  {.key = "kinetic_energy_J", .unit = Joule, .formats = kPython | kResultFile, .group = Summary,
   .file_name = "kinetic_energy_J", .access = member<&R::kinetic_energy>(),
   .doc = "kinetic energy at the end"},
  {.key = "strain_energy_J", .unit = Joule, .formats = kPython | kResultFile, .group = Summary,
   .file_name = "strain_energy_J", .access = member<&R::strain_energy>(),
   .doc = "bond strain energy at the end"},
  {.key = "modulus_unit", .formats = kResultFile, .group = Summary, .file_name = "modulus_unit",
   .access = {FieldType::Text, &modulus_unit, nullptr},
   .doc = "unit of the file's modulus: \"Pa\" (compression) or \"N/m\" (bending)"},
};

// The sweep table's result columns (study/sweep_runner.cpp), by field key.
struct SweepName {
  std::string_view key, column;
};
constexpr SweepName kSweepNames[] = {
  {"status", "status"}, {"message", "message"}, {"peak_stress_MPa", "sigma_MPa"},
  {"peak_force_N", "peak_force_N"}, {"strain_at_peak", "strain_at_peak"},
  {"deflection_at_peak_mm", "deflection_mm"}, {"modulus_GPa", "modulus_GPa"},
  {"broken_tension", "broken_tension"}, {"broken_shear", "broken_shear"},
  {"particles", "particles"}, {"bonds", "bonds"}, {"steps", "steps"}, {"dt_s", "dt_s"},
  {"failed_step", "failed_step"}, {"contact_lost_step", "contact_lost_step"},
  {"wall_s", "wall_s"},
};
// clang-format on

const ResultField& field_named(std::string_view key) {
  for (const ResultField& f : kFields)
    if (f.key == key) return f;
  throw std::logic_error("no result field " + std::string(key));
}

// Names for the reference, indexed by the enums (in their declaration order).
constexpr std::string_view kTypeNames[] = {"number", "integer", "text", "array of numbers"};
constexpr std::string_view kSceneNames[] = {"both", "compression", "bending"};
constexpr std::string_view kUnitNames[] = {"", "s", "N", "m/s", "J", "mm", "MPa", "GPa"};
static_assert(std::size(kTypeNames) == static_cast<int>(FieldType::FloatArray) + 1);
static_assert(std::size(kSceneNames) == static_cast<int>(FieldScene::Bending) + 1);
static_assert(std::size(kUnitNames) == static_cast<int>(KeyUnit::GPa) + 1);

}  // namespace

std::string_view unit_name(KeyUnit u) {
  return kUnitNames[static_cast<int>(u)];
}

// The one place the outputs convert from SI. Division and multiplication as the writers always
// did, so that every printed digit stays the same.
double to_key_unit(KeyUnit u, double si) {
  switch (u) {
    case KeyUnit::Millimetre:
      return si * 1e3;
    case KeyUnit::MPa:
      return si / 1e6;
    case KeyUnit::GPa:
      return si / 1e9;
    default:
      return si;
  }
}

std::span<const ResultField> result_fields() {
  return kFields;
}

bool shown_in(FieldScene s, const dem::Result& r) {
  return s == FieldScene::Any || (s == FieldScene::Compression && r.scene == "compression") ||
         (s == FieldScene::Bending && r.scene == "bending");
}

std::optional<FieldValue> key_value(const ResultField& f, const dem::Result& r) {
  if (!shown_in(f.scene, r)) return std::nullopt;
  FieldValue v = f.access.get(r);
  if (auto* x = std::get_if<double>(&v)) *x = to_key_unit(f.unit, *x);
  return v;
}

Json result_fields_json(const dem::Result& r) {
  Json j;
  for (const ResultField& f : kFields) {
    if (!f.carried_by(kJson)) continue;
    const std::optional<FieldValue> v = key_value(f, r);
    if (!v) {
      j.raw(f.key, "null");
      continue;
    }
    std::visit(
        [&](const auto& x) {
          if constexpr (std::is_same_v<std::decay_t<decltype(x)>, std::int64_t>)
            j.add(f.key, static_cast<long long>(x));
          else
            j.add(f.key, x);
        },
        *v);
  }
  return j;
}

std::span<const SweepColumn> sweep_result_columns() {
  static const std::vector<SweepColumn> columns = [] {
    std::vector<SweepColumn> c;
    for (const SweepName& n : kSweepNames) c.push_back({&field_named(n.key), n.column});
    return c;
  }();
  return columns;
}

dem::Status parse_status(std::string_view text) {
  using S = dem::Status;
  for (S s : {S::Ok, S::NoPeak, S::Diverged, S::Refused, S::Cancelled})
    if (text == dem::to_string(s)) return s;
  throw std::runtime_error("status \"" + std::string(text) +
                           "\" is not one of ok, no_peak, diverged, refused, cancelled");
}

std::string result_fields_reference() {
  std::string out =
      "| key | unit | type | scene | in | result file (SI) | meaning |\n"
      "|---|---|---|---|---|---|---|\n";
  for (const ResultField& f : kFields) {
    const std::string_view unit = unit_name(f.unit);
    std::string file = "-";
    if (!f.file_name.empty())
      file = std::string(f.group == FileGroup::Packing ? "`/packing/" : "`/summary/") +
             std::string(f.file_name) + "`";
    std::string formats;
    for (auto [bit, name] : {std::pair{kJson, "json"}, std::pair{kPython, "python"}})
      if (f.carried_by(bit)) formats += (formats.empty() ? "" : ", ") + std::string(name);
    if (f.text.in_summary()) formats += (formats.empty() ? "" : ", ") + std::string("summary");
    out += "| `" + std::string(f.key) + "` | " + (unit.empty() ? "-" : std::string(unit)) + " | " +
           std::string(kTypeNames[static_cast<int>(f.access.type)]) + " | " +
           std::string(kSceneNames[static_cast<int>(f.scene)]) + " | " +
           (formats.empty() ? "-" : formats) + " | " + file + " | " +
           markdown_cell(std::string(f.doc)) + " |\n";
  }
  out +=
      "\nThe result columns of a sweep table (`icedem sweep`), after the point's bond strengths:";
  for (const SweepColumn& c : sweep_result_columns()) {
    out += (&c == sweep_result_columns().data() ? " `" : ", `") + std::string(c.name) + "`";
    if (c.name != c.field->key) out += " (" + std::string(c.field->key) + ")";
  }
  return out + ".\n";
}

}  // namespace io
