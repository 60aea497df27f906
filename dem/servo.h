// The servo of a confined compression test (docs/model.md 5.8): four side plates, each driven
// along its normal to hold a target stress, as PFC's servo walls and YADE's triaxial stress
// controller do. The target is a constant confining pressure (held first with the loading platen
// at rest, then during the axial loading) or a constant ratio to the current axial stress.
#pragma once

#include <vector>

#include "dem/result.h"
#include "dem/scenes/scene.h"
#include "dem/simulation.h"

namespace dem {

class ConfiningServo {
 public:
  // Inactive (control() and report() do nothing) when the scene has no side plates. dt: the run's
  // time step [s]; max_speed: the fastest a plate may move during a preload or without a contact
  // [m/s]. The model must outlive the servo.
  ConfiningServo(const SceneSetup& setup, const Model& model, Real dt, Real max_speed);

  bool active() const { return !walls_.empty(); }
  // Whether the axial loading has started (at once for a ratio; once the pressure holds).
  bool loading() const { return loading_; }

  // Once a step, before Simulation::step(): reads each plate's stress, sets its velocity
  // v = -n G (sigma - target) (n its normal towards the sample, G = alpha A / (k_n N_c dt) over
  // its contacts of the step), holds the loading platen at rest until a confining pressure has
  // settled, and keeps the record up to the peak. axial_force: the loading platen's reaction
  // along the load direction [N].
  void control(Simulation& run, Real axial_force);

  // The Result's confining stress and target at the peak and the servo's error (dem/result.h).
  void report(Result& r) const;

  // The normal stress a side plate carries [Pa] (compression positive).
  Real plate_stress(const State& s, size_t k) const;

 private:
  struct Wall {
    Index tool;
    Vec3 normal;  // towards the particles
    Real area;    // [m^2]
  };
  Real target(Real axial_force) const;
  void set_velocities(Simulation& run, Real axial_force);
  // At the end of each window: its plate stresses' mean, and the largest error of a plate's.
  void close_window();

  std::vector<Wall> walls_;
  Confinement rule_ = Confinement::None;
  Real pressure_ = 0, ratio_ = 0, stress_per_force_ = 0, max_speed_ = 0;
  Real relaxation_ = 0, dt_ = 0;          // alpha, and the step [s], of the gain
  const Particles* particles_ = nullptr;  // their tool stiffness k_n
  Index platen_ = 0;
  Vec3 platen_velocity_ = Vec3::Zero();
  bool loading_ = true;
  // The stresses are judged over windows of one period of a face sphere on its plate spring:
  // a single contact made or lost on a face of N_c moves that plate's stress by ~1 / N_c for a
  // few steps, a rattle the sample does not feel, which the window mean removes.
  Step window_ = 1, in_window_ = 0;
  std::vector<Real> window_sum_;  // per plate [Pa steps]
  Real window_target_sum_ = 0;
  Real window_mean_ = 0;                       // the last closed window's mean plate stress [Pa]
  Step settle_windows_ = 0, settled_for_ = 0;  // the preload's hold, and how long it has held
  // The record of the axial loading: running peak, largest error so far, and their values there.
  Real peak_ = 0, max_error_ = 0;
  Real error_to_peak_ = 0, stress_at_peak_ = 0, target_at_peak_ = 0;
  bool peaked_ = false;
};

}  // namespace dem
