// The half of a simulation that steps (MuJoCo's mjData): kinematics of particles, history of
// bonds and contacts, tool reactions. Structure of arrays linked to Model by index.
#pragma once

#include <vector>

#include "dem/types.h"

namespace dem {

struct BondState {
  Vec3 shear = Vec3::Zero();   // undamaged elastic shear force on j [N], in the bond plane
  Vec3 bend = Vec3::Zero();    // undamaged elastic bending moment on j [N m], in the plane
  Vec3 normal = Vec3::Zero();  // unit normal i -> j at the last step (frame tracking)
  Real twist = 0;              // undamaged elastic twisting moment on j about normal [N m]
  Real u_hist = 0;             // largest equivalent extension so far [m] (damage history)
  Real secant = 1;             // 1 - omega (Eq. 6): damaged secant factor
  bool broken = false;
};

// A frictional contact between two spheres that are not (or no longer) bonded.
struct Contact {
  Index i, j;
  Vec3 shear = Vec3::Zero();   // shear spring force on j [N]
  Vec3 normal = Vec3::Zero();  // unit normal i -> j at the last step
  bool from_bond = false;      // the pair was bonded: it stays in the list for good
  Real rest = 0;               // contact distance: generation distance for broken bonds [m]
  Real kn = 0, ks = 0;         // the pair's bond stiffnesses (docs/model.md 2.3) [N/m]
};

struct ToolContact {
  Vec3 shear = Vec3::Zero();   // shear spring force on the particle [N]
  Vec3 normal = Vec3::Zero();  // unit normal from the tool to the particle at the last step
  bool active = false;
};

struct State {
  Real time = 0;  // [s]
  Step step = 0;
  std::vector<Vec3> x, v, w;  // position [m], velocity [m/s], spin [rad/s]
  std::vector<Vec3> f, t;     // force [N], torque [N m]
  std::vector<BondState> bonds;
  std::vector<Contact> contacts;
  std::vector<std::vector<ToolContact>> tool_contacts;  // [tool][particle]
  std::vector<Vec3> tool_force;   // reaction on each tool (force exerted by particles) [N]
  std::vector<Vec3> tool_offset;  // displacement of each tool since t = 0 [m]
  Real tool_speed_factor = 1;     // tools move at this times their nominal velocity [-]
  Index broken_tension = 0, broken_shear = 0;
  Index broken_shear_softened = 0;  // of broken_shear: softened in tension and stretched first
  Index softening_bonds = 0;        // bonds that have entered tensile softening (or broken)
  Real work_input = 0;              // work of the tools on the particles, sum of F(t) . v dt [J]
  Real tool_power = 0;              // power of the tools at the last force evaluation [W]
  Real damping_work = 0;            // energy removed by local damping [J]
  // Largest kinetic energy [J] and particle speed squared (spin at the surface included)
  // [m^2/s^2] since the last divergence check: a blow-up between checks is still seen.
  Real peak_kinetic = 0, peak_speed2 = 0;
};

struct Model;
State initial_state(const Model& m, const std::vector<Vec3>& x);

}  // namespace dem
