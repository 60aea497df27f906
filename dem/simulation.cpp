#include "dem/simulation.h"

#include <algorithm>
#include <cmath>
#include <variant>

#include "dem/bond_law.h"
#include "dem/cell_grid.h"
#include "dem/contact_law.h"
#include "dem/pair_kinematics.h"

namespace dem {

namespace {
constexpr int kMostThreads = 256;
constexpr Index kThreadedContacts = 512;  // contacts split over the threads from this many

// The largest value(i) over the particles, split over the tasks. A NaN is skipped (as std::max
// skips it), or with nan_wins the result is NaN if any value is: the same whatever the split.
template <class F>
Real largest(StepThreads& threads, int tasks, Index n, bool nan_wins, F value) {
  Real part[kMostThreads];
  const auto take = [nan_wins](Real& m, Real v) {
    if (nan_wins ? !(v <= m) && m == m : m < v) m = v;
  };
  threads.run(tasks, [&](int t) {
    std::int64_t begin, end;
    task_range(n, t, tasks, 1, begin, end);
    Real m = 0;
    for (std::int64_t i = begin; i < end; ++i) take(m, value(static_cast<Index>(i)));
    part[t] = m;
  });
  Real m = 0;
  for (int t = 0; t < tasks; ++t) take(m, part[t]);
  return m;
}
}  // namespace

Simulation::Simulation(Model model, const std::vector<Vec3>& x, const StepSettings& settings)
    : model_(std::move(model)),
      state_(initial_state(model_, x)),
      settings_(settings),
      threads_(settings.threads, model_.particles.size()) {
  loose_.assign(x.size(), 0);
  Real rmax = 0;
  for (Real r : model_.particles.radius) rmax = std::max(rmax, r);
  skin_ = 0.2 * rmax;
  tool_margin_ = 0.5 * rmax;
  mark_unbonded_neighbours(rmax);
  lane_width_ = settings_.lane_width == 0 ? default_lane_width() : settings_.lane_width;
  kernel_ = bond_kernel(lane_width_, settings_.damping == Damping::Viscous);
  integrate_kernel_ = integrate_kernel(lane_width_, settings_.damping == Damping::Local);
  collect_intact_bonds();
}

void Simulation::set_threads(int threads) {
  settings_.threads = threads;
  threads_ = StepThreads(threads, model_.particles.size());
}

// A particle with a non-bonded neighbour within contact reach (radius sum plus the skin) is
// searched from the start: in a random packing such pairs are close and can meet while every
// bond still holds. (Unsearched, they would pass into each other with no force, and the overlap
// found once one of them lost a bond would release energy that no tool put in.) A lattice has
// none: its nearest non-bonded neighbours are sqrt(2) D apart.
void Simulation::mark_unbonded_neighbours(Real rmax) {
  const Particles& pp = model_.particles;
  const Index n = pp.size();
  const CellGrid grid(state_.x, 2 * rmax + skin_);
  for (Index i = 0; i < n; ++i)
    grid.for_each_near(state_.x[i], [&](Index j) {
      if (j <= i || model_.bonded(i, j)) return;
      const Real reach = pp.radius[i] + pp.radius[j] + skin_;
      if ((state_.x[j] - state_.x[i]).squaredNorm() > reach * reach) return;
      for (Index q : {i, j})
        if (!loose_[q]) loose_[q] = 1, ++loose_count_;
    });
  search_dirty_ = loose_count_ > 0;
}

void Simulation::collect_intact_bonds() {
  static_assert(sizeof(Vec3) == 3 * sizeof(Real), "the kernel reads Vec3 arrays as 3 Reals each");
  sync_bond_history();  // the columns are rebuilt from State::bonds
  IntactBonds& a = intact_;
  const Particles& pp = model_.particles;
  a.id.clear();
  for (Index b = 0; b < static_cast<Index>(model_.bonds.size()); ++b)
    if (!state_.bonds[b].broken) a.id.push_back(b);
  a.count = static_cast<Index>(a.id.size());
  a.dead = 0;
  a.alive.assign(a.count, 1);
  while (a.id.size() % kMaxLanes) a.id.push_back(a.id.back());
  a.stride = static_cast<Index>(a.id.size());
  a.i.resize(a.stride);
  a.j.resize(a.stride);
  a.columns.resize(static_cast<std::size_t>(kBondColumns) * a.stride);
  a.events.resize(a.stride);
  for (Index k = 0; k < a.stride; ++k) {
    const Index b = a.id[k];
    const BondParams& p = model_.bonds[b];
    const BondState& s = state_.bonds[b];
    a.i[k] = p.i;
    a.j[k] = p.j;
    // Viscous dashpot constants sqrt(m_eff K), m_eff = m_i m_j / (m_i + m_j).
    const Real m_eff = 1 / (pp.inv_mass[p.i] + pp.inv_mass[p.j]);
    const Real column[kBondColumns] = {pp.radius[p.i],
                                       pp.radius[p.j],
                                       p.length0,
                                       p.kn,
                                       p.ks,
                                       p.kb,
                                       p.kt,
                                       p.area,
                                       p.edge_twist,
                                       p.bend_to_extension,
                                       p.f_max,
                                       p.u0,
                                       p.u_max,
                                       p.kns,
                                       p.shear_strength,
                                       p.mu_b,
                                       std::sqrt(m_eff * p.kn),
                                       std::sqrt(m_eff * p.ks),
                                       s.normal.x(),
                                       s.normal.y(),
                                       s.normal.z(),
                                       s.shear.x(),
                                       s.shear.y(),
                                       s.shear.z(),
                                       s.bend.x(),
                                       s.bend.y(),
                                       s.bend.z(),
                                       s.twist,
                                       s.u_hist,
                                       s.secant,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0,
                                       0};
    for (int c = 0; c < kBondColumns; ++c)
      a.columns[static_cast<std::size_t>(c) * a.stride + k] = column[c];
  }
  bond_incidence_.build(pp.size(), a.count, a.i.data(), a.j.data());
}

void Simulation::Incidence::build(Index particles, Index pairs, const Index* i, const Index* j) {
  offset.assign(static_cast<std::size_t>(particles) + 1, 0);
  for (Index k = 0; k < pairs; ++k) ++offset[i[k] + 1], ++offset[j[k] + 1];
  for (Index p = 0; p < particles; ++p) offset[p + 1] += offset[p];
  entry.resize(static_cast<std::size_t>(2) * pairs);
  std::vector<Index> next(offset.begin(), offset.end() - 1);
  for (Index k = 0; k < pairs; ++k) {
    entry[next[i[k]]++] = 2 * k;
    entry[next[j[k]]++] = 2 * k + 1;
  }
}

Vec3 Simulation::tool_displacement(Index tool) const {
  return state_.tool_offset[tool];
}

void Simulation::copy_bond_history(Index k) const {
  const IntactBonds& a = intact_;
  const auto at = [&](int c) { return a.columns[static_cast<std::size_t>(c) * a.stride + k]; };
  BondState& bs = state_.bonds[a.id[k]];
  bs.normal = Vec3(at(kColNx), at(kColNy), at(kColNz));
  bs.shear = Vec3(at(kColShearX), at(kColShearY), at(kColShearZ));
  bs.bend = Vec3(at(kColBendX), at(kColBendY), at(kColBendZ));
  bs.twist = at(kColTwist);
  bs.u_hist = at(kColUHist);
  bs.secant = at(kColSecant);
}

// Copying the history every step was 5-16 % of a forward run (docs/performance.md section 2);
// most steps nobody reads it. A broken bond's slot is skipped: break_bond has the last word.
void Simulation::sync_bond_history() const {
  if (!bond_history_stale_) return;
  for (Index k = 0; k < intact_.count; ++k)
    if (intact_.alive[k]) copy_bond_history(k);
  bond_history_stale_ = false;
}

// Read from the kernel's columns (no copy of the history); a maximum, whatever the order.
Real Simulation::bond_utilization() const {
  const IntactBonds& a = intact_;
  const Real* u_hist = a.columns.data() + static_cast<std::size_t>(kColUHist) * a.stride;
  const Real* u0 = a.columns.data() + static_cast<std::size_t>(kColU0) * a.stride;
  Real u = 0;
  for (Index k = 0; k < a.count; ++k)
    if (a.alive[k]) u = std::max(u, u_hist[k] / u0[k]);
  return u;
}

void Simulation::break_bond(Index b, BreakMode mode) {
  const BondParams& p = model_.bonds[b];
  BondState& s = state_.bonds[b];
  // A shear break of a bond softened (u_hist > u0, Fig. 2a) and stretched: tension had taken its
  // shear strength down with its secant (Eq. 8). Counted apart (docs/model.md 2.2).
  if (mode == BreakMode::Shear && s.u_hist > p.u0 &&
      (state_.x[p.j] - state_.x[p.i]).norm() > p.length0)
    ++state_.broken_shear_softened;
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
  contacts_changed_ = true;
  for (Index q : {p.i, p.j})
    if (!loose_[q]) {
      loose_[q] = 1;
      ++loose_count_;
      search_dirty_ = true;
    }
}

// Bonds (Eqs. 1-8): the kinematics and the law on lanes for all intact bonds (bond_kernel,
// dem/bond_kernel.h), split by bond blocks over the threads; then, in bond order, the events
// (softening, breaks). The history stays in the columns (copied to State::bonds when read). The
// loads are gathered per particle afterwards (gather_loads).
void Simulation::bond_forces() {
  State& s = state_;
  IntactBonds& a = intact_;
  if (a.count == 0) return;
  const BondKernelArgs args{
      s.x.data()->data(), s.v.data()->data(),       s.w.data()->data(), a.i.data(),
      a.j.data(),         a.columns.data(),         a.stride,           a.events.data(),
      settings_.dt,       settings_.viscous_damping};
  task_events_.resize(tasks_);
  threads_.run(tasks_, [&](int t) {
    std::int64_t begin, end;
    task_range(a.stride, t, tasks_, kMaxLanes, begin, end);
    kernel_(args, static_cast<Index>(begin), static_cast<Index>(end));
    std::vector<Index>& events = task_events_[t];
    events.clear();
    for (Index k = static_cast<Index>(begin); k < std::min<Index>(end, a.count); ++k)
      if (a.alive[k] && a.events[k]) events.push_back(k);
  });
  bond_history_stale_ = true;
  for (const std::vector<Index>& events : task_events_)
    for (const Index k : events) {
      const std::int64_t e = a.events[k];
      if (e & kEventStartsSoftening) ++s.softening_bonds;
      if (e & (kEventTension | kEventShear)) {
        copy_bond_history(k);  // the contact it leaves takes its normal
        break_bond(a.id[k], e & kEventTension ? BreakMode::Tension : BreakMode::Shear);
        a.alive[k] = 0;  // its load is not applied
        ++a.dead;
      }
    }
}

// Frictional contacts [begin, end) (broken bonds and pairs found by the search), kLanes (2,
// SSE2) at a time (an odd last contact takes lane 0 alone): the history updated in place and
// the loads written to contact_load_.
void Simulation::contact_forces(Index begin, Index end) {
  State& s = state_;
  const Particles& pp = model_.particles;
  const Real dt = settings_.dt;
  const Real zeta = settings_.viscous_damping;
  const bool viscous = settings_.damping == Damping::Viscous;
  for (Index k = begin; k < end; k += kLanes) {
    Contact& c0 = s.contacts[k];
    Contact& c1 = s.contacts[std::min(k + 1, end - 1)];
    const Real ri0 = pp.radius[c0.i], rj0 = pp.radius[c0.j], ri1 = pp.radius[c1.i],
               rj1 = pp.radius[c1.j];
    const PairKinematics<Lanes> g = pair_kinematics(
        v3(s.x[c0.i], s.x[c1.i]), v3(s.x[c0.j], s.x[c1.j]), v3(s.v[c0.i], s.v[c1.i]),
        v3(s.v[c0.j], s.v[c1.j]), v3(s.w[c0.i], s.w[c1.i]), v3(s.w[c0.j], s.w[c1.j]),
        Lanes{ri0, ri1}, Lanes{rj0, rj1}, v3(c0.normal, c1.normal), dt);
    const Lanes overlap =
        Lanes{c0.from_bond ? c0.rest : ri0 + rj0, c1.from_bond ? c1.rest : ri1 + rj1} -
        g.k.distance;
    const Lanes kn{c0.kn, c1.kn}, ks{c0.ks, c1.ks};
    V3<Lanes> shear = v3(c0.shear, c1.shear);
    V3<Lanes> force = frictional_contact(kn, ks, model_.mu, overlap, g.k, shear);
    if (viscous) {  // viscous damping as for the bonds, where the pair touches
      const Lanes m_eff = 1 / (Lanes{pp.inv_mass[c0.i], pp.inv_mass[c1.i]} +
                               Lanes{pp.inv_mass[c0.j], pp.inv_mass[c1.j]});
      const V3<Lanes>& n = g.k.normal;
      const Lanes vn = dot(n, g.v_rel);
      const V3<Lanes> vt = g.v_rel - vn * n;
      const V3<Lanes> f =
          force + -2 * zeta * (lane_sqrt(m_eff * kn) * vn * n + lane_sqrt(m_eff * ks) * vt);
      const LaneMask touching = overlap > splat<Lanes>(0);
      force = {touching ? f.x : force.x, touching ? f.y : force.y, touching ? f.z : force.z};
    }
    // A contact has no moment: the torques are those of the force at the contact point.
    const V3<Lanes> arm_torque = -cross(g.k.normal, force);
    const V3<Lanes> t_j = g.a_j * arm_torque, t_i = g.a_i * arm_torque;
    for (int l = 0; l < kLanes && k + l < end; ++l) {
      Contact& c = l == 0 ? c0 : c1;
      c.normal = lane(g.k.normal, l);
      c.shear = lane(shear, l);
      contact_load_[k + l] = {lane(force, l), lane(t_i, l), lane(t_j, l)};
    }
  }
}

void Simulation::update_contact_incidence() {
  const std::vector<Contact>& cs = state_.contacts;
  const Index nc = static_cast<Index>(cs.size());
  if (!contacts_changed_ && static_cast<Index>(contact_load_.size()) == nc) return;
  contacts_changed_ = false;
  contact_load_.resize(nc);
  std::vector<Index> i(nc), j(nc);
  for (Index k = 0; k < nc; ++k) i[k] = cs[k].i, j[k] = cs[k].j;
  contact_incidence_.build(model_.particles.size(), nc, i.data(), j.data());
}

// The loads on particles [begin, end): gravity, then each bond's in bond order, then each
// contact's in contact order (the order of a plain loop over the pairs).
void Simulation::gather_loads(Index begin, Index end) {
  State& s = state_;
  const Particles& pp = model_.particles;
  const IntactBonds& a = intact_;
  const auto col = [&](int c) { return a.columns.data() + static_cast<std::size_t>(c) * a.stride; };
  const Real *fx = col(kColFx), *fy = col(kColFy), *fz = col(kColFz);
  const Real *tix = col(kColTix), *tiy = col(kColTiy), *tiz = col(kColTiz);
  const Real *tjx = col(kColTjx), *tjy = col(kColTjy), *tjz = col(kColTjz);
  const Index* bond_offset = bond_incidence_.offset.data();
  const Index* bond_entry = bond_incidence_.entry.data();
  const Index* contact_offset = contact_incidence_.offset.data();
  const Index* contact_entry = contact_incidence_.entry.data();
  for (Index p = begin; p < end; ++p) {
    Vec3 f = pp.mass[p] * model_.gravity;
    Vec3 t = Vec3::Zero();
    for (Index e = bond_offset[p]; e < bond_offset[p + 1]; ++e) {
      const Index k = bond_entry[e] >> 1;
      if (!a.alive[k]) continue;
      const Vec3 force(fx[k], fy[k], fz[k]);
      if (bond_entry[e] & 1) {
        f += force;
        t += Vec3(tjx[k], tjy[k], tjz[k]);
      } else {
        f -= force;
        t += Vec3(tix[k], tiy[k], tiz[k]);
      }
    }
    for (Index e = contact_offset[p]; e < contact_offset[p + 1]; ++e) {
      const PairLoad& c = contact_load_[contact_entry[e] >> 1];
      if (contact_entry[e] & 1) {
        f += c.f;
        t += c.t_j;
      } else {
        f -= c.f;
        t += c.t_i;
      }
    }
    s.f[p] = f;
    s.t[p] = t;
  }
}

void Simulation::compute_forces() {
  bond_forces();
  update_contact_incidence();
  const Index nc = static_cast<Index>(state_.contacts.size());
  const Index n = model_.particles.size();
  // Few contacts are not worth waking the threads for.
  const int contact_tasks = nc >= kThreadedContacts ? tasks_ : 1;
  threads_.run(contact_tasks, [&](int t) {
    std::int64_t begin, end;
    task_range(nc, t, contact_tasks, kLanes, begin, end);
    contact_forces(static_cast<Index>(begin), static_cast<Index>(end));
  });
  threads_.run(tasks_, [&](int t) {
    std::int64_t begin, end;
    task_range(n, t, tasks_, 1, begin, end);
    gather_loads(static_cast<Index>(begin), static_cast<Index>(end));
  });
  IntactBonds& a = intact_;
  if (a.dead > 0 && a.dead >= a.count / 16) collect_intact_bonds();
  compute_tool_forces();
}

void Simulation::update_tool_candidates() {
  State& s = state_;
  const Particles& pp = model_.particles;
  if (model_.tools.empty()) return;
  bool valid = x_at_tool_candidates_.size() == s.x.size();
  if (valid) {
    const Real moved2 =
        largest(threads_, tasks_, pp.size(), true,  // a NaN fails the test
                [&](Index i) { return (s.x[i] - x_at_tool_candidates_[i]).squaredNorm(); });
    for (size_t t = 0; valid && t < model_.tools.size(); ++t)  // (a NaN fails it too)
      valid = std::sqrt(moved2) + (s.tool_offset[t] - tool_offset_at_candidates_[t]).norm() <
              0.5 * tool_margin_;
  }
  if (valid) return;
  tool_candidates_.resize(model_.tools.size());
  x_at_tool_candidates_ = s.x;
  tool_offset_at_candidates_ = s.tool_offset;
  for (size_t t = 0; t < model_.tools.size(); ++t) {
    std::vector<Index>& list = tool_candidates_[t];
    list.clear();
    std::visit(
        [&](const auto& tool) {
          const Vec3 origin = tool.point + s.tool_offset[t];
          Vec3 normal;
          for (Index i = 0; i < pp.size(); ++i)
            // Not (gap >= margin): a non-finite gap keeps the particle on the list.
            if (!(tool_gap(tool, origin, s.x[i], pp.radius[i], normal) >= tool_margin_) ||
                s.tool_contacts[t][i].active)
              list.push_back(i);
        },
        model_.tools[t]);
  }
}

void Simulation::compute_tool_forces() {
  State& s = state_;
  const Particles& pp = model_.particles;
  const Real dt = settings_.dt;
  update_tool_candidates();
  s.tool_power = 0;
  for (size_t t = 0; t < model_.tools.size(); ++t) {
    std::vector<ToolContact>& tc = s.tool_contacts[t];
    Vec3 reaction = Vec3::Zero();
    Vec3 velocity = Vec3::Zero();
    // One dispatch per tool; the particle loop inside is monomorphic.
    std::visit(
        [&](const auto& tool) {
          velocity = tool.velocity * s.tool_speed_factor;
          const Vec3 origin = tool.point + s.tool_offset[t];
          // The candidates in ascending order: the reaction sums in particle order.
          for (const Index i : tool_candidates_[t]) {
            Vec3 normal;  // from the tool to the particle
            const Real gap = tool_gap(tool, origin, s.x[i], pp.radius[i], normal);
            ToolContact& c = tc[i];
            if (gap >= 0) {
              if (c.active) c = ToolContact{};
              continue;
            }
            if (!c.active) c.normal = normal;  // a new contact has not turned
            c.active = true;
            // As for a pair of particles (pair_kinematics): the slip of the contact point with
            // the lever arm along the mid-step normal, and the shear spring carried with the
            // contact frame as the normal tilts, so that it keeps its magnitude when a sphere
            // rolls over a cylinder. The frame is the tool's, which does not spin: no spin
            // about the normal (the mean spin of a pair is for two bodies that both turn).
            const Vec3 n_mid = 0.5 * (normal + c.normal);
            const Vec3 v_rel = s.v[i] - pp.radius[i] * s.w[i].cross(n_mid) - velocity;
            const Vec3 slip = (v_rel - normal * normal.dot(v_rel)) * dt;
            const PairStepT<Real> k{v3(normal), 0, v3(slip), {0, 0, 0}, v3(c.normal.cross(normal)),
                                    0};
            V3<Real> shear = v3(c.shear);
            const Real kn = pp.kn_wall[i], ks = model_.ks_over_kn * kn;
            const Vec3 force = vec3(
                frictional_contact(kn, ks, tool.frictionless ? 0 : model_.mu_wall, -gap, k, shear));
            c.shear = vec3(shear);
            c.normal = normal;
            s.f[i] += force;
            s.t[i] += -pp.radius[i] * normal.cross(force);
            reaction -= force;
          }
        },
        model_.tools[t]);
    s.tool_force[t] = reaction;
    // Work of the tool on the particles: the force it exerts times its displacement.
    s.tool_power += -reaction.dot(velocity);
    s.work_input += -reaction.dot(velocity) * dt;
    s.tool_offset[t] += velocity * dt;
  }
}

// The leapfrog step of one block of particles on lanes (integrate_kernel,
// dem/integrate_kernel.h), its energy sums in particle order.
void Simulation::integrate_block(Index block) {
  State& s = state_;
  const Particles& pp = model_.particles;
  const IntegrateKernelArgs args{s.x.data()->data(),    s.v.data()->data(),     s.w.data()->data(),
                                 s.f.data()->data(),    s.t.data()->data(),     pp.inv_mass.data(),
                                 pp.inv_inertia.data(), pp.mass.data(),         pp.radius.data(),
                                 settings_.dt,          settings_.local_damping};
  block_sums_[block] = integrate_kernel_(args, block * kParticleBlock,
                                         std::min(pp.size(), (block + 1) * kParticleBlock));
}

void Simulation::integrate() {
  State& s = state_;
  const Index blocks = (model_.particles.size() + kParticleBlock - 1) / kParticleBlock;
  block_sums_.resize(blocks);
  const int tasks = std::min<int>(tasks_, blocks);
  threads_.run(tasks, [&](int t) {
    std::int64_t begin, end;
    task_range(blocks, t, tasks, 1, begin, end);
    for (std::int64_t b = begin; b < end; ++b) integrate_block(static_cast<Index>(b));
  });
  Real kinetic = 0, speed2 = 0, damped = 0;
  for (const IntegrateSums& b : block_sums_) {
    kinetic += b.kinetic;
    speed2 = std::max(speed2, b.speed2);
    damped += b.damped;
  }
  s.damping_work += damped;
  // NaN must stick: std::max would drop it.
  if (!(0.5 * kinetic <= s.peak_kinetic)) s.peak_kinetic = 0.5 * kinetic;
  if (!(speed2 <= s.peak_speed2)) s.peak_speed2 = speed2;
  s.time += settings_.dt;
  ++s.step;
}

void Simulation::update_contact_list() {
  State& s = state_;
  const Index n = model_.particles.size();
  if (!search_dirty_) {
    const Real max2 = largest(threads_, tasks_, n, false,
                              [&](Index i) { return (s.x[i] - x_at_search_[i]).squaredNorm(); });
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
  // The loose particles split over the threads, each task's pairs in a list of its own; the
  // sort below puts them in one order whatever the split.
  task_found_.resize(tasks_);
  threads_.run(tasks_, [&](int t) {
    std::int64_t begin, end;
    task_range(n, t, tasks_, 1, begin, end);
    std::vector<Contact>& found = task_found_[t];
    found.clear();
    for (Index i = static_cast<Index>(begin); i < end; ++i) {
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
        auto it =
            std::lower_bound(old_search.begin(), old_search.end(), key(a, b),
                             [&](const Contact& o, std::uint64_t k) { return key(o.i, o.j) < k; });
        if (it != old_search.end() && it->i == a && it->j == b) c = *it;
        found.push_back(c);
      });
    }
  });
  for (const std::vector<Contact>& found : task_found_)
    next.insert(next.end(), found.begin(), found.end());
  // Deterministic order: from-bond contacts in break order, then searched pairs sorted.
  auto first_search =
      std::stable_partition(next.begin(), next.end(), [](const Contact& c) { return c.from_bond; });
  std::sort(first_search, next.end(),
            [&](const Contact& a, const Contact& b) { return key(a.i, a.j) < key(b.i, b.j); });
  s.contacts = std::move(next);
  contacts_changed_ = true;
}

void Simulation::step() {
  tasks_ = std::min(threads_.for_step(), kMostThreads);
  if (loose_count_ > 0) update_contact_list();
  compute_forces();
  integrate();
}

Real Simulation::work_to_tool_position() const {
  return state_.work_input + 0.5 * state_.tool_power * settings_.dt;
}

Real Simulation::tool_move_energy() const {
  Real e = 0;
  // Only candidates can touch a tool (none before the first step made the lists).
  for (size_t t = 0; t < tool_candidates_.size(); ++t) {
    const Vec3 v = std::visit([](const auto& tool) { return tool.velocity; }, model_.tools[t]);
    const Real move = v.norm() * state_.tool_speed_factor * settings_.dt;
    for (const Index i : tool_candidates_[t])
      if (state_.tool_contacts[t][i].active) e += 0.5 * model_.particles.kn_wall[i] * move * move;
  }
  return e;
}

Real Simulation::kinetic_energy() const {
  const Particles& pp = model_.particles;
  Real e = 0;
  for (Index i = 0; i < pp.size(); ++i)
    e += 0.5 *
         (pp.mass[i] * state_.v[i].squaredNorm() + state_.w[i].squaredNorm() / pp.inv_inertia[i]);
  return e;
}

Real Simulation::strain_energy() const {
  Real e = 0;
  const State& s = state();
  for (size_t b = 0; b < model_.bonds.size(); ++b) {
    const BondState& bs = s.bonds[b];
    if (bs.broken) continue;
    const BondParams& p = model_.bonds[b];
    const Real ext = (s.x[p.j] - s.x[p.i]).norm() - p.length0;
    // Each damaged spring holds its factor times the undamaged energy of its history.
    const Real g = bs.secant, lambda = shear_reduction(p, bs.u_hist, bs.secant);
    e += 0.5 * (ext > 0 ? g : 1) * p.kn * ext * ext + 0.5 * g * bs.bend.squaredNorm() / p.kb;
    e += 0.5 * lambda * (bs.shear.squaredNorm() / p.ks + bs.twist * bs.twist / p.kt);
  }
  const Particles& pp = model_.particles;
  for (const Contact& c : s.contacts) {
    const Real overlap =
        (c.from_bond ? c.rest : pp.radius[c.i] + pp.radius[c.j]) - (s.x[c.j] - s.x[c.i]).norm();
    if (overlap > 0) e += 0.5 * c.kn * overlap * overlap + 0.5 * c.shear.squaredNorm() / c.ks;
  }
  // The tools' springs, with the tool stiffness: in an elastic compression they hold a quarter
  // or more of the work, which the energy balance of the divergence watch must see.
  for (size_t t = 0; t < model_.tools.size(); ++t)
    std::visit(
        [&](const auto& tool) {
          const Vec3 origin = tool.point + s.tool_offset[t];
          for (Index i = 0; i < pp.size(); ++i) {
            const ToolContact& c = s.tool_contacts[t][i];
            if (!c.active) continue;
            Vec3 normal;
            const Real overlap = -tool_gap(tool, origin, s.x[i], pp.radius[i], normal);
            const Real kn = pp.kn_wall[i], ks = model_.ks_over_kn * kn;
            if (overlap > 0) e += 0.5 * kn * overlap * overlap + 0.5 * c.shear.squaredNorm() / ks;
          }
        },
        model_.tools[t]);
  return e;
}

}  // namespace dem
