// A scene turns a test description into particles, tools and a measurement rule: which tool's
// reaction is the load P, and how P and the tool displacement become stress and strain.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "dem/model.h"
#include "dem/packing.h"
#include "dem/params.h"
#include "dem/random_packing.h"
#include "dem/result.h"

namespace dem {

struct SceneSetup {
  std::string name;
  Real diameter = 0;         // [m]
  Counts counts{};           // lattice counts (row, rows, layers)
  std::vector<Vec3> x;       // sphere centres [m]
  std::vector<Real> radius;  // [m]
  std::vector<Tool> tools;
  Index loading_tool = 0;  // the moving tool; its reaction along load_direction is P
  Vec3 load_direction = Vec3::UnitZ();
  Vec3 beam_axis = Vec3::Zero();      // bending: along the beam (unit); zero for compression
  Real stress_per_force = 0;          // sigma = P x this (Eq. 10 or 11) [1/m^2]
  Real strain_per_displacement = 0;   // compression: 1 / H1 [1/m]; bending: 0
  Real modulus_per_stiffness = 0;     // modulus = this x dP/d(displacement) [1/m]
  Real default_max_displacement = 0;  // [m]
  Real loading_speed = 0;             // [m/s]
  Real approach_speed = 0;            // before the first bond softens [m/s]
  LoadingProtocol loading_protocol = LoadingProtocol::TwoSpeed;  // docs/model.md 5.7
  Real unbalanced_ratio = 0;  // "balanced": the bound on sum |F_i| / P [-]
  Real rate_per_period = 0;   // "paced": the approach's load growth per period [-]
  Real taper_from_utilization = 1, taper_to_utilization = 1;  // the approach's taper [-]
  // Geometry kept for reports. The section is the one stress_per_force divides by: for
  // compression the two sides of the loaded face (a1, a2), for bending b1 and h1.
  SectionRule section = SectionRule::Tributary;
  Real section_width = 0, section_height = 0, span = 0, gauge_length = 0;  // [m]
  Real span_requested =
      0;  // bending: the span asked for; `span` is the nearest whole number of D [m]
  // Bonds join spheres whose gap is below this fraction of their radius sum.
  Real bond_gap = 1e-6;
  Real box_volume = 0;      // the nominal sample box, for the porosity [m^3]
  Vec3 box = Vec3::Zero();  // a random packing's box [0, box], its walls (zero: a lattice) [m]
  PackingProtocol packing;  // a random packing's bisection (dem/random_packing.h)
  // Confined compression (docs/model.md 5.8): the four side plates (tools; -x, +x, -y, +y), the
  // face each loads (the tributary section's side times the tributary height) [m^2], and the
  // scene's confinement rule. Empty without confinement.
  std::vector<Index> side_walls;
  std::vector<Real> side_wall_area;
  Confinement confinement = Confinement::None;
  Real confining_pressure = 0, confinement_ratio = 0, servo_relaxation = 0;
};

// A dense random packing of the box [0, box] (dem/random_packing.h) with diameters of mean D
// between D_min and size_ratio D_min, into s.x, s.radius and s.bond_gap.
// top_tilt: the top face tilted about the y axis (RandomPackingSpec::top_tilt) [rad]; hook: told
// of the packing's trials (dem/packing_progress.h).
void place_random_packing(SceneSetup& s, const Vec3& box, Real mean_diameter, Real size_ratio,
                          SizeDistribution distribution, std::uint64_t seed, Real top_tilt = 0,
                          const PackingHook& hook = {});

const char* to_string(SectionRule rule);

// The two sides of a section under each rule; pick() returns the one the rule names.
struct SectionSides {
  Real width = 0, height = 0;  // [m]
};
struct SectionChoices {
  SectionSides nominal;    // the test's nominal box
  SectionSides envelope;   // the spheres' bounding box: centre-to-centre extent + D
  SectionSides tributary;  // what the lattice represents: n rows (layers) x their spacing
  SectionSides pick(SectionRule rule) const;
};

// Seeded position jitter of a perfect lattice (docs/model.md 5.4): each coordinate moves by up to
// `fraction` x D, uniformly. Applied before the tools are placed, so that they touch the
// perturbed sample without overlapping it (a preloaded sample breaks bonds at t = 0).
struct Imperfection {
  Real fraction = 0;
  std::uint64_t seed = 0;
};
void jitter_positions(std::vector<Vec3>& x, Real diameter, const Imperfection& imp);

// `packing`: told of a random packing's trials (dem/packing_progress.h); unused by a lattice.
SceneSetup setup_compression(const CompressionScene& c, const Imperfection& imp = {},
                             const PackingHook& packing = {});
SceneSetup setup_bending(const BendingScene& b, const Imperfection& imp = {},
                         const PackingHook& packing = {});

// Fills the Result's break-location fields (result.h) from its breaks and load curve; a break
// at or before peak_step counts as before the peak.
void locate_breaks(const SceneSetup& s, Step peak_step, Result& r);

}  // namespace dem
