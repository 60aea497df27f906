// The constant half of a simulation (MuJoCo's mjModel): particles' radii and masses, bond
// topology, rest geometry and parameters, tools and interaction constants. Nothing here changes
// during a run; State (state.h) is what steps.
#pragma once

#include <algorithm>
#include <variant>
#include <vector>

#include "dem/params.h"
#include "dem/types.h"

namespace dem {

struct Particles {                // structure of arrays, one entry per sphere
  std::vector<Real> radius;       // [m]
  std::vector<Real> inv_mass;     // [1/kg]
  std::vector<Real> inv_inertia;  // 1 / (2/5 m R^2) [1/(kg m^2)]
  std::vector<Real> mass;         // [kg]
  std::vector<Real> kn_wall;      // normal stiffness against a tool [N/m]
  Index size() const { return static_cast<Index>(radius.size()); }
};

// One parallel bond (docs/model.md 2). Stiffnesses and strengths are per bond so that strength
// scatter and unequal radii need no special case in the hot loop.
struct BondParams {
  Index i, j;              // particles; forces below act on j, the opposite on i
  Real length0;            // rest centre distance [m] (stress-free at generation)
  Real kn, ks;             // normal and shear stiffness [N/m]  (Kn = E A / (Ra + Rb))
  Real kb, kt;             // bending and twisting stiffness [N m / rad]  ((Kn/A) I, (Ks/A) J)
  Real area;               // A = pi Rb^2 [m^2]                  (Eq. 2)
  Real edge_bend;          // Rb / I [1/m^3]: bending moment -> edge stress (Eq. 1)
  Real edge_twist;         // Rb / J [1/m^3]: twisting moment -> edge shear stress (Eq. 1)
  Real bend_to_extension;  // A Rb / (I Kn) [1/N]: |M| -> equivalent extension
  Real f_max;              // A sigma_n^b [N]                     (Eq. 7)
  Real u0, u_max;          // elastic limit and zero-force extension [m] (Fig. 2a)
  Real kns;                // softening stiffness [N/m]
  Real shear_strength;     // sigma_s^b [Pa]                      (Eq. 3)
  Real mu_b;               // bond friction coefficient [-]        (Eq. 3)
};

// Tools move rigidly at a prescribed constant velocity.
struct Plane {
  Vec3 point;                 // a point on the plane at t = 0 [m]
  Vec3 normal;                // unit, pointing towards the particles
  Vec3 velocity;              // [m/s]
  bool frictionless = false;  // no tangential force (a roller); otherwise Model::mu_wall
};

struct Cylinder {
  Vec3 point;                 // a point on the axis at t = 0 [m]
  Vec3 axis;                  // unit
  Real radius;                // [m]
  Vec3 velocity;              // [m/s]
  bool frictionless = false;  // no tangential force (a roller); otherwise Model::mu_wall
};

using Tool = std::variant<Plane, Cylinder>;

// The gap between a sphere's surface and a tool's (< 0 in overlap) with the tool at `origin`
// (its point plus its displacement), and the unit normal from the tool to the sphere.
inline Real tool_gap(const Plane& tool, const Vec3& origin, const Vec3& x, Real radius,
                     Vec3& normal) {
  normal = tool.normal;
  return normal.dot(x - origin) - radius;
}
inline Real tool_gap(const Cylinder& tool, const Vec3& origin, const Vec3& x, Real radius,
                     Vec3& normal) {
  Vec3 r = x - origin;
  r -= tool.axis * tool.axis.dot(r);
  const Real dist = r.norm();
  normal = r / dist;
  return dist - tool.radius - radius;
}

struct Model {
  Particles particles;
  std::vector<BondParams> bonds;
  std::vector<Tool> tools;
  std::vector<Index> bond_start, bond_partner;  // CSR: bonded partners of each particle
  Real mu = 0.1;                                // particle-particle friction after breakage
  Real mu_wall = 0.1;                           // particle-tool friction
  Real ks_over_kn = 0.5;                        // for contacts (same Kn, Ks as the bonds)
  Real youngs_modulus = 1e9, density = 920;
  Vec3 gravity = Vec3::Zero();  // [m/s^2]

  BondRadiusRule bond_radius = BondRadiusRule::Min;
  // Kn = E A / (Ra + Rb) with the bond disk of the material's rule: the stiffness of a pair
  // that meets without ever having been bonded.
  Real pair_kn(Real ra, Real rb) const {
    const Real r = bond_radius == BondRadiusRule::Min ? std::min(ra, rb) : 0.5 * (ra + rb);
    return youngs_modulus * kPi * r * r / (ra + rb);
  }

  bool bonded(Index a, Index b) const {
    for (Index k = bond_start[a]; k < bond_start[a + 1]; ++k)
      if (bond_partner[k] == b) return true;
    return false;
  }
};

// Builds particles and bonds for equal or unequal spheres at the given centres. Bonds join
// touching spheres (gap below tol times the radius sum); strength scatter per Material.
Model build_model(const std::vector<Vec3>& x, const std::vector<Real>& radius, const Material& m,
                  Real gap_tolerance);

}  // namespace dem
