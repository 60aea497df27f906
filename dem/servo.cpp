// PFC's servo (Itasca, PFC manual, "servo-controlled walls"; docs/model.md 5.8): a plate whose
// stress misses its target by d_sigma moves at v = G d_sigma. Over one step it then changes its
// N_c contact forces by k_n v dt each, its stress by k_n N_c v dt / A: with
// G = alpha A / (k_n N_c dt) one step corrects the fraction alpha of the error when the contacts
// alone yield, and less when the sample behind them yields too, so 0 < alpha < 1 never
// overshoots. N_c k_n is summed over the plate's contacts of the step, as PFC does: a gain fixed
// by the contacts at the start overshoots once more spheres touch (a random packing's face, of
// which few touch exactly at the start, drove its plates unstable so). During a preload, and
// whenever a plate touches nothing, its speed is capped at the platens' approach speed, so that a
// large error does not drive it into the sample by impact; otherwise it is not, so that a plate
// can follow the sample's bursts.
#include "dem/servo.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace dem {

namespace {
// A confining pressure has settled when every plate's window mean is within this fraction of
// it ...
constexpr Real kSettledError = 0.005;
// ... for as long as an elastic wave takes to cross the section this many times.
constexpr Real kSettleCrossings = 4;

// N_c k_n of a plate: the summed tool stiffness of the spheres touching it now, 0 if none [N/m].
// Only the plate's candidates can touch it, and they are in particle order, as the sum was.
Real contact_stiffness(const std::vector<Index>& candidates,
                       const std::vector<ToolContact>& contacts, const Particles& p) {
  Real sum = 0;
  for (const Index i : candidates)
    if (contacts[i].active) sum += p.kn_wall[i];
  return sum;
}

// In steps: 2 pi sqrt(m / k_n) of the lightest sphere on its plate spring.
Step contact_period_steps(const Particles& p, Real dt) {
  Real period = std::numeric_limits<Real>::max();
  for (size_t i = 0; i < p.mass.size(); ++i)
    period = std::min(period, 2 * std::numbers::pi * std::sqrt(p.mass[i] / p.kn_wall[i]));
  return std::max<Step>(1, static_cast<Step>(std::ceil(period / dt)));
}
}  // namespace

ConfiningServo::ConfiningServo(const SceneSetup& setup, const Model& model, Real dt, Real max_speed)
    : rule_(setup.confinement),
      pressure_(setup.confining_pressure),
      ratio_(setup.confinement_ratio),
      stress_per_force_(setup.stress_per_force),
      max_speed_(max_speed),
      platen_(setup.loading_tool) {
  if (setup.side_walls.empty()) return;
  for (size_t k = 0; k < setup.side_walls.size(); ++k) {
    const Index t = setup.side_walls[k];
    const Plane& plane = std::get<Plane>(model.tools[t]);
    walls_.push_back({t, plane.normal, setup.side_wall_area[k]});
  }
  relaxation_ = setup.servo_relaxation;
  dt_ = dt;
  particles_ = &model.particles;
  window_sum_.assign(walls_.size(), 0);
  window_ = contact_period_steps(model.particles, dt);
  if (rule_ == Confinement::Pressure && pressure_ > 0) {
    loading_ = false;
    platen_velocity_ =
        std::visit([](const auto& tool) { return tool.velocity; }, model.tools[platen_]);
    const Real wave = std::sqrt(model.youngs_modulus / model.density);
    const Real across = std::max(setup.section_width, setup.section_height);
    settle_windows_ = static_cast<Step>(
        std::ceil(kSettleCrossings * across / (wave * dt) / static_cast<Real>(window_)));
  }
}

Real ConfiningServo::plate_stress(const State& s, size_t k) const {
  return -s.tool_force[walls_[k].tool].dot(walls_[k].normal) / walls_[k].area;
}

Real ConfiningServo::target(Real axial_force) const {
  return rule_ == Confinement::Ratio ? ratio_ * axial_force * stress_per_force_ : pressure_;
}

void ConfiningServo::set_velocities(Simulation& run, Real axial_force) {
  const State& s = run.state_without_bond_history();
  const Real goal = target(axial_force);
  // The simulation scales every tool velocity by the speed factor of the platens' approach; the
  // plates' speeds are the servo's own.
  const Real unscale = 1 / s.tool_speed_factor;
  for (size_t k = 0; k < walls_.size(); ++k) {
    const Real stiffness = contact_stiffness(run.tool_candidates(walls_[k].tool),
                                             s.tool_contacts[walls_[k].tool], *particles_);
    const Real cap = loading_ && stiffness > 0 ? std::numeric_limits<Real>::max() : max_speed_;
    // A plate touching nothing closes in at the cap.
    const Real gain = stiffness > 0 ? relaxation_ * walls_[k].area / (stiffness * dt_)
                                    : std::numeric_limits<Real>::max();
    const Real error = plate_stress(s, k) - goal;
    const Real speed = error == 0 ? 0 : std::clamp(gain * error, -cap, cap);
    run.set_tool_velocity(walls_[k].tool, -walls_[k].normal * (speed * unscale));
  }
}

void ConfiningServo::close_window() {
  const Real n = static_cast<Real>(in_window_);
  const Real goal = window_target_sum_ / n;
  Real error = 0, mean = 0;
  for (size_t k = 0; k < walls_.size(); ++k) {
    const Real sigma = window_sum_[k] / n;
    error = std::max(error, std::abs(sigma - goal));
    mean += sigma / static_cast<Real>(walls_.size());
    window_sum_[k] = 0;
  }
  in_window_ = 0;
  window_target_sum_ = 0;
  window_mean_ = mean;
  if (loading_) {
    max_error_ = std::max(max_error_, error);
    return;
  }
  // The preload: the platen waits at rest until the pressure has held for the settle time.
  settled_for_ = error <= kSettledError * goal ? settled_for_ + 1 : 0;
  loading_ = settled_for_ >= settle_windows_;
}

void ConfiningServo::control(Simulation& run, Real axial_force) {
  if (walls_.empty()) return;
  const State& s = run.state_without_bond_history();
  const bool was_loading = loading_;
  for (size_t k = 0; k < walls_.size(); ++k) window_sum_[k] += plate_stress(s, k);
  window_target_sum_ += target(axial_force);
  if (++in_window_ == window_) close_window();
  if (!was_loading) run.set_tool_velocity(platen_, loading_ ? platen_velocity_ : Vec3::Zero());
  // The record up to the peak of the axial loading: the largest error of the windows closed so
  // far, and the last window's mean stress.
  if (was_loading && axial_force > peak_) {
    peak_ = axial_force;
    peaked_ = true;
    error_to_peak_ = max_error_;
    stress_at_peak_ = window_mean_;
    target_at_peak_ = target(axial_force);
  }
  set_velocities(run, axial_force);
}

void ConfiningServo::report(Result& r) const {
  if (walls_.empty() || !peaked_) return;
  r.confining_stress_at_peak = stress_at_peak_;
  r.confining_target_at_peak = target_at_peak_;
  r.servo_error = target_at_peak_ > 0 ? error_to_peak_ / target_at_peak_ : 0;
}

}  // namespace dem
