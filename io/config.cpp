#include "io/config.h"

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

#include "io/toml_text.h"

namespace io {

namespace {

using dem::Real;
constexpr double kInf = dem::Range::kInf;

constexpr std::array<std::string_view, 2> kBondRadiusNames{"min", "mean"};
constexpr std::array<std::string_view, 3> kDampingNames{"local", "viscous", "none"};
// In the order of dem::Lattice.
constexpr std::array<std::string_view, 3> kPackingNames{"hcp", "fcc", "random"};
constexpr std::array<std::string_view, 3> kSizeDistributionNames{"monodisperse", "uniform",
                                                                 "lognormal"};
constexpr std::array<std::string_view, 2> kSupportsNames{"fixed", "roller"};
constexpr std::array<std::string_view, 2> kSpeedScalingNames{"material", "none"};
// In the order of dem::LoadingProtocol.
constexpr std::array<std::string_view, 3> kLoadingProtocolNames{"two_speed", "balanced", "paced"};
// The two scenes' protocol keys say the same.
constexpr const char* kLoadingProtocolDoc =
    "two_speed: approach_speed_m_s until a bond softens, then loading_speed_m_s; balanced: the "
    "same approach, then loading_speed_m_s lowered, when needed, to keep the unbalanced force "
    "ratio sum |F_i| / P at most unbalanced_ratio; paced: an approach at rate_per_period / (2 pi) "
    "sqrt(P delta / M) within [loading_speed_m_s, approach_speed_m_s], then as balanced "
    "(docs/model.md 5.7)";
constexpr const char* kUnbalancedRatioDoc =
    "loading_protocol = \"balanced\" or \"paced\": the bound on the sum of the particles' "
    "out-of-balance "
    "forces over the load P";
constexpr const char* kRatePerPeriodDoc =
    "loading_protocol = \"paced\": the approach's growth of the load per period 2 pi sqrt(M "
    "delta / P) of the loaded sample (M its mass, delta the tool's displacement)";
constexpr const char* kTaperFromDoc =
    "the approach's taper: the bond utilization (the largest edge stress so far over sigma_n^b "
    "of any intact bond; 1 at the first softening) at which the approach speed starts to fall "
    "towards the loading speed (<= taper_to_utilization; 1: no taper)";
constexpr const char* kTaperToDoc =
    "the approach's taper: the bond utilization at which the speed has fallen, linearly in the "
    "utilization, to the loading speed (1: no taper; the approach ends at the first softening)";
constexpr std::array<std::string_view, 2> kStackingNames{"width", "height"};
constexpr std::array<std::string_view, 3> kSectionNames{"nominal", "envelope", "tributary"};
// In the order of dem::Confinement.
constexpr std::array<std::string_view, 3> kConfinementNames{"none", "pressure", "ratio"};
// In the order of the dem::Scene alternatives.
constexpr std::array<std::string_view, 2> kSceneNames{"compression", "bending"};
static_assert(std::variant_size_v<dem::Scene> == kSceneNames.size());
static_assert(std::is_same_v<std::variant_alternative_t<0, dem::Scene>, dem::CompressionScene>);
static_assert(std::is_same_v<std::variant_alternative_t<1, dem::Scene>, dem::BendingScene>);

using M = dem::Material;
constexpr std::array<Field<M>, 14> kMaterialFields{{
    {"material", "E_GPa", &M::youngs_modulus, kGPa, kDem,
     "Young's modulus E; bond normal stiffness Kn = E A / (Ra + Rb)", "youngs_modulus"},
    {"material", "density_kg_m3", &M::density, kKgM3, kDem, "particle density rho", "density"},
    {"material", "sigma_n_MPa", &M::sigma_n, kMPa, kDem,
     "bond tensile strength sigma_n^b (Eqs. 5-7)", "sigma_n"},
    {"material", "sigma_s_MPa", &M::sigma_s, kMPa, kDem,
     "bond shear strength sigma_s^b (Eq. 3; Table 1: 0.5 sigma_n^b)", "sigma_s"},
    {"material", "mu_b", &M::mu_b, kOne, kDem, "bond friction coefficient (Eq. 3)", "mu_b"},
    {"material", "mu", &M::mu, kOne, kDem, "friction between particles once their bond has broken",
     "mu"},
    {"material", "mu_wall", &M::mu_wall, kOne, kDem,
     "friction between particles and plates or cylinders", "mu_wall"},
    {"material", "ks_over_kn", &M::ks_over_kn, kOne, kDem,
     "bond shear stiffness Ks / Kn = 1 / beta (Table 1: beta = 2)", "ks_over_kn"},
    {"material", "kns_over_kn", &M::kns_over_kn, kOne, kDem,
     "tensile softening stiffness Kns / Kn (Fig. 2a)", "kns_over_kn"},
    {"material", "wall_kn_factor", &M::wall_kn_factor, kOne, kDem,
     "tool normal stiffness as a multiple of the particle pair Kn", "wall_kn_factor"},
    {"material", "bond_radius", choice<&M::bond_radius>(kBondRadiusNames), kOne, kAny,
     "bond disk radius: min(Ra, Rb) or the mean (Ra + Rb) / 2", "bond_radius"},
    {"imperfections", "position_jitter", &M::position_jitter, kOne, kDem,
     "uniform random offset of each particle centre, fraction of D (0 = perfect lattice)",
     "position_jitter"},
    {"imperfections", "weibull_modulus", &M::weibull_modulus, kOne, kDem,
     "Weibull modulus of the bond strength scatter (0 = no scatter)", "weibull_modulus"},
    {"imperfections", "seed", &M::seed, kOne, ge(0), "random seed of the imperfections", "seed"},
}};

using C = dem::CompressionScene;
constexpr std::array<Field<C>, 22> kCompressionFields{{
    {"compression", "diameter_mm", &C::diameter, kMm, kDem, "particle diameter D", "diameter"},
    {"compression", "a1_mm", &C::a1, kMm, kDem,
     "nominal section a1 along the rows (Eq. 10: sigma_c = P_max / (a1 a2))", "a1"},
    {"compression", "a2_mm", &C::a2, kMm, kDem, "nominal section a2 across the rows", "a2"},
    {"compression", "height_mm", &C::height, kMm, kDem,
     "sample height H1 along the loading (stacking) axis", "height"},
    {"compression", "loading_speed_m_s", &C::loading_speed, kMs, kDem,
     "top plate speed once a bond has started to soften (quasi-static; the most, when balanced)",
     "loading_speed"},
    {"compression", "approach_speed_m_s", &C::approach_speed, kMs, kDem,
     "top plate speed before any bond softens (the elastic approach; >= loading_speed_m_s)",
     "approach_speed"},
    {"compression", "loading_speed_scaling", choice<&C::speed_scaling>(kSpeedScalingNames), kOne,
     kAny,
     "material: both speeds are for E = 1 GPa, rho = 920 kg/m^3, sigma_n^b = 0.74 MPa and scale by "
     "(sigma_n^b / 0.74 MPa) sqrt(1 GPa 920 kg/m^3 / (E rho)); none: as given",
     "speed_scaling"},
    {"compression", "loading_protocol", choice<&C::loading_protocol>(kLoadingProtocolNames), kOne,
     kAny, kLoadingProtocolDoc, "loading_protocol"},
    {"compression", "unbalanced_ratio", &C::unbalanced_ratio, kOne, kDem, kUnbalancedRatioDoc,
     "unbalanced_ratio"},
    {"compression", "rate_per_period", &C::rate_per_period, kOne, kDem, kRatePerPeriodDoc,
     "rate_per_period"},
    {"compression", "taper_from_utilization", &C::taper_from_utilization, kOne, kDem, kTaperFromDoc,
     "taper_from_utilization"},
    {"compression", "taper_to_utilization", &C::taper_to_utilization, kOne, kDem, kTaperToDoc,
     "taper_to_utilization"},
    {"compression", "section", choice<&C::section>(kSectionNames), kOne, kAny,
     "a1 x a2 in Eq. 10: nominal, sphere envelope, or tributary (n x spacing); as bending.section",
     "section"},
    {"compression", "lattice", choice<&C::lattice>(kPackingNames), kOne, kAny,
     "particle packing: a lattice, or a dense random packing seeded by imperfections.seed",
     "lattice"},
    {"compression", "size_ratio", &C::size_ratio, kOne, kDem,
     "random packing: D_max / D_min, the mean diameter being diameter_mm (1 = monodisperse)",
     "size_ratio"},
    {"compression", "size_distribution", choice<&C::size_distribution>(kSizeDistributionNames),
     kOne, kAny, "random packing: diameters uniform or lognormal between D_min and D_max",
     "size_distribution"},
    {"compression", "spheres_across", &C::spheres_across, kOne, kDem,
     "resolution: 0 = diameter_mm as given; N = D is the shorter side of a1 x a2 over N (replaces "
     "diameter_mm)",
     "spheres_across"},
    {"compression", "platen_tilt_deg", &C::platen_tilt_deg, kOne, kDem,
     "top platen tilted by this angle [degrees] about the a2 axis (a seating check); a random "
     "packing is packed against the tilted plane, a lattice meets it at its highest spheres",
     "platen_tilt_deg"},
    {"compression", "confinement", choice<&C::confinement>(kConfinementNames), kOne, kAny,
     "side stress held by four servo-driven frictionless plates (docs/model.md 5.8): none "
     "(uniaxial), pressure (sigma_2 = sigma_3 = confining_pressure_MPa, applied first) or ratio "
     "(sigma_2 / sigma_1 = confinement_ratio throughout)",
     "confinement"},
    {"compression", "confining_pressure_MPa", &C::confining_pressure, kMPa, kDem,
     "with confinement = \"pressure\": the side stress sigma_2 = sigma_3", "confining_pressure"},
    {"compression", "confinement_ratio", &C::confinement_ratio, kOne, kDem,
     "with confinement = \"ratio\": sigma_2 / sigma_1, the side stress over the current axial "
     "stress",
     "confinement_ratio"},
    {"compression", "servo_relaxation", &C::servo_relaxation, kOne, kDem,
     "servo gain alpha: a side plate moves at alpha A / (k_n N_c dt) times its stress error",
     "servo_relaxation"},
}};

using B = dem::BendingScene;
constexpr std::array<Field<B>, 22> kBendingFields{{
    {"bending", "diameter_mm", &B::diameter, kMm, kDem, "particle diameter D", "diameter"},
    {"bending", "width_mm", &B::width, kMm, kDem, "beam width b1 (Eq. 11)", "width"},
    {"bending", "height_mm", &B::height, kMm, kDem,
     "beam height h1 = b2, vertical, the loading direction (Eq. 11)", "height"},
    {"bending", "length_mm", &B::length, kMm, kDem, "beam length L1", "length"},
    {"bending", "span_mm", &B::span, kMm, kDem,
     "support span S, below length_mm (Eq. 11: sigma_f = 3/2 P_max S / (b1 h1^2)); used rounded to "
     "a "
     "whole number of D (the result's span_mm)",
     "span"},
    {"bending", "support_radius_mm", &B::support_radius, kMm, kDem, "support cylinder radius",
     "support_radius"},
    {"bending", "nose_radius_mm", &B::nose_radius, kMm, kDem, "loading cylinder radius",
     "nose_radius"},
    {"bending", "loading_speed_m_s", &B::loading_speed, kMs, kDem,
     "loading cylinder speed once a bond has started to soften (quasi-static; the most, when "
     "balanced)",
     "loading_speed"},
    {"bending", "approach_speed_m_s", &B::approach_speed, kMs, kDem,
     "loading cylinder speed before any bond softens (the elastic approach; >= loading_speed_m_s)",
     "approach_speed"},
    {"bending", "loading_speed_scaling", choice<&B::speed_scaling>(kSpeedScalingNames), kOne, kAny,
     "material: both speeds are for E = 1 GPa, rho = 920 kg/m^3, sigma_n^b = 0.74 MPa and scale by "
     "(sigma_n^b / 0.74 MPa) sqrt(1 GPa 920 kg/m^3 / (E rho)); none: as given",
     "speed_scaling"},
    {"bending", "loading_protocol", choice<&B::loading_protocol>(kLoadingProtocolNames), kOne, kAny,
     kLoadingProtocolDoc, "loading_protocol"},
    {"bending", "unbalanced_ratio", &B::unbalanced_ratio, kOne, kDem, kUnbalancedRatioDoc,
     "unbalanced_ratio"},
    {"bending", "rate_per_period", &B::rate_per_period, kOne, kDem, kRatePerPeriodDoc,
     "rate_per_period"},
    {"bending", "taper_from_utilization", &B::taper_from_utilization, kOne, kDem, kTaperFromDoc,
     "taper_from_utilization"},
    {"bending", "taper_to_utilization", &B::taper_to_utilization, kOne, kDem, kTaperToDoc,
     "taper_to_utilization"},
    {"bending", "stacking", choice<&B::stacking>(kStackingNames), kOne, kAny,
     "direction in which the lattice layers stack: across the width or up the height", "stacking"},
    {"bending", "section", choice<&B::section>(kSectionNames), kOne, kAny,
     "b1 x h1 in Eq. 11: nominal, sphere envelope, or tributary (n x spacing); as "
     "compression.section",
     "section"},
    {"bending", "lattice", choice<&B::lattice>(kPackingNames), kOne, kAny,
     "particle packing: a lattice, or a dense random packing seeded by imperfections.seed",
     "lattice"},
    {"bending", "supports", choice<&B::supports>(kSupportsNames), kOne, kAny,
     "support cylinders with the tool friction mu_wall, or rollers without tangential force",
     "supports"},
    {"bending", "size_ratio", &B::size_ratio, kOne, kDem,
     "random packing: D_max / D_min, the mean diameter being diameter_mm (1 = monodisperse)",
     "size_ratio"},
    {"bending", "size_distribution", choice<&B::size_distribution>(kSizeDistributionNames), kOne,
     kAny, "random packing: diameters uniform or lognormal between D_min and D_max",
     "size_distribution"},
    {"bending", "spheres_across", &B::spheres_across, kOne, kDem,
     "resolution: 0 = diameter_mm as given; N = D is the shorter side of b1 x h1 over N (replaces "
     "diameter_mm)",
     "spheres_across"},
}};

using R = dem::RunOptions;
constexpr std::array<Field<R>, 15> kRunFields{{
    {"run", "dt_fraction", &R::dt_fraction, kOne, kDem,
     "time step / critical step 2 / omega_max (above 1 only with allow_overcritical)",
     "dt_fraction"},
    {"run", "allow_overcritical", &R::allow_overcritical, kOne, kAny,
     "permit dt_fraction > 1 (stability tests only)", "allow_overcritical"},
    {"run", "damping", choice<&R::damping>(kDampingNames), kOne, kAny,
     "Cundall local non-viscous damping, viscous contact damping, or none", "damping"},
    {"run", "local_damping", &R::local_damping, kOne, kDem,
     "local damping coefficient (damping = \"local\")", "local_damping"},
    {"run", "viscous_damping", &R::viscous_damping, kOne, kDem,
     "viscous contact damping, fraction of critical (damping = \"viscous\")", "viscous_damping"},
    {"run", "stop_fraction", &R::stop_fraction, kOne, kDem,
     "stop once the load falls below this fraction of the peak (after a bond broke)",
     "stop_fraction"},
    {"run", "stop_hold_periods", &R::stop_hold_periods, kOne, kDem,
     "... and stays below it over this many periods 2 pi sqrt(M delta_peak / P_peak) of the "
     "loaded sample (a dip of a vibration after a local break recovers within half a period)",
     "stop_hold_periods"},
    {"run", "max_displacement_mm", &R::max_displacement, kMm, kDem,
     "tool displacement limit (0 = scene default)", "max_displacement"},
    {"run", "gravity", &R::gravity, kOne, kAny, "gravity, 9.81 m/s^2 downwards", "gravity"},
    {"run", "max_steps", &R::max_steps, kOne, kDem, "time-step limit", "max_steps"},
    {"run", "curve_every", &R::curve_every, kOne, kDem, "record the load curve every n steps",
     "curve_every"},
    {"run", "check_every", &R::check_every, kOne, kDem, "divergence checks every n steps",
     "check_every"},
    {"run", "runaway_speed_factor", &R::runaway_speed_factor, kOne, kDem,
     "a particle faster than this x sqrt(E / rho) has diverged", "runaway_speed_factor"},
    {"run", "threads", &R::threads, kOne, kDem,
     "threads inside the run, the same result for every count (0 = one per 2,048 spheres up to "
     "the cores, shared among the runs going at once)",
     "threads"},
    {"output", "snapshot_every", &R::snapshot_every, kOne, kDem,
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

bool is_section(std::string_view name) {
  return std::any_of(kSections.begin(), kSections.end(),
                     [&](const Section& s) { return s.name == name; });
}

// ---------------------------------------------------------------------------------------------
// Messages.

std::pair<std::string_view, std::string_view> split_dotted(std::string_view k) {
  const auto dot = k.find('.');
  if (dot == std::string_view::npos) return {std::string_view{}, k};
  return {k.substr(0, dot), k.substr(dot + 1)};
}

std::vector<std::string> section_names() {
  std::vector<std::string> v;
  for (const auto& s : kSections) v.emplace_back(s.name);
  return v;
}

// ---------------------------------------------------------------------------------------------
// Cross-field rules.

// Runs dem's validate() and restates a ParameterError with the TOML key, the file value and the
// range in the file's unit and key names.
template <class S, size_t N>
void validate(const S& s, const std::array<Field<S>, N>& fields, const toml::table& t,
              const std::string& file) {
  try {
    s.validate();
  } catch (const dem::ParameterError& e) {
    const auto f = std::find_if(fields.begin(), fields.end(),
                                [&](const Field<S>& g) { return g.dem_name == e.field; });
    if (f == fields.end()) throw ConfigError(file, "", e.what());
    throw range_error(find(t, f->section, f->key), file, dotted(*f),
                      number_text(to_file(e.value, f->unit)),
                      range_text(to_file(e.range, f->unit), std::span<const Field<S>>(fields)));
  }
}

// ---------------------------------------------------------------------------------------------
// Overrides.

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
    throw ConfigError(path, "", "syntax error: a non-ASCII character outside a string or comment",
                      at->line, at->column);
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
    if (static_cast<unsigned char>(ch) >= 0x80 ||
        (static_cast<unsigned char>(ch) < 0x20 && ch != '\t'))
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
  if (!is_known_key(key)) throw ConfigError(source, key, unknown_key_detail(key));
  // A bare word that is not TOML (local) is a string; either way the node keeps `source` as
  // its path, so a type or range error names the override instead of the file.
  std::optional<toml::table> v = parse_value(text, source);
  if (!v) v = parse_value(toml_quote(text), source);
  if (!v) throw ConfigError(source, key, "cannot read the value " + toml_quote(text));
  set_known(t, key, std::move(*v->get("v")), source);
}

void set_value(toml::table& t, const std::string& dotted_key, const toml::node& value) {
  if (!is_known_key(dotted_key)) throw ConfigError("", dotted_key, unknown_key_detail(dotted_key));
  set_known(t, dotted_key, value, "");
}

RunConfig parse_config(const toml::table& t, const std::string& file) {
  // Every key that nothing reads is an error, all of them listed at once.
  reject_unknown_keys(t, file, known_keys(), section_names());
  for (const auto& s : kSections)
    if (const toml::node* n = t.get(s.name); n && !n->is_table())
      throw error_at(n, file, std::string(s.name),
                     "expected a table [" + std::string(s.name) + "], got " + toml_type_name(*n) +
                         " (" + value_text(*n) + ")");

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
  compression.resolve_diameter();
  bending.resolve_diameter();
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

void check_config(const RunConfig& c, const std::string& source) {
  // The order of parse_config: ranges key by key, then the cross-field rules.
  check_fields(kMaterialFields, c.material, source);
  if (const auto* s = std::get_if<dem::CompressionScene>(&c.scene))
    check_fields(kCompressionFields, *s, source);
  if (const auto* s = std::get_if<dem::BendingScene>(&c.scene))
    check_fields(kBendingFields, *s, source);
  check_fields(kRunFields, c.run, source);
  const toml::table none;
  validate(c.material, kMaterialFields, none, source);
  std::visit(
      [&](const auto& s) {
        if constexpr (std::is_same_v<std::decay_t<decltype(s)>, dem::CompressionScene>)
          validate(s, kCompressionFields, none, source);
        else
          validate(s, kBendingFields, none, source);
      },
      c.scene);
  validate(c.run, kRunFields, none, source);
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

bool is_random_packing(const RunConfig& c) {
  return std::visit([](const auto& s) { return s.lattice == dem::Lattice::Random; }, c.scene);
}

bool seed_varies_sample(const RunConfig& c) {
  return is_random_packing(c) || c.material.position_jitter > 0 || c.material.weibull_modulus > 0;
}

std::vector<std::string> resolution_overrides(double n) {
  if (n == 0) return {};
  const std::string v = number_text(n);
  return {"compression.spheres_across=" + v, "bending.spheres_across=" + v};
}

std::string run_reference() {
  const RunConfig c = default_config("compression");
  const dem::CompressionScene compression;
  const dem::BendingScene bending;
  std::string out =
      "\n`scene` = " + toml_quote(kSceneNames[0]) + ": " + names_text(kSceneNames) +
      ", the scene that runs; its section is read, the other one checked and ignored.\n";
  for (const auto& s : kSections) {
    out += "\n### [" + std::string(s.name) + "]\n\n" + std::string(s.doc) + "\n\n" +
           reference_header();
    out += reference_rows(kMaterialFields, c.material, s.name);
    out += reference_rows(kCompressionFields, compression, s.name);
    out += reference_rows(kBendingFields, bending, s.name);
    out += reference_rows(kRunFields, c.run, s.name);
  }
  return out;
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

// "unknown key (did you mean run.damping?)", or the keys of its section when nothing is close;
// a key in the wrong section ("material.seed") finds its own section ("imperfections.seed").
std::string unknown_key_detail(const std::string& name) {
  return io::unknown_key_detail(name, known_keys(), section_names());
}

bool is_known_key(const std::string& dotted_key) {
  static const std::vector<std::string> keys = known_keys();
  return std::find(keys.begin(), keys.end(), dotted_key) != keys.end();
}

namespace detail {

namespace {
// Values around and between the bounds of r, in file units.
std::vector<double> probes(const dem::Range& r) {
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
    const dem::Range r = key_range(f);
    // A range lives once: a member that dem bounds takes dem's range (kDem), the others their own.
    const bool dem_bounds = dem::range_of<S>(f.dem_name) != nullptr;
    if (dem_bounds && !f.range.from_dem)
      problems.push_back(key + ": dem bounds " + std::string(f.dem_name) + ": write kDem");
    if (!dem_bounds && f.range.from_dem)
      problems.push_back(key + ": kDem, but dem has no range for " + std::string(f.dem_name));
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
            if (!r.contains(file_default))
              problems.push_back(key + ": default " + shortest(file_default) + " outside " +
                                 r.text());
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
            for (double y : probes(r)) {
              if (r.contains(y)) continue;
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
                                   r.text() + " but accepted by validate()");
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
