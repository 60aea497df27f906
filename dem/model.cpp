#include "dem/model.h"

#include <algorithm>
#include <cmath>

#include "dem/packing.h"
#include "dem/random.h"
#include "dem/state.h"

namespace dem {

Model build_model(const std::vector<Vec3>& x, const std::vector<Real>& radius, const Material& mat,
                  Real gap_tolerance) {
  Model m;
  const Index n = static_cast<Index>(x.size());
  Particles& p = m.particles;
  p.radius = radius;
  p.mass.resize(n);
  p.inv_mass.resize(n);
  p.inv_inertia.resize(n);
  p.kn_wall.resize(n);
  for (Index i = 0; i < n; ++i) {
    const Real r = radius[i];
    p.mass[i] = mat.density * 4.0 / 3.0 * kPi * r * r * r;
    p.inv_mass[i] = 1 / p.mass[i];
    p.inv_inertia[i] = 1 / (0.4 * p.mass[i] * r * r);
    // A sphere against a rigid tool: the pair stiffness of two equal spheres, E pi R / 2.
    p.kn_wall[i] = mat.wall_kn_factor * mat.youngs_modulus * kPi * r / 2;
  }
  m.mu = mat.mu;
  m.mu_wall = mat.mu_wall;
  m.ks_over_kn = mat.ks_over_kn;
  m.youngs_modulus = mat.youngs_modulus;
  m.bond_radius = mat.bond_radius;
  m.density = mat.density;

  Rng rng(mat.seed ^ 0x5bd1e995ull);
  // Weibull scatter with unit mean: s = (-ln U)^(1/m) / Gamma(1 + 1/m).
  auto strength_factor = [&]() {
    if (mat.weibull_modulus <= 0) return 1.0;
    const Real u = rng.uniform_open();
    return std::pow(-std::log(u), 1 / mat.weibull_modulus) /
           std::tgamma(1 + 1 / mat.weibull_modulus);
  };

  for (const BondPair& pair : touching_pairs(x, radius, gap_tolerance)) {
    const Real ra = radius[pair.i], rb = radius[pair.j];
    const Real r_disk = mat.bond_radius == BondRadiusRule::Min ? std::min(ra, rb) : 0.5 * (ra + rb);
    BondParams b{};
    b.i = pair.i;
    b.j = pair.j;
    b.length0 = (x[pair.j] - x[pair.i]).norm();
    b.area = kPi * r_disk * r_disk;                      // Eq. 2
    const Real inertia = kPi * std::pow(r_disk, 4) / 4;  // I
    const Real polar = kPi * std::pow(r_disk, 4) / 2;    // J
    b.kn = mat.youngs_modulus * b.area / (ra + rb);      // pi D E / 4 for equal spheres
    b.ks = mat.ks_over_kn * b.kn;
    b.kb = b.kn / b.area * inertia;  // PFC parallel bond
    b.kt = b.ks / b.area * polar;
    b.edge_bend = r_disk / inertia;
    b.edge_twist = r_disk / polar;
    b.bend_to_extension = b.area * r_disk / (inertia * b.kn);
    const Real s = strength_factor();
    b.f_max = b.area * mat.sigma_n * s;
    b.kns = mat.kns_over_kn * b.kn;
    b.u0 = b.f_max / b.kn;
    b.u_max = b.f_max * (1 / b.kn + 1 / b.kns);
    b.shear_strength = mat.sigma_s * s;
    b.mu_b = mat.mu_b;
    m.bonds.push_back(b);
  }

  // CSR adjacency of bonded partners, for excluding bonded pairs from the contact search.
  m.bond_start.assign(n + 1, 0);
  for (const BondParams& b : m.bonds) {
    ++m.bond_start[b.i + 1];
    ++m.bond_start[b.j + 1];
  }
  for (Index i = 0; i < n; ++i) m.bond_start[i + 1] += m.bond_start[i];
  m.bond_partner.resize(m.bond_start[n]);
  std::vector<Index> fill(m.bond_start.begin(), m.bond_start.end() - 1);
  for (const BondParams& b : m.bonds) {
    m.bond_partner[fill[b.i]++] = b.j;
    m.bond_partner[fill[b.j]++] = b.i;
  }
  return m;
}

State initial_state(const Model& m, const std::vector<Vec3>& x) {
  State s;
  const size_t n = x.size();
  s.x = x;
  s.v.assign(n, Vec3::Zero());
  s.w.assign(n, Vec3::Zero());
  s.f.assign(n, Vec3::Zero());
  s.t.assign(n, Vec3::Zero());
  s.bonds.resize(m.bonds.size());
  for (size_t b = 0; b < m.bonds.size(); ++b)
    s.bonds[b].normal = (x[m.bonds[b].j] - x[m.bonds[b].i]).normalized();
  s.tool_contacts.assign(m.tools.size(), std::vector<ToolContact>(n));
  s.tool_force.assign(m.tools.size(), Vec3::Zero());
  s.tool_offset.assign(m.tools.size(), Vec3::Zero());
  return s;
}

}  // namespace dem
