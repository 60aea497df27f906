#include "dem/simulation.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "dem/bond_law.h"
#include "dem/cell_grid.h"
#include "dem/contact_law.h"

namespace dem {

namespace {

// Kinematics of a sphere pair this step. r_i = a_i n and r_j = -a_j n are the lever arms from
// the centres to the contact point, which sits in the middle of the overlap (or gap).
struct PairGeometry {
  PairStep k;
  Real a_i, a_j;
  Vec3 v_rel;  // relative velocity of j at the contact point [m/s]
};

[[gnu::always_inline]] inline PairGeometry pair_geometry(const State& s, Index i, Index j, Real ri, Real rj,
                                  const Vec3& normal_before, Real dt) {
  PairGeometry g;
  const Vec3 d = s.x[j] - s.x[i];
  g.k.distance = d.norm();
  g.k.normal = d / g.k.distance;
  const Vec3& n = g.k.normal;
  g.a_i = 0.5 * (g.k.distance + ri - rj);
  g.a_j = 0.5 * (g.k.distance + rj - ri);
  // The half-step velocities move the pair from the last step's geometry to this one's, so
  // the lever arms are taken along the mid-step normal: a rigid rotation then gives no slip to
  // second order in dt.
  const Vec3 n_mid = 0.5 * (n + normal_before);
  g.v_rel = (s.v[j] - s.v[i]) - (g.a_i * s.w[i] + g.a_j * s.w[j]).cross(n_mid);
  g.k.slip = (g.v_rel - n * n.dot(g.v_rel)) * dt;
  g.k.rotation = (s.w[j] - s.w[i]) * dt;
  g.k.tilt = normal_before.cross(n);
  g.k.spin = 0.5 * n_mid.dot(s.w[i] + s.w[j]) * dt;
  return g;
}

// Applies a pair load: force F and moment M on j, the opposite on i, and the torques of F.
[[gnu::always_inline]] inline void apply(State& s, Index i, Index j, const PairGeometry& g, const PairLoad& load) {
  const Vec3 arm_torque = -g.k.normal.cross(load.force);  // r x F for both (see PairGeometry)
  s.f[j] += load.force;
  s.f[i] -= load.force;
  s.t[j] += g.a_j * arm_torque + load.moment;
  s.t[i] += g.a_i * arm_torque - load.moment;
}

// Viscous damping of a pair: c = 2 zeta sqrt(m_eff k) on the normal and tangential velocity.
inline Vec3 viscous_force(const PairGeometry& g, Real kn, Real ks, Real m_eff, Real zeta) {
  const Vec3& n = g.k.normal;
  const Real vn = n.dot(g.v_rel);
  const Vec3 vt = g.v_rel - vn * n;
  return -2 * zeta * (std::sqrt(m_eff * kn) * vn * n + std::sqrt(m_eff * ks) * vt);
}

}  // namespace

Simulation::Simulation(Model model, const std::vector<Vec3>& x, const StepSettings& settings)
    : model_(std::move(model)), state_(initial_state(model_, x)), settings_(settings) {
  loose_.assign(x.size(), 0);
  Real rmax = 0;
  for (Real r : model_.particles.radius) rmax = std::max(rmax, r);
  skin_ = 0.2 * rmax;
}

Vec3 Simulation::tool_displacement(Index tool) const {
  return state_.tool_offset[tool];
}

void Simulation::break_bond(Index b, BreakMode mode) {
  const BondParams& p = model_.bonds[b];
  BondState& s = state_.bonds[b];
  s.broken = true;
  s.secant = 0;
  (mode == BreakMode::Tension ? state_.broken_tension : state_.broken_shear)++;
  breaks_.push_back({state_.step, state_.time, mode, b, 0.5 * (state_.x[p.i] + state_.x[p.j])});
  // The pair stays neighbours for good: it becomes a permanent frictional contact that touches
  // at the generation distance (no cohesion, no memory of the bond's shear).
  Contact c;
  c.i = p.i;
  c.j = p.j;
  c.from_bond = true;
  c.rest = p.length0;
  c.normal = s.normal;
  c.kn = p.kn;
  c.ks = p.ks;
  state_.contacts.push_back(c);
  for (Index q : {p.i, p.j})
    if (!loose_[q]) {
      loose_[q] = 1;
      ++loose_count_;
      search_dirty_ = true;
    }
}

template <bool Viscous>
void Simulation::compute_forces() {
  State& s = state_;
  const Particles& pp = model_.particles;
  const Real dt = settings_.dt;
  const Real zeta = settings_.viscous_damping;
  const Index n = pp.size();
  for (Index i = 0; i < n; ++i) {
    s.f[i] = pp.mass[i] * model_.gravity;
    s.t[i].setZero();
  }

  // Bonds (Eqs. 1-8).
  const Index nb = static_cast<Index>(model_.bonds.size());
  for (Index b = 0; b < nb; ++b) {
    BondState& bs = s.bonds[b];
    if (bs.broken) continue;
    const BondParams& p = model_.bonds[b];
    const bool was_softening = bs.u_hist > p.u0;
    const PairGeometry g =
        pair_geometry(s, p.i, p.j, pp.radius[p.i], pp.radius[p.j], bs.normal, dt);
    bs.normal = g.k.normal;
    PairLoad load;
    const BondEvent e = parallel_bond(p, bs, g.k, load);
    if (!was_softening && (bs.u_hist > p.u0 || e != BondEvent::None)) ++s.softening_bonds;
    if (e != BondEvent::None) {
      break_bond(b, e == BondEvent::BrokeTension ? BreakMode::Tension : BreakMode::Shear);
      continue;
    }
    if constexpr (Viscous)
      load.force += viscous_force(g, p.kn, p.ks, 1 / (pp.inv_mass[p.i] + pp.inv_mass[p.j]), zeta);
    apply(s, p.i, p.j, g, load);
  }

  // Frictional contacts (broken bonds and pairs found by the search).
  for (Contact& c : s.contacts) {
    const Real ri = pp.radius[c.i], rj = pp.radius[c.j];
    const PairGeometry g = pair_geometry(s, c.i, c.j, ri, rj, c.normal, dt);
    c.normal = g.k.normal;
    const Real overlap = (c.from_bond ? c.rest : ri + rj) - g.k.distance;
    PairLoad load;
    frictional_contact(c.kn, c.ks, model_.mu, overlap, g.k, c.shear, load);
    if constexpr (Viscous)
      if (overlap > 0)
        load.force += viscous_force(g, c.kn, c.ks, 1 / (pp.inv_mass[c.i] + pp.inv_mass[c.j]), zeta);
    apply(s, c.i, c.j, g, load);
  }
  compute_tool_forces();
}

void Simulation::compute_tool_forces() {
  State& s = state_;
  const Particles& pp = model_.particles;
  const Real dt = settings_.dt;
  const Index n = pp.size();
  for (size_t t = 0; t < model_.tools.size(); ++t) {
    std::vector<ToolContact>& tc = s.tool_contacts[t];
    Vec3 reaction = Vec3::Zero();
    Vec3 velocity = Vec3::Zero();
    // One dispatch per tool; the particle loop inside is monomorphic.
    std::visit(
        [&](const auto& tool) {
          using T = std::decay_t<decltype(tool)>;
          velocity = tool.velocity * s.tool_speed_factor;
          const Vec3 origin = tool.point + s.tool_offset[t];
          for (Index i = 0; i < n; ++i) {
            Vec3 normal;  // from the tool to the particle
            Real gap;     // surface distance, < 0 in overlap
            if constexpr (std::is_same_v<T, Plane>) {
              normal = tool.normal;
              gap = normal.dot(s.x[i] - origin) - pp.radius[i];
            } else {
              Vec3 r = s.x[i] - origin;
              r -= tool.axis * tool.axis.dot(r);
              const Real dist = r.norm();
              normal = r / dist;
              gap = dist - tool.radius - pp.radius[i];
            }
            ToolContact& c = tc[i];
            if (gap >= 0) {
              if (c.active) c = ToolContact{};
              continue;
            }
            c.active = true;
            // Slip of the particle's contact point relative to the tool surface.
            const Vec3 v_rel = s.v[i] - pp.radius[i] * s.w[i].cross(normal) - velocity;
            PairStep k;
            k.normal = normal;
            k.slip = (v_rel - normal * normal.dot(v_rel)) * dt;
            k.tilt.setZero();
            k.spin = 0;
            PairLoad load;
            const Real kn = pp.kn_wall[i];
            frictional_contact(kn, model_.ks_over_kn * kn, model_.mu_wall, -gap, k, c.shear, load);
            s.f[i] += load.force;
            s.t[i] += -pp.radius[i] * normal.cross(load.force);
            reaction -= load.force;
          }
        },
        model_.tools[t]);
    s.tool_force[t] = reaction;
    // Work of the tool on the particles: the force it exerts times its displacement.
    s.work_input += -reaction.dot(velocity) * dt;
    s.tool_offset[t] += velocity * dt;
  }
}

void Simulation::integrate() {
  State& s = state_;
  const Particles& pp = model_.particles;
  const Real dt = settings_.dt;
  const Index n = pp.size();
  const bool local = settings_.damping == Damping::Local;
  const Real alpha = settings_.local_damping;
  Real kinetic = 0, speed2 = 0, damped = 0;
  for (Index i = 0; i < n; ++i) {
    Vec3 f = s.f[i], t = s.t[i];
    Vec3 fd = Vec3::Zero(), td = Vec3::Zero();
    if (local) {
      // Cundall local non-viscous damping: each component of the out-of-balance force is
      // reduced by alpha |F| against the motion. The motion is the velocity at time t,
      // v(t - dt/2) + dt/2 a (as YADE does): the half-step-old sign lags the fast modes by up
      // to a quarter period near the critical step and then feeds them instead of damping.
      const Vec3 v_now = s.v[i] + 0.5 * dt * pp.inv_mass[i] * f;
      const Vec3 w_now = s.w[i] + 0.5 * dt * pp.inv_inertia[i] * t;
      for (int a = 0; a < 3; ++a) {
        fd[a] = alpha * std::abs(f[a]) * ((v_now[a] > 0) - (v_now[a] < 0));
        td[a] = alpha * std::abs(t[a]) * ((w_now[a] > 0) - (w_now[a] < 0));
      }
      f -= fd;
      t -= td;
    }
    const Vec3 v_old = s.v[i], w_old = s.w[i];
    s.v[i] += dt * pp.inv_mass[i] * f;
    s.x[i] += dt * s.v[i];
    s.w[i] += dt * pp.inv_inertia[i] * t;  // spheres: isotropic inertia, no gyroscopic term
    // The work damping removed in this step, with the velocity the leapfrog actually moves at,
    // (v(t - dt/2) + v(t + dt/2)) / 2: it then balances the kinetic energy change exactly.
    // (v(t) from the undamped force overestimated it by alpha^2 |F|^2 dt^2 / 2m, enough in
    // fast modes to make a stable run look as if it created energy.)
    damped += 0.5 * dt * (fd.dot(v_old + s.v[i]) + td.dot(w_old + s.w[i]));
    const Real v2 = s.v[i].squaredNorm(), w2 = s.w[i].squaredNorm();
    kinetic += pp.mass[i] * v2 + w2 / pp.inv_inertia[i];
    speed2 = std::max(speed2, v2 + w2 * pp.radius[i] * pp.radius[i]);
  }
  s.damping_work += damped;
  // NaN must stick: std::max would drop it.
  if (!(0.5 * kinetic <= s.peak_kinetic)) s.peak_kinetic = 0.5 * kinetic;
  if (!(speed2 <= s.peak_speed2)) s.peak_speed2 = speed2;
  s.time += dt;
  ++s.step;
}

void Simulation::update_contact_list() {
  State& s = state_;
  const Index n = model_.particles.size();
  if (!search_dirty_) {
    Real max2 = 0;
    for (Index i = 0; i < n; ++i) max2 = std::max(max2, (s.x[i] - x_at_search_[i]).squaredNorm());
    if (max2 < 0.25 * skin_ * skin_) return;  // nobody moved half a skin: the list still holds
  }
  search_dirty_ = false;
  x_at_search_ = s.x;
  const Particles& pp = model_.particles;
  Real rmax = 0;
  for (Real r : pp.radius) rmax = std::max(rmax, r);
  CellGrid grid(s.x, 2 * rmax + skin_);

  // Keep broken-bond contacts; rebuild the rest, carrying over the shear of pairs that persist.
  std::vector<Contact> old_search;
  std::vector<Contact> next;
  for (Contact& c : s.contacts) (c.from_bond ? next : old_search).push_back(c);
  auto key = [](Index a, Index b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  std::sort(old_search.begin(), old_search.end(),
            [&](const Contact& a, const Contact& b) { return key(a.i, a.j) < key(b.i, b.j); });
  for (Index i = 0; i < n; ++i) {
    if (!loose_[i]) continue;
    grid.for_each_near(s.x[i], [&](Index j) {
      if (j == i || (loose_[j] && j < i) || model_.bonded(i, j)) return;  // each pair once
      const Real reach = pp.radius[i] + pp.radius[j] + skin_;
      if ((s.x[j] - s.x[i]).squaredNorm() > reach * reach) return;
      const Index a = std::min(i, j), b = std::max(i, j);
      Contact c;
      c.i = a;
      c.j = b;
      c.normal = (s.x[b] - s.x[a]).normalized();
      c.kn = model_.pair_kn(pp.radius[a], pp.radius[b]);
      c.ks = model_.ks_over_kn * c.kn;
      auto it = std::lower_bound(
          old_search.begin(), old_search.end(), key(a, b),
          [&](const Contact& o, std::uint64_t k) { return key(o.i, o.j) < k; });
      if (it != old_search.end() && it->i == a && it->j == b) c = *it;
      next.push_back(c);
    });
  }
  // Deterministic order: from-bond contacts in break order, then searched pairs sorted.
  auto first_search = std::stable_partition(next.begin(), next.end(),
                                            [](const Contact& c) { return c.from_bond; });
  std::sort(first_search, next.end(),
            [&](const Contact& a, const Contact& b) { return key(a.i, a.j) < key(b.i, b.j); });
  s.contacts = std::move(next);
}

void Simulation::step() {
  if (loose_count_ > 0) update_contact_list();
  if (settings_.damping == Damping::Viscous)
    compute_forces<true>();
  else
    compute_forces<false>();
  integrate();
}

Real Simulation::kinetic_energy() const {
  const Particles& pp = model_.particles;
  Real e = 0;
  for (Index i = 0; i < pp.size(); ++i)
    e += 0.5 * (pp.mass[i] * state_.v[i].squaredNorm() +
                state_.w[i].squaredNorm() / pp.inv_inertia[i]);
  return e;
}

Real Simulation::strain_energy() const {
  Real e = 0;
  const State& s = state_;
  for (size_t b = 0; b < model_.bonds.size(); ++b) {
    const BondState& bs = s.bonds[b];
    if (bs.broken) continue;
    const BondParams& p = model_.bonds[b];
    const Real ext = (s.x[p.j] - s.x[p.i]).norm() - p.length0;
    const Real g = bs.secant;
    e += 0.5 * (ext > 0 ? g : 1) * p.kn * ext * ext;
    e += 0.5 * g * (bs.shear.squaredNorm() / p.ks + bs.bend.squaredNorm() / p.kb +
                    bs.twist * bs.twist / p.kt);
  }
  const Particles& pp = model_.particles;
  for (const Contact& c : s.contacts) {
    const Real overlap = (c.from_bond ? c.rest : pp.radius[c.i] + pp.radius[c.j]) - (s.x[c.j] - s.x[c.i]).norm();
    if (overlap > 0) e += 0.5 * c.kn * overlap * overlap + 0.5 * c.shear.squaredNorm() / c.ks;
  }
  return e;
}

}  // namespace dem
