// Material, scene and run parameters: plain structs, SI units, defaults from the paper's Table 1
// (Ji et al. 2016) and docs/model.md. validate() throws ParameterError naming the field,
// its value and the allowed range; nothing here is read from files (that is io/).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>
#include <variant>

#include "dem/range.h"
#include "dem/types.h"

namespace dem {

// Bad input: the field (SI name), the offending value and the allowed range as data (SI; its
// texts are literals). what() is "<field> = <value> is out of range (allowed: <range text>)".
struct ParameterError : std::invalid_argument {
  ParameterError(std::string field, double value, Range range);
  std::string field;
  double value;
  Range range;
};

enum class BondRadiusRule { Min, Mean };  // min(Ra, Rb) or (Ra + Rb) / 2, docs/model.md 2
enum class Damping { Local, Viscous, None };
// Regular lattices, or a dense random packing of spheres with a size distribution
// (dem/random_packing.h).
enum class Lattice { HCP, FCC, Random };
enum class SizeDistribution { Monodisperse, Uniform, Lognormal };
// The section a strength divides by (docs/model.md 5.6): the nominal box, the spheres'
// bounding box, or the tributary section the lattice represents (n rows x their spacing). The
// same rule in both tests, so that sigma_c / sigma_f compares like with like.
enum class SectionRule { Nominal, Envelope, Tributary };
// Tool speeds: as given ("none"), or given at the reference material of Table 1 and scaled to
// keep the loading-rate number v sqrt(E rho) / sigma_n^b of that case ("material").
enum class SpeedScaling { Material, None };
// The lateral stress of a compression prism (docs/model.md 5.8): none (the uniaxial test), a
// constant confining pressure sigma_2 = sigma_3 = p applied before the axial loading, or a
// constant ratio sigma_2 / sigma_1 = sigma_3 / sigma_1 = R to the current axial stress (the
// proportional loading of Richter-Menge's triaxial cell). Four frictionless side plates hold it,
// each driven by its own servo.
enum class Confinement { None, Pressure, Ratio };
// How the loading tool's speed is set along a run (docs/model.md 5.7, dem/loading_protocol.h):
// the approach speed until a bond softens, then the loading speed ("two_speed"); or after the
// same approach the loading speed held down, as needed, to keep the unbalanced force ratio
// sum |F_i| / P at or below a bound ("balanced"); or an approach paced by the loaded sample's
// own period, then the balanced loading ("paced").
enum class LoadingProtocol { TwoSpeed, Balanced, Paced };

struct Material {
  Real youngs_modulus = 1.0e9;  // E [Pa]; Kn = E A / (Ra + Rb)  (Table 1: Kn = pi D E / 4)
  Real density = 920.0;         // rho [kg/m^3]
  Real sigma_n = 0.74e6;        // bond tensile strength sigma_n^b [Pa]
  Real sigma_s = 0.37e6;        // bond shear strength sigma_s^b [Pa] (Table 1: 0.5 sigma_n^b)
  Real mu_b = 0.0;              // bond friction, Eq. 3 [-]
  Real mu = 0.1;                // friction between separated particles [-]
  Real mu_wall = 0.1;           // friction between particles and tools [-]
  Real ks_over_kn = 0.5;        // Ks / Kn = 1 / beta (Eq. 9, beta = 2)
  Real kns_over_kn = 0.5;       // softening stiffness Kns / Kn (Fig. 2a)
  Real wall_kn_factor = 1.0;    // tool normal stiffness / particle-pair Kn [-]
  BondRadiusRule bond_radius = BondRadiusRule::Min;
  // Seeded imperfections (docs/model.md 5.4); the paper's perfect lattice is the default.
  Real position_jitter = 0.0;  // uniform jitter of each centre, fraction of D [-]
  Real weibull_modulus = 0.0;  // bond strength scatter, Weibull modulus m (0 = none) [-]
  std::uint64_t seed = 1;

  void validate() const;
};

struct CompressionScene {
  Real diameter = 0.020;  // D [m]
  Real a1 = 0.100;        // nominal section, row direction [m]
  Real a2 = 0.075;        // nominal section, across rows [m]
  Real height = 0.2286;   // H1, loading axis = stacking direction [m]
  // Quasi-static speed: halving it changes the mean sigma_c by < 1 % (docs/reproduction.md).
  Real loading_speed = 0.0125;  // top plate speed once a bond softens [m/s]
  Real approach_speed = 0.05;   // top plate speed before any bond softens [m/s]
  SpeedScaling speed_scaling = SpeedScaling::Material;
  LoadingProtocol loading_protocol = LoadingProtocol::TwoSpeed;
  Real unbalanced_ratio = 0.01;  // "balanced": the bound on sum |F_i| / P [-]
  Real rate_per_period = 1;      // "paced": the approach's load growth per period [-]
  // The approach's taper (docs/model.md 5.7): its speed falls from the approach's to the
  // loading speed as the bond utilization grows from the first to the second; 1 and 1: none.
  Real taper_from_utilization = 1;  // [-]
  Real taper_to_utilization = 1;    // [-]
  // Eq. 10's a1 x a2: the two sides of the loaded face under this rule.
  SectionRule section = SectionRule::Tributary;
  Lattice lattice = Lattice::HCP;
  // Random packings: diameters between D_min and D_max = size_ratio D_min with mean D.
  Real size_ratio = 1.5;
  SizeDistribution size_distribution = SizeDistribution::Uniform;
  // Resolution: 0 keeps `diameter`; N > 0 makes D the shorter side of a1 x a2 over N
  // (resolve_diameter(), called by the config reader before validate()).
  Real spheres_across = 0;
  // Top platen tilted about the a2 (y) axis, moving along -z (P: its z reaction). A random packing
  // is packed against the tilted plane, a lattice meets it at its top (docs/model.md 5.5).
  Real platen_tilt_deg = 0;
  Confinement confinement = Confinement::None;
  Real confining_pressure = 0.5e6;  // Confinement::Pressure: sigma_2 = sigma_3 [Pa]
  Real confinement_ratio = 0.25;    // Confinement::Ratio: sigma_2 / sigma_1 [-]
  // The servo's relaxation factor alpha: the fraction of a wall's stress error one step corrects
  // when the wall contacts alone yield (PFC's servo; docs/model.md 5.8) [-].
  Real servo_relaxation = 0.5;

  void resolve_diameter();
  void validate() const;
};

enum class BendingStacking { Width, Height };  // which way the HCP layers stack
// Support cylinders with the tool friction mu_wall, or rollers that take no tangential force.
enum class BendingSupports { Fixed, Roller };

struct BendingScene {
  Real diameter = 0.016;         // D [m]
  Real width = 0.052;            // b1 [m]
  Real height = 0.060;           // h1 = b2, vertical [m]
  Real length = 0.500;           // L1 [m]
  Real span = 0.400;             // support span S [m]
  Real support_radius = 0.010;   // support cylinder radius [m]
  Real nose_radius = 0.010;      // loading cylinder radius [m]
  Real loading_speed = 0.00625;  // loading cylinder speed once a bond softens [m/s]
  Real approach_speed = 0.05;    // loading cylinder speed before any bond softens [m/s]
  SpeedScaling speed_scaling = SpeedScaling::Material;
  LoadingProtocol loading_protocol = LoadingProtocol::TwoSpeed;
  Real unbalanced_ratio = 0.01;  // "balanced": the bound on sum |F_i| / P [-]
  Real rate_per_period = 1;      // "paced": the approach's load growth per period [-]
  // The approach's taper (docs/model.md 5.7): its speed falls from the approach's to the
  // loading speed as the bond utilization grows from the first to the second; 1 and 1: none.
  Real taper_from_utilization = 1;  // [-]
  Real taper_to_utilization = 1;    // [-]
  BendingStacking stacking = BendingStacking::Width;
  // Eq. 11's b1 x h1 under this rule; the tributary section is the least biased under
  // refinement (docs/reproduction.md, section 3).
  SectionRule section = SectionRule::Tributary;
  Lattice lattice = Lattice::HCP;
  BendingSupports supports = BendingSupports::Fixed;
  // Random packings: diameters between D_min and D_max = size_ratio D_min with mean D.
  Real size_ratio = 1.5;
  SizeDistribution size_distribution = SizeDistribution::Uniform;
  // Resolution: 0 keeps `diameter`; N > 0 makes D the shorter side of b1 x h1 over N.
  Real spheres_across = 0;

  void resolve_diameter();
  void validate() const;
};

using Scene = std::variant<CompressionScene, BendingScene>;

// The allowed range of one field of Material, CompressionScene, BendingScene or RunOptions, by
// its member name as ParameterError names it; nullptr for a field validate() does not bound.
// validate() checks these and then its cross-field rules; io reads its key ranges from here.
template <class S>
const Range* range_of(std::string_view field);

struct RunOptions {
  Real dt_fraction = 0.8;           // time step / critical step [-]
  bool allow_overcritical = false;  // run a step above the critical one (for stability tests)
  Damping damping = Damping::Local;
  Real local_damping = 0.7;      // Cundall local non-viscous damping coefficient [-]
  Real viscous_damping = 0.05;   // viscous contact damping, fraction of critical [-]
  Real stop_fraction = 0.5;      // stop once the load falls below this fraction of the peak
  Real stop_hold_periods = 0.5;  // ... and stays below it this long, in sample periods [-]
  Real max_displacement = 0.0;   // tool displacement limit [m]; 0 = scene default
  bool gravity = false;          // 9.81 m/s^2 downwards
  Step max_steps = 20'000'000;
  Index curve_every = 10;           // record the load curve every n steps
  Index snapshot_every = 0;         // particle snapshots every n steps; 0 = none
  Index check_every = 64;           // divergence checks every n steps
  Real runaway_speed_factor = 1.0;  // a particle faster than this x sqrt(E / rho) has diverged
  // Threads inside the run (the result is the same bits for every count); 0: automatic, one per
  // 2,048 spheres up to the cores, shared among the runs going at once (dem/step_threads.h).
  Index threads = 0;

  void validate() const;
};

}  // namespace dem
