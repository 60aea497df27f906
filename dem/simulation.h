// One running simulation: a Model, its State, and the stepping machinery (forces, contact
// search, integration). The hot loops run over plain contiguous arrays; tools are a closed set
// dispatched once per tool per step, never per particle.
#pragma once

#include <vector>

#include "dem/bond_kernel.h"
#include "dem/integrate_kernel.h"
#include "dem/model.h"
#include "dem/params.h"
#include "dem/result.h"
#include "dem/state.h"
#include "dem/step_threads.h"

namespace dem {

struct StepSettings {
  Real dt = 0;  // [s]
  Damping damping = Damping::Local;
  Real local_damping = 0.7;     // Cundall coefficient [-]
  Real viscous_damping = 0.05;  // fraction of critical, bonds and contacts [-]
  int lane_width = 0;  // bond and integration lanes 2, 4 or 8 (dem/bond_kernel.h); 0: default
  int threads = 1;     // threads inside each step; 0: automatic (dem/step_threads.h)
};

class Simulation {
 public:
  Simulation(Model model, const std::vector<Vec3>& x, const StepSettings& settings);

  void step();  // x(t), v(t - dt/2) -> x(t + dt), v(t + dt/2)
  void set_dt(Real dt) { settings_.dt = dt; }
  void set_threads(int threads);  // as StepSettings::threads

  const Model& model() const { return model_; }
  // The whole state. The bonds' history (State::bonds) lives in the kernel's columns while the
  // run steps and is copied out on the first call after a step (a reference kept across step()
  // sees the history of the last call): a call after a step costs a pass over the bonds.
  const State& state() const {
    sync_bond_history();
    return state_;
  }
  State& state() {
    sync_bond_history();
    return state_;
  }
  // Every field but the intact bonds' history, which may lag (their `broken` flags are current):
  // for the reads of every step, which must not pay the copy.
  const State& state_without_bond_history() const { return state_; }
  void set_tool_speed_factor(Real f) { state_.tool_speed_factor = f; }
  // A tool's nominal velocity from now on (the servo of dem/servo.h drives its plates so) [m/s].
  void set_tool_velocity(Index tool, const Vec3& v) {
    std::visit([&](auto& t) { t.velocity = v; }, model_.tools[tool]);
  }
  // Restarts State::peak_kinetic and peak_speed2, the largest motion since the last check.
  void reset_peak_motion() { state_.peak_kinetic = state_.peak_speed2 = 0; }
  const StepSettings& settings() const { return settings_; }
  const std::vector<BreakEvent>& breaks() const { return breaks_; }
  Index loose_particles() const { return loose_count_; }
  int lane_width() const { return lane_width_; }    // of the bond and integration kernels
  int threads_last_step() const { return tasks_; }  // threads of the last step

  // Tool position offset at the current time [m].
  Vec3 tool_displacement(Index tool) const;

  // The tools' work up to their present position [J]. State::work_input sums F(t) v dt, the
  // work to the mid-step position before the last move; the strain energy is that of the
  // present position, so the last half step is added at the last force (trapezoidal in the
  // tool's path).
  Real work_to_tool_position() const;
  // What that estimate can lag by: the energy 1/2 k (v dt)^2 of one tool move into the tool
  // contacts active now, whose force is booked only at the next step (all of the work after
  // the first move into a seated sample) [J].
  Real tool_move_energy() const;
  // The particles that can touch tool t this step, ascending (every active contact is among
  // them); empty before the first step.
  const std::vector<Index>& tool_candidates(size_t t) const {
    static const std::vector<Index> none;
    return t < tool_candidates_.size() ? tool_candidates_[t] : none;
  }
  // The bond utilization: the largest, over the intact bonds, of the history extension over
  // the elastic limit, u_hist / u0 = the largest edge stress so far over sigma_n^b (Eq. 1); it
  // reaches 1 when the first bond starts to soften. 0 without intact bonds [-].
  Real bond_utilization() const;
  Real kinetic_energy() const;  // translational + rotational [J]
  Real strain_energy() const;   // bonds (damaged springs), contacts' and tools' springs [J]

 private:
  void compute_forces();
  void bond_forces();  // the bond kernel_ (viscous or not), the history and the events
  void collect_intact_bonds();
  void contact_forces(Index begin, Index end);  // contacts [begin, end): history and loads
  void gather_loads(Index begin, Index end);    // particles [begin, end): f and t
  void update_contact_incidence();
  void mark_unbonded_neighbours(Real rmax);  // rmax: the largest radius
  void compute_tool_forces();
  void update_tool_candidates();
  void integrate();
  void integrate_block(Index block);
  void break_bond(Index b, BreakMode mode);
  void copy_bond_history(Index slot) const;  // slot k of intact_ to State::bonds
  void sync_bond_history() const;            // every live slot, when the copy is stale
  void update_contact_list();

  Model model_;
  // mutable: the bonds' history is copied into it from intact_ when it is read (state()).
  mutable State state_;
  mutable bool bond_history_stale_ = false;  // intact_'s history ran ahead of State::bonds
  StepSettings settings_;
  std::vector<BreakEvent> breaks_;
  // Contact search: only particles with a broken bond or a non-bonded neighbour within reach
  // at the start ("loose") can reach a non-bonded neighbour, so an intact lattice searches
  // nothing.
  std::vector<char> loose_;
  Index loose_count_ = 0;
  bool search_dirty_ = false;
  std::vector<Vec3> x_at_search_;
  Real skin_ = 0;

  // The intact bonds in bond order, with the constants the bond law reads and their history,
  // as the structure of arrays of dem/bond_kernel.h. Padded to a multiple of kMaxLanes by
  // repeating the last bond (its extra lanes are computed and dropped); rebuilt after a step in
  // which many bonds broke (no allocation, the capacity stays): a bond that breaks stays in its
  // slot, marked dead (computed and dropped), until a sixteenth of the slots are dead. The
  // history columns are the working copy; State::bonds is written from them when it is read
  // (sync_bond_history), when its bond breaks, and before a rebuild.
  struct IntactBonds {
    Index count = 0;   // slots before the padding
    Index stride = 0;  // after it
    Index dead = 0;    // slots of bonds broken since the last rebuild
    std::vector<Index> id, i, j;
    std::vector<char> alive;           // count
    std::vector<Real> columns;         // kBondColumns x stride
    std::vector<std::int64_t> events;  // stride
  } intact_;
  // Tool contact candidates: per tool, the particles (ascending) whose gap was below
  // tool_margin_ when the lists were made (or that touched it). A particle off the list cannot
  // touch the tool until it and the tool have moved by the margin between them; the lists are
  // remade before the largest particle displacement since then plus the tool's own reaches
  // half the margin (measured from the positions, so a state changed from outside is safe).
  std::vector<std::vector<Index>> tool_candidates_;
  std::vector<Vec3> x_at_tool_candidates_, tool_offset_at_candidates_;
  Real tool_margin_ = 0;

  // The loads of a step are gathered per particle, not scattered per pair, so that particle
  // blocks can sum on separate threads: each particle's force and torque add its bonds' loads
  // in bond order, then its contacts' in contact order, as a plain loop over the pairs would.
  // Per particle p, entries [offset[p], offset[p + 1]) of `entry`, each 2 k + (p is the pair's
  // j): k a slot of intact_ or an index of State::contacts.
  struct Incidence {
    std::vector<Index> offset, entry;
    void build(Index particles, Index pairs, const Index* i, const Index* j);
  };
  Incidence bond_incidence_, contact_incidence_;
  bool contacts_changed_ = true;  // State::contacts made or reordered since contact_incidence_
  struct PairLoad {
    Vec3 f, t_i, t_j;  // the force on j (the opposite on i) and the torques on i and j
  };
  std::vector<PairLoad> contact_load_;
  // Integration sums its energies over fixed blocks of particles, then the blocks in order, so
  // that the sums do not depend on the thread count.
  static constexpr Index kParticleBlock = 1024;
  std::vector<IntegrateSums> block_sums_;
  std::vector<std::vector<Index>> task_events_;   // per task: bond slots with an event this step
  std::vector<std::vector<Contact>> task_found_;  // per task: pairs found by the contact search
  StepThreads threads_;
  int tasks_ = 1;  // threads of this step
  int lane_width_ = 2;
  BondKernel kernel_ = nullptr;                 // lane_width_, with or without viscous damping
  IntegrateKernel integrate_kernel_ = nullptr;  // lane_width_, with or without local damping
};

}  // namespace dem
