#include "io/config.h"

#include "io/toml_text.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <utility>
#include <variant>

namespace io {

namespace {

using dem::Real;

// ---------------------------------------------------------------------------------------------
// Units: SI value = file value x 10^exp10. A decimal shift of the shortest decimal form (not a
// binary multiplication), so "228.6" mm is exactly the double nearest to 0.2286 m: the same
// double as the struct's default literal 0.2286.

struct Unit {
  std::string_view name;  // in the file and in messages ("" = dimensionless)
  std::string_view si;    // in dem::ParameterError range texts
  int exp10;
};
constexpr Unit kOne{"", "", 0};
constexpr Unit kMm{"mm", "m", -3};
constexpr Unit kMPa{"MPa", "Pa", 6};
constexpr Unit kGPa{"GPa", "Pa", 9};
constexpr Unit kKgM3{"kg/m^3", "kg/m^3", 0};
constexpr Unit kMs{"m/s", "m/s", 0};

double shift10(double v, int exp10) {
  if (exp10 == 0 || v == 0 || !std::isfinite(v)) return v;
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific);
  std::string s(buf, r.ptr);
  const auto e = s.find('e');
  const int exponent = std::stoi(s.substr(e + 1)) + exp10;
  s = s.substr(0, e + 1) + std::to_string(exponent);
  double out = 0;
  const auto p = std::from_chars(s.data(), s.data() + s.size(), out);
  if (p.ec == std::errc::result_out_of_range) return v * std::pow(10.0, exp10);  // inf or 0
  return out;
}

double to_si(double file_value, const Unit& u) {
  return shift10(file_value, u.exp10);
}

// The file value that reads back as exactly si. The decimal shift almost always is; a 17-digit
// value may need a neighbouring double, and a few SI doubles have no file value at all (the
// nearest is then written, one ulp off).
double to_file(double si, const Unit& u) {
  const double y = shift10(si, -u.exp10);
  if (to_si(y, u) == si || !std::isfinite(y)) return y;
  double up = y, down = y;
  for (int i = 0; i < 8; ++i) {
    up = std::nextafter(up, std::numeric_limits<double>::infinity());
    down = std::nextafter(down, -std::numeric_limits<double>::infinity());
    if (to_si(up, u) == si) return up;
    if (to_si(down, u) == si) return down;
  }
  return y;
}

// Shortest decimal that reads back as v ("0.74", "228.6", "1e-05").
std::string shortest(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// For people: whole numbers in full ("100000", not "1e+05"), others in their shortest form.
std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  return shortest(v);
}

// A TOML float literal that reads back as exactly v, with ".0" so that it reads as a float.
std::string toml_float(double v) {
  std::string s = number_text(v);
  if (s.find_first_of(".en") == std::string::npos) s += ".0";
  return s;
}

// "# text" lines wrapped before column 100, never inside a list of choices ("a" | "b").
std::string comment(std::string_view raw) {
  constexpr char kGlue = '\x01';  // a space that does not break
  std::string text(raw);
  for (size_t p = 0; (p = text.find(" | ", p)) != std::string::npos; p += 3)
    text[p] = text[p + 2] = kGlue;
  std::string out, line = "#";
  size_t i = 0;
  while (i < text.size()) {
    const size_t j = std::min(text.find(' ', i), text.size());
    const std::string_view word = std::string_view(text).substr(i, j - i);
    if (line.size() > 1 && line.size() + 1 + word.size() > 99) {
      out += line;
      out += '\n';
      line.resize(1);  // the leading '#'
    }
    line += ' ';
    line += word;
    i = j + 1;
  }
  out += line + "\n";
  std::replace(out.begin(), out.end(), kGlue, ' ');
  return out;
}

std::string toml_quote(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      case '\r':
        out += "\\r";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(c));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

// ---------------------------------------------------------------------------------------------
// Allowed ranges, in file units.

struct Range {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_closed = false, hi_closed = false;
  bool has_off = false;  // one more allowed value, meaning "off" (weibull_modulus = 0)
  double off = 0;

  bool contains(double v) const {
    if (has_off && v == off) return true;
    if (!std::isfinite(v)) return false;
    return (lo_closed ? v >= lo : v > lo) && (hi_closed ? v <= hi : v < hi);
  }
  std::string text(const Unit& u) const {
    std::string s;
    if (has_off) s = number_text(off) + " (off) or ";
    if (std::isinf(hi))
      s += (lo_closed ? ">= " : "> ") + number_text(lo);
    else
      s += (lo_closed ? "[" : "(") + number_text(lo) + ", " + number_text(hi) +
           (hi_closed ? "]" : ")");
    if (!u.name.empty()) s += " " + std::string(u.name);
    return s;
  }
};
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr Range gt(double lo) {
  return {lo, kInf, false, false};
}
constexpr Range ge(double lo) {
  return {lo, kInf, true, false};
}
constexpr Range open(double lo, double hi) {
  return {lo, hi, false, false};
}
constexpr Range closed(double lo, double hi) {
  return {lo, hi, true, true};
}
constexpr Range closed_open(double lo, double hi) {
  return {lo, hi, true, false};
}
constexpr Range open_closed(double lo, double hi) {
  return {lo, hi, false, true};
}
constexpr Range off_or(double off, Range r) {
  r.has_off = true;
  r.off = off;
  return r;
}
constexpr Range kAny{};

// ---------------------------------------------------------------------------------------------
// Field descriptors.

// An enum member: its names in enum order (name i is the enumerator with value i).
template <class S>
struct Choice {
  std::span<const std::string_view> names;
  int (*get)(const S&);
  void (*set)(S&, int);
};

template <class>
struct MemberOf;
template <class S, class T>
struct MemberOf<T S::*> {
  using Owner = S;
  using Type = T;
};

template <auto M>
constexpr auto choice(std::span<const std::string_view> names) {
  using S = typename MemberOf<decltype(M)>::Owner;
  using E = typename MemberOf<decltype(M)>::Type;
  static_assert(std::is_enum_v<E>);
  return Choice<S>{names, [](const S& s) { return static_cast<int>(s.*M); },
                   [](S& s, int i) { s.*M = static_cast<E>(i); }};
}

template <class S>
using Member = std::variant<double S::*, bool S::*, std::int32_t S::*, std::int64_t S::*,
                            std::uint64_t S::*, Choice<S>>;

template <class S>
struct Field {
  std::string_view section;  // TOML table
  std::string_view key;      // TOML key, carrying the unit where it is not SI
  Member<S> member;
  Unit unit;                  // file unit
  Range range;                // allowed values, file unit
  std::string_view doc;       // one line, written as the comment above the key
  std::string_view dem_name;  // the member's name, as dem::ParameterError::field reports it
};

constexpr std::array<std::string_view, 2> kBondRadiusNames{"min", "mean"};
constexpr std::array<std::string_view, 3> kDampingNames{"local", "viscous", "none"};
// In the order of dem::Lattice; the bending scene has no random packing yet.
constexpr std::array<std::string_view, 3> kPackingNames{"hcp", "fcc", "random"};
constexpr std::array<std::string_view, 2> kLatticeNames{"hcp", "fcc"};
constexpr std::array<std::string_view, 3> kSizeDistributionNames{"monodisperse", "uniform", "lognormal"};
constexpr std::array<std::string_view, 2> kStackingNames{"width", "height"};
constexpr std::array<std::string_view, 3> kSectionNames{"nominal", "envelope", "tributary"};
constexpr std::array<std::string_view, 2> kSupportsNames{"fixed", "roller"};
constexpr std::array<std::string_view, 2> kSpeedScalingNames{"material", "none"};
// In the order of the dem::Scene alternatives.
constexpr std::array<std::string_view, 2> kSceneNames{"compression", "bending"};
static_assert(std::variant_size_v<dem::Scene> == kSceneNames.size());
static_assert(std::is_same_v<std::variant_alternative_t<0, dem::Scene>, dem::CompressionScene>);
static_assert(std::is_same_v<std::variant_alternative_t<1, dem::Scene>, dem::BendingScene>);

using M = dem::Material;
constexpr std::array<Field<M>, 14> kMaterialFields{{
    {"material", "E_GPa", &M::youngs_modulus, kGPa, closed(1e-3, 1e3),
     "Young's modulus E; bond normal stiffness Kn = E A / (Ra + Rb)", "youngs_modulus"},
    {"material", "density_kg_m3", &M::density, kKgM3, closed(1, 1e5), "particle density rho", "density"},
    {"material", "sigma_n_MPa", &M::sigma_n, kMPa, open_closed(0, 1e4),
     "bond tensile strength sigma_n^b (Eqs. 5-7)", "sigma_n"},
    {"material", "sigma_s_MPa", &M::sigma_s, kMPa, open_closed(0, 1e4),
     "bond shear strength sigma_s^b (Eq. 3; Table 1: 0.5 sigma_n^b)", "sigma_s"},
    {"material", "mu_b", &M::mu_b, kOne, closed(0, 10), "bond friction coefficient (Eq. 3)",
     "mu_b"},
    {"material", "mu", &M::mu, kOne, closed(0, 10),
     "friction between particles once their bond has broken", "mu"},
    {"material", "mu_wall", &M::mu_wall, kOne, closed(0, 10),
     "friction between particles and plates or cylinders", "mu_wall"},
    {"material", "ks_over_kn", &M::ks_over_kn, kOne, open_closed(0, 10),
     "bond shear stiffness Ks / Kn = 1 / beta (Table 1: beta = 2)", "ks_over_kn"},
    {"material", "kns_over_kn", &M::kns_over_kn, kOne, open_closed(0, 1000),
     "tensile softening stiffness Kns / Kn (Fig. 2a)", "kns_over_kn"},
    {"material", "wall_kn_factor", &M::wall_kn_factor, kOne, open_closed(0, 100),
     "tool normal stiffness as a multiple of the particle pair Kn", "wall_kn_factor"},
    {"material", "bond_radius", choice<&M::bond_radius>(kBondRadiusNames), kOne, kAny,
     "bond disk radius: min(Ra, Rb) or the mean (Ra + Rb) / 2", "bond_radius"},
    {"imperfections", "position_jitter", &M::position_jitter, kOne, closed(0, 0.1),
     "uniform random offset of each particle centre, fraction of D (0 = perfect lattice)",
     "position_jitter"},
    {"imperfections", "weibull_modulus", &M::weibull_modulus, kOne, off_or(0, closed(1, 1000)),
     "Weibull modulus of the bond strength scatter (0 = no scatter)", "weibull_modulus"},
    {"imperfections", "seed", &M::seed, kOne, ge(0), "random seed of the imperfections", "seed"},
}};

using C = dem::CompressionScene;
constexpr std::array<Field<C>, 11> kCompressionFields{{
    {"compression", "diameter_mm", &C::diameter, kMm, closed_open(0.1, 1000), "particle diameter D",
     "diameter"},
    {"compression", "a1_mm", &C::a1, kMm, closed_open(0, 10000),
     "nominal section a1 along the rows (Eq. 10: sigma_c = P_max / (a1 a2))", "a1"},
    {"compression", "a2_mm", &C::a2, kMm, closed_open(0, 10000),
     "nominal section a2 across the rows", "a2"},
    {"compression", "height_mm", &C::height, kMm, open(0, 10000),
     "sample height H1 along the loading (stacking) axis", "height"},
    {"compression", "loading_speed_m_s", &C::loading_speed, kMs, open_closed(0, 100),
     "top plate speed once a bond has started to soften (quasi-static)", "loading_speed"},
    {"compression", "approach_speed_m_s", &C::approach_speed, kMs, open_closed(0, 100),
     "top plate speed before any bond softens (the elastic approach; >= loading_speed_m_s)",
     "approach_speed"},
    {"compression", "loading_speed_scaling", choice<&C::speed_scaling>(kSpeedScalingNames), kOne, kAny,
     "material: both speeds are for E = 1 GPa, rho = 920 kg/m^3, sigma_n^b = 0.74 MPa and scale by "
     "(sigma_n^b / 0.74 MPa) sqrt(1 GPa 920 kg/m^3 / (E rho)); none: as given",
     "speed_scaling"},
    {"compression", "section", choice<&C::section>(kSectionNames), kOne, kAny,
     "a1 x a2 in Eq. 10: nominal, sphere envelope, or tributary (n x spacing); as bending.section",
     "section"},
    {"compression", "lattice", choice<&C::lattice>(kPackingNames), kOne, kAny,
     "particle packing: a lattice, or a dense random packing seeded by imperfections.seed",
     "lattice"},
    {"compression", "size_ratio", &C::size_ratio, kOne, closed(1, 10),
     "random packing: D_max / D_min, the mean diameter being diameter_mm (1 = monodisperse)",
     "size_ratio"},
    {"compression", "size_distribution", choice<&C::size_distribution>(kSizeDistributionNames), kOne,
     kAny, "random packing: diameters uniform or lognormal between D_min and D_max", "size_distribution"},
}};

using B = dem::BendingScene;
constexpr std::array<Field<B>, 14> kBendingFields{{
    {"bending", "diameter_mm", &B::diameter, kMm, closed_open(0.1, 1000), "particle diameter D", "diameter"},
    {"bending", "width_mm", &B::width, kMm, closed_open(0, 10000), "beam width b1 (Eq. 11)",
     "width"},
    {"bending", "height_mm", &B::height, kMm, open(0, 10000),
     "beam height h1 = b2, vertical, the loading direction (Eq. 11)", "height"},
    {"bending", "length_mm", &B::length, kMm, open(0, 100000), "beam length L1", "length"},
    {"bending", "span_mm", &B::span, kMm, gt(0),
     "support span S, below length_mm (Eq. 11: sigma_f = 3/2 P_max S / (b1 h1^2)); used rounded to a "
     "whole number of D (the result's span_mm)", "span"},
    {"bending", "support_radius_mm", &B::support_radius, kMm, open(0, 1000),
     "support cylinder radius", "support_radius"},
    {"bending", "nose_radius_mm", &B::nose_radius, kMm, open(0, 1000), "loading cylinder radius",
     "nose_radius"},
    {"bending", "loading_speed_m_s", &B::loading_speed, kMs, open_closed(0, 100),
     "loading cylinder speed once a bond has started to soften (quasi-static)", "loading_speed"},
    {"bending", "approach_speed_m_s", &B::approach_speed, kMs, open_closed(0, 100),
     "loading cylinder speed before any bond softens (the elastic approach; >= loading_speed_m_s)",
     "approach_speed"},
    {"bending", "loading_speed_scaling", choice<&B::speed_scaling>(kSpeedScalingNames), kOne, kAny,
     "material: both speeds are for E = 1 GPa, rho = 920 kg/m^3, sigma_n^b = 0.74 MPa and scale by "
     "(sigma_n^b / 0.74 MPa) sqrt(1 GPa 920 kg/m^3 / (E rho)); none: as given",
     "speed_scaling"},
    {"bending", "stacking", choice<&B::stacking>(kStackingNames), kOne, kAny,
     "direction in which the lattice layers stack: across the width or up the height", "stacking"},
    {"bending", "section", choice<&B::section>(kSectionNames), kOne, kAny,
     "b1 x h1 in Eq. 11: nominal, sphere envelope, or tributary (n x spacing); as compression.section",
     "section"},
    {"bending", "lattice", choice<&B::lattice>(kLatticeNames), kOne, kAny, "particle packing",
     "lattice"},
    {"bending", "supports", choice<&B::supports>(kSupportsNames), kOne, kAny,
     "support cylinders with the tool friction mu_wall, or rollers without tangential force",
     "supports"},
}};

using R = dem::RunOptions;
constexpr std::array<Field<R>, 14> kRunFields{{
    {"run", "dt_fraction", &R::dt_fraction, kOne, closed(1e-3, 10),
     "time step / critical step 2 / omega_max (above 1 only with allow_overcritical)",
     "dt_fraction"},
    {"run", "allow_overcritical", &R::allow_overcritical, kOne, kAny,
     "permit dt_fraction > 1 (stability tests only)", "allow_overcritical"},
    {"run", "damping", choice<&R::damping>(kDampingNames), kOne, kAny,
     "Cundall local non-viscous damping, viscous contact damping, or none", "damping"},
    {"run", "local_damping", &R::local_damping, kOne, closed_open(0, 1),
     "local damping coefficient (damping = \"local\")", "local_damping"},
    {"run", "viscous_damping", &R::viscous_damping, kOne, closed(0, 1),
     "viscous contact damping, fraction of critical (damping = \"viscous\")", "viscous_damping"},
    {"run", "stop_fraction", &R::stop_fraction, kOne, open(0, 1),
     "stop once the load falls below this fraction of the peak (after a bond broke)",
     "stop_fraction"},
    {"run", "stop_hold_periods", &R::stop_hold_periods, kOne, closed(0, 10),
     "... and stays below it over this many periods 2 pi sqrt(M delta_peak / P_peak) of the "
     "loaded sample (a dip of a vibration after a local break recovers within half a period)",
     "stop_hold_periods"},
    {"run", "max_displacement_mm", &R::max_displacement, kMm, closed_open(0, 10000),
     "tool displacement limit (0 = scene default)", "max_displacement"},
    {"run", "gravity", &R::gravity, kOne, kAny, "gravity, 9.81 m/s^2 downwards", "gravity"},
    {"run", "max_steps", &R::max_steps, kOne, ge(1), "time-step limit", "max_steps"},
    {"run", "curve_every", &R::curve_every, kOne, ge(1), "record the load curve every n steps",
     "curve_every"},
    {"run", "check_every", &R::check_every, kOne, closed(1, 100000),
     "divergence checks every n steps", "check_every"},
    {"run", "runaway_speed_factor", &R::runaway_speed_factor, kOne, gt(0),
     "a particle faster than this x sqrt(E / rho) has diverged", "runaway_speed_factor"},
    {"output", "snapshot_every", &R::snapshot_every, kOne, ge(0),
     "particle snapshots every n steps (0 = none)", "snapshot_every"},
}};

// A member added to a dem struct must get a row above (or the build stops here): the number of
// fields an aggregate accepts in brace initialisation is counted at compile time.
struct AnyValue {
  template <class T>
  constexpr operator T() const noexcept;
};
template <class T, class... A>
constexpr std::size_t member_count() {
  if constexpr (requires { T{A{}..., AnyValue{}}; })
    return member_count<T, A..., AnyValue>();
  else
    return sizeof...(A);
}
static_assert(member_count<dem::Material>() == kMaterialFields.size(),
              "dem::Material has a member without a row in kMaterialFields");
static_assert(member_count<dem::CompressionScene>() == kCompressionFields.size(),
              "dem::CompressionScene has a member without a row in kCompressionFields");
static_assert(member_count<dem::BendingScene>() == kBendingFields.size(),
              "dem::BendingScene has a member without a row in kBendingFields");
static_assert(member_count<dem::RunOptions>() == kRunFields.size(),
              "dem::RunOptions has a member without a row in kRunFields");

struct Section {
  std::string_view name;
  std::string_view doc;
};
constexpr std::array<Section, 6> kSections{{
    {"material", "Bond and contact parameters (Ji et al. 2016, Table 1)."},
    {"imperfections", "Seeded imperfections (docs/model.md 5.4); defaults: the perfect lattice."},
    {"compression", "Uniaxial compression (Fig. 3): sigma_c = P_max / (a1 a2), Eq. 10."},
    {"bending", "Three-point bending (Fig. 4): sigma_f = 3/2 P_max S / (b1 h1^2), Eq. 11."},
    {"run", "Time integration, damping and stopping."},
    {"output", "Output written during the run."},
}};

// Calls f on every descriptor table.
template <class F>
void for_each_table(F&& f) {
  f(kMaterialFields);
  f(kCompressionFields);
  f(kBendingFields);
  f(kRunFields);
}

template <class S>
std::string dotted(const Field<S>& f) {
  return std::string(f.section) + "." + std::string(f.key);
}

bool is_section(std::string_view name) {
  return std::any_of(kSections.begin(), kSections.end(),
                     [&](const Section& s) { return s.name == name; });
}

// ---------------------------------------------------------------------------------------------
// Messages.

// The value as TOML would print it, shortened; for messages.
std::string value_text(const toml::node& n) {
  if (auto v = n.as_floating_point()) return number_text(v->get());
  if (auto v = n.as_integer()) return std::to_string(v->get());
  if (auto v = n.as_boolean()) return v->get() ? "true" : "false";
  if (auto v = n.as_string()) return toml_quote(v->get());
  std::ostringstream os;
  n.visit([&](const auto& x) { os << x; });
  std::string s = os.str();
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

std::string names_text(std::span<const std::string_view> names) {
  std::string s;
  for (size_t i = 0; i < names.size(); ++i) s += (i ? " | " : "") + toml_quote(names[i]);
  return s;
}

// Where a node came from: its own source path when it differs from the file being parsed (an
// override from "--set"), with the line and column only for the file itself.
ConfigError error_at(const toml::node* n, const std::string& file, const std::string& key,
                     const std::string& detail) {
  if (n) {
    const auto& src = n->source();
    if (src.path && *src.path != file) return ConfigError(*src.path, key, detail);
    if (src.begin.line > 0)
      return ConfigError(file, key, detail, static_cast<int>(src.begin.line),
                         static_cast<int>(src.begin.column));
  }
  return ConfigError(file, key, detail);
}

ConfigError range_error(const toml::node* n, const std::string& file, const std::string& key,
                        const std::string& value, const std::string& range) {
  return error_at(n, file, key, key + " = " + value + " is out of range (allowed: " + range + ")");
}

// Case-insensitive edit distance.
size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (same ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::pair<std::string_view, std::string_view> split_dotted(std::string_view k) {
  const auto dot = k.find('.');
  if (dot == std::string_view::npos) return {std::string_view{}, k};
  return {k.substr(0, dot), k.substr(dot + 1)};
}

// The closest known keys (or sections, for a name without a dot), best first; a key in the
// wrong section ("material.seed") finds its own section ("imperfections.seed").
std::vector<std::string> suggestions(const std::string& unknown) {
  const auto [sec, leaf] = split_dotted(unknown);
  std::vector<std::pair<size_t, std::string>> scored;
  if (sec.empty()) {
    for (const auto& s : kSections) scored.emplace_back(edit_distance(leaf, s.name), s.name);
    scored.emplace_back(edit_distance(leaf, "scene"), "scene");
  }
  for (const auto& k : known_keys()) {
    const auto [ks, kl] = split_dotted(k);
    if (ks.empty()) continue;
    size_t score = edit_distance(unknown, k);
    if (!sec.empty()) {
      // The key without its unit ("diameter" for "diameter_mm") is one edit away.
      const bool unit_missing =
          kl.size() > leaf.size() && kl.substr(0, leaf.size()) == leaf && kl[leaf.size()] == '_';
      const size_t leaf_score = unit_missing ? 1 : edit_distance(leaf, kl);
      score = std::min(score, leaf_score + (sec == ks ? 0 : 1));
    }
    scored.emplace_back(score, k);
  }
  const size_t limit = std::max<size_t>(2, leaf.size() / 3);
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::string> out;
  for (const auto& [score, name] : scored)
    if (score <= limit && score == scored.front().first && out.size() < 3) out.push_back(name);
  return out;
}

std::string join(const std::vector<std::string>& v, std::string_view sep) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? std::string(sep) : "") + v[i];
  return s;
}

// "unknown key (did you mean run.damping?)", or the keys of its section when nothing is close.
std::string unknown_detail(const std::string& name) {
  if (is_section(name)) {
    std::vector<std::string> keys;
    for (const auto& k : known_keys())
      if (split_dotted(k).first == name) keys.push_back(k);
    return "is a section, not a key (its keys: " + join(keys, ", ") + ")";
  }
  const auto sec = split_dotted(name).first;
  const std::string what =
      sec.empty() && name != "scene" ? "unknown key or section" : "unknown key";
  const auto close = suggestions(name);
  if (!close.empty()) return what + " (did you mean " + join(close, " or ") + "?)";
  if (!sec.empty() && is_section(sec)) {
    std::vector<std::string> keys;
    for (const auto& k : known_keys())
      if (split_dotted(k).first == sec) keys.push_back(k);
    return what + " (known keys in [" + std::string(sec) + "]: " + join(keys, ", ") + ")";
  }
  std::vector<std::string> top;
  for (const auto& s : kSections) top.emplace_back(s.name);
  return what + " (known: scene and the sections " + join(top, ", ") + ")";
}

// ---------------------------------------------------------------------------------------------
// Reading.

const toml::node* find(const toml::table& t, std::string_view section, std::string_view key) {
  const toml::table* s = t.get_as<toml::table>(section);
  return s ? s->get(key) : nullptr;
}

template <class S>
void read_field(const Field<S>& f, const toml::node& n, S& s, const std::string& file) {
  const std::string key = dotted(f);
  const auto type_error = [&](const std::string& expected) {
    return error_at(&n, file, key,
                    "expected " + expected + ", got " + toml_type_name(n) + " (" + value_text(n) + ")");
  };
  const auto integer = [&](std::int64_t lo, std::int64_t hi, std::string_view bits) {
    const auto* v = n.as_integer();
    if (!v) throw type_error("an integer");
    const std::int64_t i = v->get();
    if (!f.range.contains(static_cast<double>(i)))
      throw range_error(&n, file, key, std::to_string(i), f.range.text(f.unit));
    if (i < lo || i > hi)
      throw range_error(&n, file, key, std::to_string(i),
                        f.range.text(f.unit) + ", a " + std::string(bits) + " integer");
    return i;
  };
  std::visit(
      [&](const auto& m) {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, double S::*>) {
          double y;
          if (const auto* d = n.as_floating_point())
            y = d->get();
          else if (const auto* i = n.as_integer())
            y = static_cast<double>(i->get());  // 1 means 1.0
          else
            throw type_error(f.unit.name.empty() ? std::string("a number")
                                                 : "a number in " + std::string(f.unit.name));
          if (!f.range.contains(y))
            throw range_error(&n, file, key, number_text(y), f.range.text(f.unit));
          s.*m = to_si(y, f.unit);
        } else if constexpr (std::is_same_v<T, bool S::*>) {
          const auto* b = n.as_boolean();
          if (!b) throw type_error("a boolean (true or false)");
          s.*m = b->get();
        } else if constexpr (std::is_same_v<T, std::int32_t S::*>) {
          s.*m = static_cast<std::int32_t>(integer(std::numeric_limits<std::int32_t>::min(),
                                                   std::numeric_limits<std::int32_t>::max(),
                                                   "32-bit"));
        } else if constexpr (std::is_same_v<T, std::int64_t S::*>) {
          s.*m = integer(std::numeric_limits<std::int64_t>::min(),
                         std::numeric_limits<std::int64_t>::max(), "64-bit");
        } else if constexpr (std::is_same_v<T, std::uint64_t S::*>) {
          s.*m = static_cast<std::uint64_t>(
              integer(0, std::numeric_limits<std::int64_t>::max(), "non-negative"));
        } else {
          const auto* str = n.as_string();
          if (!str) throw type_error("a string, one of " + names_text(m.names));
          const auto it = std::find(m.names.begin(), m.names.end(), str->get());
          if (it == m.names.end())
            throw error_at(&n, file, key,
                           key + " = " + toml_quote(str->get()) +
                               " is not allowed (allowed: " + names_text(m.names) + ")");
          m.set(s, static_cast<int>(it - m.names.begin()));
        }
      },
      f.member);
}

template <class S, size_t N>
void read_fields(const std::array<Field<S>, N>& fields, const toml::table& t, S& s,
                 const std::string& file) {
  for (const auto& f : fields)
    if (const toml::node* n = find(t, f.section, f.key)) read_field(f, *n, s, file);
}

// dem's range texts are SI ("(0, length) m"); restate one in the file's unit and key names
// ("(0, length_mm) mm").
template <class S, size_t N>
std::string file_range_text(const std::string& range, const Field<S>& f,
                            const std::array<Field<S>, N>& fields) {
  const std::string si_suffix = " " + std::string(f.unit.si);
  const bool convert =
      f.unit.exp10 != 0 && range.size() > si_suffix.size() &&
      range.compare(range.size() - si_suffix.size(), si_suffix.size(), si_suffix) == 0;
  const std::string body = convert ? range.substr(0, range.size() - si_suffix.size()) : range;
  const auto word_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  };
  std::string out;
  for (size_t i = 0; i < body.size();) {
    if (!word_char(body[i])) {
      out += body[i++];
      continue;
    }
    size_t j = i;
    while (j < body.size() && (word_char(body[j]) || body[j] == '.' ||
                               ((body[j] == '+' || body[j] == '-') && j > i &&
                                (body[j - 1] == 'e' || body[j - 1] == 'E'))))
      ++j;
    std::string word = body.substr(i, j - i);
    double v;
    const auto p = std::from_chars(word.data(), word.data() + word.size(), v);
    if (p.ec == std::errc() && p.ptr == word.data() + word.size()) {
      if (convert) word = number_text(to_file(v, f.unit));
    } else {
      for (const auto& g : fields)
        if (g.dem_name == word) word = std::string(g.key);
    }
    out += word;
    i = j;
  }
  if (convert) out += " " + std::string(f.unit.name);
  return out;
}

// Runs dem's validate() and restates a ParameterError with the TOML key, the file value and unit.
template <class S, size_t N>
void validate(const S& s, const std::array<Field<S>, N>& fields, const toml::table& t,
              const std::string& file) {
  try {
    s.validate();
  } catch (const dem::ParameterError& e) {
    const auto f = std::find_if(fields.begin(), fields.end(),
                                [&](const Field<S>& g) { return g.dem_name == e.field; });
    if (f == fields.end()) throw ConfigError(file, "", e.what());
    const std::string value = number_text(to_file(e.value, f->unit));
    throw range_error(find(t, f->section, f->key), file, dotted(*f), value,
                      file_range_text(e.range, *f, fields));
  }
}

// ---------------------------------------------------------------------------------------------
// Writing.

template <class S>
std::string write_value(const Field<S>& f, const S& s) {
  return std::visit(
      [&](const auto& m) -> std::string {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, double S::*>) {
          return toml_float(to_file(s.*m, f.unit));
        } else if constexpr (std::is_same_v<T, bool S::*>) {
          return s.*m ? "true" : "false";
        } else if constexpr (std::is_same_v<T, std::uint64_t S::*>) {
          if (s.*m > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            throw std::out_of_range(dotted(f) + " = " + std::to_string(s.*m) +
                                    " does not fit a TOML integer (at most 2^63 - 1)");
          return std::to_string(s.*m);
        } else if constexpr (std::is_same_v<T, Choice<S>>) {
          const int i = m.get(s);
          if (i < 0 || i >= static_cast<int>(m.names.size()))
            throw std::out_of_range(dotted(f) + ": invalid enumerator " + std::to_string(i));
          return toml_quote(m.names[static_cast<size_t>(i)]);
        } else {
          return std::to_string(s.*m);
        }
      },
      f.member);
}

template <class S>
std::string allowed_text(const Field<S>& f) {
  return std::visit(
      [&](const auto& m) -> std::string {
        using T = std::decay_t<decltype(m)>;
        if constexpr (std::is_same_v<T, bool S::*>)
          return "true | false";
        else if constexpr (std::is_same_v<T, Choice<S>>)
          return names_text(m.names);
        else
          return f.range.text(f.unit);
      },
      f.member);
}

template <class S, size_t N>
void write_section(std::string& out, std::string_view section,
                   const std::array<Field<S>, N>& fields, const S& s) {
  for (const auto& f : fields) {
    if (f.section != section) continue;
    std::string doc(f.doc);
    doc[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(doc[0])));
    out += comment(doc + ". Allowed: " + allowed_text(f) + ".");
    out += std::string(f.key) + " = " + write_value(f, s) + "\n";
  }
}

template <class S, size_t N>
bool equal(const std::array<Field<S>, N>& fields, const S& a, const S& b) {
  for (const auto& f : fields) {
    const bool same = std::visit(
        [&](const auto& m) {
          if constexpr (std::is_same_v<std::decay_t<decltype(m)>, Choice<S>>)
            return m.get(a) == m.get(b);
          else
            return a.*m == b.*m;
        },
        f.member);
    if (!same) return false;
  }
  return true;
}

// Inserts value (copied, or moved with its source) at a known dotted key.
template <class Node>
void set_known(toml::table& t, const std::string& key, Node&& value, const std::string& source) {
  const auto [sec, leaf] = split_dotted(key);
  if (sec.empty()) {
    t.insert_or_assign(std::string(leaf), std::forward<Node>(value));
    return;
  }
  toml::node* s = t.get(sec);
  if (!s) s = &t.insert(std::string(sec), toml::table{}).first->second;
  toml::table* st = s->as_table();
  if (!st)
    throw ConfigError(source, std::string(sec),
                      "expected a table, got " + toml_type_name(*s) + " (" + value_text(*s) + ")");
  st->insert_or_assign(std::string(leaf), std::forward<Node>(value));
}

}  // namespace

// -----------------------------------------------------------------------------------------------
// Public API.

ConfigError::ConfigError(std::string f, std::string k, std::string d, int l, int c)
    : std::runtime_error([&] {
        std::string s = f;
        if (l > 0) s += ":" + std::to_string(l) + ":" + std::to_string(c);
        if (!s.empty()) s += ": ";
        if (!k.empty()) s += k + ": ";
        return s + d;
      }()),
      file(std::move(f)),
      key(std::move(k)),
      detail(std::move(d)),
      line(l),
      column(c) {}

bool operator==(const RunConfig& a, const RunConfig& b) {
  if (a.scene_name != b.scene_name || a.scene.index() != b.scene.index()) return false;
  if (!equal(kMaterialFields, a.material, b.material) || !equal(kRunFields, a.run, b.run))
    return false;
  if (const auto* ca = std::get_if<dem::CompressionScene>(&a.scene))
    return equal(kCompressionFields, *ca, std::get<dem::CompressionScene>(b.scene));
  return equal(kBendingFields, std::get<dem::BendingScene>(a.scene),
               std::get<dem::BendingScene>(b.scene));
}

RunConfig default_config(const std::string& scene_name) {
  RunConfig c;
  if (scene_name == kSceneNames[0])
    c.scene = dem::CompressionScene{};
  else if (scene_name == kSceneNames[1])
    c.scene = dem::BendingScene{};
  else
    throw std::invalid_argument("unknown scene \"" + scene_name +
                                "\" (allowed: " + names_text(kSceneNames) + ")");
  c.scene_name = scene_name;
  return c;
}

toml::table read_toml_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ConfigError(path, "", "cannot read: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(path, "", std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ConfigError(path, "", std::string("cannot read: ") + std::strerror(errno));
  if (const auto at = non_ascii_outside_strings(text.str()))
    throw ConfigError(path, "", "syntax error: a non-ASCII character outside a string or comment", at->line,
                      at->column);
#if TOML_EXCEPTIONS
  try {
    return toml::parse(text.str(), path);
  } catch (const toml::parse_error& e) {
    throw ConfigError(path, "", "syntax error: " + std::string(e.description()),
                      static_cast<int>(e.source().begin.line),
                      static_cast<int>(e.source().begin.column));
  }
#else
  toml::parse_result r = toml::parse(text.str(), path);
  if (!r) {
    const auto& e = r.error();
    throw ConfigError(path, "", "syntax error: " + std::string(e.description()),
                      static_cast<int>(e.source().begin.line),
                      static_cast<int>(e.source().begin.column));
  }
  return std::move(r).table();
#endif
}

namespace {
// Parses "v = <text>" with the override's source as its path; nullopt when it is not exactly one
// TOML value.
std::optional<toml::table> parse_value(const std::string& text, const std::string& source) {
  // Values of run files are numbers, booleans and ASCII names: refuse any other byte before
  // toml++ sees it (its 3.3 release reaches undefined behaviour on some, found by fuzz/).
  for (const char ch : text)
    if (static_cast<unsigned char>(ch) >= 0x80 || (static_cast<unsigned char>(ch) < 0x20 && ch != '\t'))
      return std::nullopt;
#if TOML_EXCEPTIONS
  try {
    toml::table t = toml::parse("v = " + text, source);
    if (t.size() == 1 && t.contains("v")) return t;
  } catch (const toml::parse_error&) {
  }
#else
  toml::parse_result r = toml::parse("v = " + text, source);
  if (r && r.table().size() == 1 && r.table().contains("v")) return std::move(r).table();
#endif
  return std::nullopt;
}

std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return std::string(s.substr(b, e - b + 1));
}
}  // namespace

void apply_override(toml::table& t, const std::string& assignment, const std::string& source) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw ConfigError(source, assignment, "expected section.key=value (e.g. run.dt_fraction=0.5)");
  const std::string key = trim(std::string_view(assignment).substr(0, eq));
  const std::string text = trim(std::string_view(assignment).substr(eq + 1));
  if (!is_known_key(key)) throw ConfigError(source, key, unknown_detail(key));
  // A bare word that is not TOML (local) is a string; either way the node keeps `source` as
  // its path, so a type or range error names the override instead of the file.
  std::optional<toml::table> v = parse_value(text, source);
  if (!v) v = parse_value(toml_quote(text), source);
  if (!v) throw ConfigError(source, key, "cannot read the value " + toml_quote(text));
  set_known(t, key, std::move(*v->get("v")), source);
}

void set_value(toml::table& t, const std::string& dotted_key, const toml::node& value) {
  if (!is_known_key(dotted_key)) throw ConfigError("", dotted_key, unknown_detail(dotted_key));
  set_known(t, dotted_key, value, "");
}

RunConfig parse_config(const toml::table& t, const std::string& file) {
  // Every key that nothing reads is an error, all of them listed at once.
  struct Unknown {
    std::string name;
    int line, column;
  };
  std::vector<Unknown> unknown;
  const auto note = [&](std::string name, const toml::key& k) {
    unknown.push_back({std::move(name), static_cast<int>(k.source().begin.line),
                       static_cast<int>(k.source().begin.column)});
  };
  for (const auto& [k, node] : t) {
    const std::string name(k.str());
    if (name == "scene") continue;
    if (!is_section(name)) {
      note(name, k);
      continue;
    }
    if (const auto* st = node.as_table())
      for (const auto& [k2, node2] : *st) {
        std::string key = name + "." + std::string(k2.str());
        if (!is_known_key(key)) note(std::move(key), k2);
      }
  }
  if (unknown.size() == 1) {
    const auto& u = unknown.front();
    throw ConfigError(file, u.name, unknown_detail(u.name), u.line, u.column);
  }
  if (!unknown.empty()) {
    std::vector<std::string> names, details;
    for (const auto& u : unknown) {
      names.push_back(u.name);
      details.push_back(u.name + (u.line > 0 ? " (line " + std::to_string(u.line) + ")" : "") +
                        ": " + unknown_detail(u.name));
    }
    throw ConfigError(file, join(names, ", "),
                      std::to_string(unknown.size()) + " unknown keys: " + join(details, "; "));
  }
  for (const auto& s : kSections)
    if (const toml::node* n = t.get(s.name); n && !n->is_table())
      throw error_at(n, file, std::string(s.name),
                     "expected a table [" + std::string(s.name) + "], got " + toml_type_name(*n) + " (" +
                         value_text(*n) + ")");

  RunConfig c;
  if (const toml::node* n = t.get("scene")) {
    const auto* str = n->as_string();
    if (!str)
      throw error_at(n, file, "scene",
                     "expected a string, one of " + names_text(kSceneNames) + ", got " +
                         toml_type_name(*n) + " (" + value_text(*n) + ")");
    if (std::find(kSceneNames.begin(), kSceneNames.end(), str->get()) == kSceneNames.end())
      throw error_at(n, file, "scene",
                     "scene = " + toml_quote(str->get()) +
                         " is not allowed (allowed: " + names_text(kSceneNames) + ")");
    c.scene_name = str->get();
  }

  // Both scene sections are read and checked; the one named by `scene` is kept.
  dem::CompressionScene compression;
  dem::BendingScene bending;
  read_fields(kMaterialFields, t, c.material, file);
  read_fields(kCompressionFields, t, compression, file);
  read_fields(kBendingFields, t, bending, file);
  read_fields(kRunFields, t, c.run, file);
  validate(c.material, kMaterialFields, t, file);
  validate(compression, kCompressionFields, t, file);
  validate(bending, kBendingFields, t, file);
  validate(c.run, kRunFields, t, file);
  if (c.scene_name == kSceneNames[0])
    c.scene = compression;
  else
    c.scene = bending;
  return c;
}

RunConfig as_written(const RunConfig& c) {
  const std::string text = to_toml(c);
#if TOML_EXCEPTIONS
  return parse_config(toml::parse(text, std::string_view("to_toml")), "to_toml");
#else
  toml::parse_result r = toml::parse(text, std::string_view("to_toml"));
  return parse_config(r.table(), "to_toml");
#endif
}

RunConfig load_config(const std::string& path, const std::vector<std::string>& overrides) {
  toml::table t = read_toml_file(path);
  for (const auto& o : overrides) apply_override(t, o, "--set");
  return parse_config(t, path);
}

std::string to_toml(const RunConfig& c) {
  const size_t active = c.scene.index();
  const std::string name(kSceneNames[active]);
  std::string out =
      "# icedem run configuration. Every key is listed; a missing key takes its default and an\n"
      "# unknown key is an error. SI units unless the key name carries another unit.\n";
  out += "scene = " + toml_quote(name) + "  # " + names_text(kSceneNames) + "\n";

  const dem::CompressionScene compression =
      active == 0 ? std::get<0>(c.scene) : dem::CompressionScene{};
  const dem::BendingScene bending = active == 1 ? std::get<1>(c.scene) : dem::BendingScene{};
  const auto section = [&](std::string_view sec, std::string_view note = {}) {
    const auto s = std::find_if(kSections.begin(), kSections.end(),
                                [&](const Section& x) { return x.name == sec; });
    out += "\n" + comment(s->doc);
    if (!note.empty()) out += comment(note);
    out += "[" + std::string(sec) + "]\n";
    write_section(out, sec, kMaterialFields, c.material);
    write_section(out, sec, kCompressionFields, compression);
    write_section(out, sec, kBendingFields, bending);
    write_section(out, sec, kRunFields, c.run);
  };
  section(kSceneNames[active]);
  for (const auto& s : kSections)
    if (s.name != kSceneNames[0] && s.name != kSceneNames[1]) section(s.name);
  const std::string other(kSceneNames[1 - active]);
  section(other, "Not used while scene = \"" + name + "\" (defaults); read when scene = \"" +
                     other + "\".");
  return out;
}

std::vector<std::string> section_rule_names() {
  return {kSectionNames.begin(), kSectionNames.end()};
}

std::vector<std::string> section_overrides(const std::string& rule) {
  return {"compression.section=" + rule, "bending.section=" + rule};
}

std::vector<std::string> known_keys() {
  std::vector<std::string> keys;
  for (const auto& s : kSections)
    for_each_table([&](const auto& fields) {
      for (const auto& f : fields)
        if (f.section == s.name) keys.push_back(dotted(f));
    });
  keys.emplace_back("scene");
  return keys;
}

bool is_known_key(const std::string& dotted_key) {
  static const std::vector<std::string> keys = known_keys();
  return std::find(keys.begin(), keys.end(), dotted_key) != keys.end();
}

namespace detail {

namespace {
// Values around and between the bounds of r, in file units.
std::vector<double> probes(const Range& r) {
  std::vector<double> v{-1e9, -1, -1e-9, 0,   1e-9, 1e-3, 0.1, 0.5,
                        1,    2,  10,    100, 1e3,  1e4,  1e5, 1e9};
  // Next to a bound of 0, a subnormal step would underflow to -0 in SI; 1e-300 does not.
  const auto below = [](double b) { return b == 0 ? -1e-300 : std::nextafter(b, -kInf); };
  const auto above = [](double b) { return b == 0 ? 1e-300 : std::nextafter(b, kInf); };
  for (double b : {r.lo, r.hi})
    if (std::isfinite(b))
      for (double x : {b, below(b), above(b), b - 1, b + 1}) v.push_back(x);
  return v;
}

template <class S, size_t N>
void check_table(const std::array<Field<S>, N>& fields, std::vector<std::string>& problems) {
  for (const auto& f : fields) {
    const std::string key = dotted(f);
    if (!is_section(f.section)) problems.push_back(key + ": section not in kSections");
    std::visit(
        [&](const auto& m) {
          using T = std::decay_t<decltype(m)>;
          if constexpr (std::is_same_v<T, double S::*> || std::is_same_v<T, std::int32_t S::*> ||
                        std::is_same_v<T, std::int64_t S::*>) {
            using V = std::remove_cvref_t<decltype(std::declval<S&>().*m)>;
            static const S defaults{};
            const double d = static_cast<double>(defaults.*m);
            const double file_default = std::is_same_v<V, double> ? to_file(d, f.unit) : d;
            if (!f.range.contains(file_default))
              problems.push_back(key + ": default " + shortest(file_default) + " outside " +
                                 f.range.text(f.unit));
            // A value dem rejects must name this field, so that its error maps back to the key.
            S bad{};
            if constexpr (std::is_same_v<V, double>)
              bad.*m = std::numeric_limits<double>::quiet_NaN();
            else
              bad.*m = std::numeric_limits<V>::min();
            try {
              bad.validate();
              problems.push_back(key + ": validate() accepts " +
                                 (std::is_same_v<V, double> ? "NaN" : "the type's minimum"));
            } catch (const dem::ParameterError& e) {
              if (e.field != f.dem_name)
                problems.push_back(key + ": validate() names " + e.field + ", the table " +
                                   std::string(f.dem_name));
            }
            // The key-level range may be looser than validate() (cross-field rules), never
            // stricter.
            for (double y : probes(f.range)) {
              if (f.range.contains(y)) continue;
              S s{};
              if constexpr (std::is_same_v<V, double>) {
                s.*m = to_si(y, f.unit);
              } else {
                if (y != std::floor(y) || y < double(std::numeric_limits<V>::min()) ||
                    y > double(std::numeric_limits<V>::max()))
                  continue;
                s.*m = static_cast<V>(y);
              }
              try {
                s.validate();
                problems.push_back(key + " = " + shortest(y) + ": rejected by the key range " +
                                   f.range.text(f.unit) + " but accepted by validate()");
              } catch (const dem::ParameterError&) {
              }
            }
          }
        },
        f.member);
  }
}
}  // namespace

std::vector<std::string> descriptor_problems() {
  std::vector<std::string> problems;
  for_each_table([&](const auto& fields) { check_table(fields, problems); });
  auto keys = known_keys();
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) != keys.end())
    problems.push_back("duplicate keys in the descriptor tables");
  return problems;
}

}  // namespace detail

}  // namespace io
