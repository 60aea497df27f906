// The forward function: scene -> particles, bonds and tools; critical step; explicit run until
// the measurement is complete (docs/model.md 5.3); divergence watch; the measured strength.
#include "dem/simulate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <variant>

#include "dem/critical_step.h"
#include "dem/loading_protocol.h"
#include "dem/scenes/scene.h"
#include "dem/servo.h"
#include "dem/simulation.h"
#include "dem/strain_gauge.h"

namespace dem {

const char* to_string(Status s) {
  switch (s) {
    case Status::Ok:
      return "ok";
    case Status::NoPeak:
      return "no_peak";
    case Status::Diverged:
      return "diverged";
    case Status::Refused:
      return "refused";
    case Status::Cancelled:
      return "cancelled";
  }
  return "unknown";
}

namespace {

using Clock = std::chrono::steady_clock;

// Secant slope of stress against strain (or force against displacement) between 10 % and 40 %
// of the peak on the rising branch: the initial modulus without the first contact transient.
Real initial_slope(const std::vector<Real>& y, const std::vector<Real>& x, Real peak) {
  int lo = -1, hi = -1;
  for (size_t k = 0; k < y.size(); ++k) {
    if (lo < 0 && y[k] >= 0.1 * peak) lo = static_cast<int>(k);
    if (y[k] >= 0.4 * peak) {
      hi = static_cast<int>(k);
      break;
    }
  }
  if (lo < 0 || hi <= lo || x[hi] == x[lo]) return 0;
  return (y[hi] - y[lo]) / (x[hi] - x[lo]);
}

// Least-squares slope of y against x over the rising branch from 10 % to 40 % of the peak: the
// same part of the curve as initial_slope, every sample of it, so that the oscillation the
// tools' start leaves in the sample averages out instead of sitting at the two end points.
Real fitted_slope(const std::vector<Real>& y, const std::vector<Real>& x, Real peak) {
  Real n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t k = 0; k < y.size() && y[k] < 0.4 * peak; ++k) {
    if (y[k] < 0.1 * peak) continue;
    n += 1;
    sx += x[k];
    sy += y[k];
    sxx += x[k] * x[k];
    sxy += x[k] * y[k];
  }
  const Real var = sxx - sx * sx / n;
  if (n < 2 || !(var > 0)) return 0;
  return (sxy - sx * sy / n) / var;
}

void take_snapshot(const Simulation& sim, Result& r) {
  const State& s = sim.state();
  const Model& m = sim.model();
  Snapshot snap;
  snap.step = s.step;
  snap.time = s.time;
  snap.position = s.x;
  snap.velocity = s.v;
  snap.damage.assign(s.x.size(), 0);
  std::vector<int> count(s.x.size(), 0);
  for (size_t b = 0; b < m.bonds.size(); ++b) {
    const Real d = s.bonds[b].broken ? 1 : 1 - s.bonds[b].secant;
    for (Index p : {m.bonds[b].i, m.bonds[b].j}) {
      snap.damage[p] += d;
      ++count[p];
    }
  }
  for (size_t p = 0; p < s.x.size(); ++p)
    if (count[p]) snap.damage[p] /= count[p];
  r.snapshots.push_back(std::move(snap));
}

// The tools start at full speed against a sample at rest. The impact stress of that start,
// relative to the bond strength, scales as v sqrt(E rho) / sigma_n^b; the fast approach was
// validated (docs/reproduction.md: within 0.3 % of a constant-speed run) at Table 1, 0.05 m/s
// with sigma_n^b = 0.74 MPa, E = 1 GPa, rho = 920 kg/m^3, where this number is 0.0648. A
// weaker (or stiffer, denser) sample gets a proportionally slower approach, never slower than
// the loading speed. Without the cap, at sigma_n^b = 0.1 MPa the 0.05 m/s approach broke bonds
// by impact, the beam bounced off the nose and the stop rule measured the impact (0.507 MPa
// against 0.279 MPa quasi-static). With loading_speed_scaling = "material" the approach speed
// is scaled already and stays below the cap unless set above 0.05 m/s (at the reference).
constexpr Real kApproachImpactNumber = 0.065;
Real approach_speed(const SceneSetup& setup, const Material& m) {
  const Real cap = kApproachImpactNumber * m.sigma_n / std::sqrt(m.youngs_modulus * m.density);
  return std::max(setup.loading_speed, std::min(setup.approach_speed, cap));
}

// The scene with its tool speeds scaled for the material.
Scene scaled_speeds(const Scene& scene, const Material& m) {
  const Real f = tool_speed_factor(scene, m);
  return std::visit(
      [&](auto s) -> Scene {
        s.loading_speed *= f;
        s.approach_speed *= f;
        return s;
      },
      scene);
}

// What the run has measured so far: the running peak of the load, the step it came at, and the
// largest net reactions of the tools across the load, overall and up to the peak. The peak
// force and its deflection go straight into the Result (a divergence rolls them back, see
// Healthy); the running peak stays here for the stop rule and the break locations.
struct LoadRecord {
  Real peak = 0;  // [N]
  Step peak_step = 0;
  // Along the scene's beam axis (if any) and the rest [N].
  Real max_along = 0, max_across = 0, max_along_to_peak = 0, max_across_to_peak = 0;

  void observe(Step step, const State& s, const SceneSetup& setup, Real disp, Real force,
               Result& r) {
    Vec3 net = Vec3::Zero();
    for (const Vec3& f : s.tool_force) net += f;
    const Vec3 lateral = net - setup.load_direction * net.dot(setup.load_direction);
    const Real along = std::abs(lateral.dot(setup.beam_axis));
    max_along = std::max(max_along, along);
    max_across =
        std::max(max_across, (lateral - setup.beam_axis * lateral.dot(setup.beam_axis)).norm());
    if (step > 0 && force > peak) {
      peak = force;
      r.peak_force = force;
      r.deflection_at_peak = disp;
      peak_step = s.step;
      max_along_to_peak = max_along;
      max_across_to_peak = max_across;
    }
  }
};

// One point of the load curve (Eq. 10 or 11 for the stress), with the strain gauged inside the
// sample when the scene has a gauge (compression).
void record_curve(Curve& c, const SceneSetup& setup, const StrainGauge& gauge, const State& s,
                  Real disp, Real force) {
  if (!gauge.empty()) c.sample_strain.push_back(gauge.strain(s.x));
  c.time.push_back(s.time);
  c.displacement.push_back(disp);
  c.force.push_back(force);
  c.stress.push_back(force * setup.stress_per_force);
  c.strain.push_back(disp * setup.strain_per_displacement);
}

// What was measured up to the last passed divergence check: after a divergence nothing
// recorded later may reach the output.
struct Healthy {
  Step curve_size = 0;
  Real peak_force = 0, deflection_at_peak = 0;

  void mark(const Result& r) {
    *this = {static_cast<Step>(r.curve.time.size()), r.peak_force, r.deflection_at_peak};
  }
  void restore(Result& r) const {
    for (auto* v :
         {&r.curve.time, &r.curve.displacement, &r.curve.force, &r.curve.stress, &r.curve.strain})
      v->resize(static_cast<size_t>(curve_size));
    if (!r.curve.sample_strain.empty())
      r.curve.sample_strain.resize(static_cast<size_t>(curve_size));
    r.peak_force = peak_force;
    r.deflection_at_peak = deflection_at_peak;
    r.snapshots.clear();
    r.kinetic_energy = r.strain_energy = 0;
  }
};

// docs/model.md 5.3: complete once the load has fallen below the stop fraction of the peak, but
// only after a bond has broken (early elastic oscillations can dip below a running peak), and
// only once the load has stayed down for the hold time: a weak bond that breaks under a tool
// sets the sample vibrating, and the dip of that vibration recovers within half a period
// (docs/stability.md section 5: without the hold, a beam at Weibull m = 1 ends at 0.19 MPa on
// such a dip, against its true peak of 0.96 MPa). The period is estimated from the secant
// stiffness at the peak and the whole sample's mass, 2 pi sqrt(M delta_peak / P_peak), which
// overestimates the period of the lowest mode: the hold errs on the long side.
class StopRule {
 public:
  StopRule(const RunOptions& opt, Real sample_mass)
      : fraction_(opt.stop_fraction), hold_periods_(opt.stop_hold_periods), mass_(sample_mass) {}

  // Called once a step, in order. At the displacement limit a load that is down stays down:
  // the measurement is complete however short the hold so far (a fast, dynamic run can reach
  // the limit within the hold). The hold (a square root) is evaluated only while the load is
  // down.
  bool complete(const State& s, Real force, Real peak, Real deflection_at_peak,
                bool at_disp_limit) {
    const Index broken = s.broken_tension + s.broken_shear;
    const bool below = broken > 0 && peak > 0 && force < fraction_ * peak;
    if (!below)
      below_since_ = -1;
    else if (below_since_ < 0)
      below_since_ = s.time;
    return below && (at_disp_limit ||
                     s.time - below_since_ >= hold_periods_ * 2 * std::numbers::pi *
                                                  std::sqrt(mass_ * deflection_at_peak / peak));
  }

 private:
  Real fraction_, hold_periods_, mass_;
  Real below_since_ = -1;  // when the load last fell below the stop fraction of the peak
};

// Divergence: non-finite state, a particle faster than the elastic wave speed, kinetic energy
// beyond all the work put in (a dissipative system cannot gain energy), or more energy held
// than the tools put in. It reads the state's peaks since the last check, so that a blow-up
// between checks is seen too, and resets them.
class DivergenceCheck {
 public:
  DivergenceCheck(const SceneSetup& setup, const Material& material, const RunOptions& opt, Real dt)
      : runaway_(opt.runaway_speed_factor * std::sqrt(material.youngs_modulus / material.density)),
        diameter_(setup.diameter),
        viscous_(opt.damping == Damping::Viscous),
        dt_(dt) {}

  // Why the run diverged, or "" when it is healthy.
  std::string operator()(Simulation& run, Step step, Real peak) const {
    const State& s = run.state_without_bond_history();  // strain_energy() reads the history
    bool finite = std::isfinite(s.peak_kinetic) && std::isfinite(s.peak_speed2);
    for (size_t i = 0; finite && i < s.x.size(); ++i) finite = std::isfinite(s.x[i].squaredNorm());
    const Real vmax2 = s.peak_speed2;
    const Real ke = finite ? s.peak_kinetic : 0;
    run.reset_peak_motion();
    const Real budget = 2 * std::abs(s.work_input) + 1e-12 * peak * diameter_ + 1e-300;
    // Energy balance: what the particles hold (kinetic + elastic) cannot exceed the work of
    // the tools less what local damping removed (friction, softening and breaks only
    // dissipate more). An unstable step creates energy from nothing and fails this even
    // when breaks and damping keep it from exploding.
    const bool balance_checked = !viscous_ && step > 0;
    const Real held = balance_checked && finite ? run.kinetic_energy() + run.strain_energy() : 0;
    const Real work = run.work_to_tool_position();
    const Real available = work - s.damping_work;
    // What is left of the mismatch is of the order of one step of the tools' work (the first
    // steps of a contact, a fast tool) and the springs of their last move: allowed for, twice
    // over.
    const Real step_work = std::abs(s.tool_power) * dt_ + run.tool_move_energy();
    if (!finite) return "non-finite positions or velocities";
    if (vmax2 > runaway_ * runaway_) return "a particle moves faster than the elastic wave speed";
    if (step > 0 && ke > budget && ke > 1e-9) return "kinetic energy exceeds twice the work input";
    if (balance_checked && held > 1.1 * available + 0.05 * work + 2 * step_work + 1e-9)
      return "the particles hold more energy than the tools put in (" + std::to_string(held) +
             " J against " + std::to_string(available) + " J net of damping)";
    return "";
  }

 private:
  Real runaway_, diameter_;
  bool viscous_;
  Real dt_;
};

// The scene's particles, bonds and tools for this material (docs/model.md 5.4). With the speeds
// scaled, the run is the same dimensionless problem at every bond strength, stiffness and
// density (docs/model.md 5.7).
SceneSetup setup_scene(const Scene& scene, const Material& material, const PackingHook& packing) {
  const Imperfection imperfection{material.position_jitter, material.seed};
  return std::visit(
      [&](const auto& s) {
        if constexpr (std::is_same_v<std::decay_t<decltype(s)>, CompressionScene>)
          return setup_compression(s, imperfection, packing);
        else
          return setup_bending(s, imperfection, packing);
      },
      scaled_speeds(scene, material));
}

// What the Result reports of a random packing: its fill, its wall layers, its bisection.
void report_random_packing(const SceneSetup& setup, const std::vector<BondPair>& pairs, Result& r) {
  r.coordination_by_wall = coordination_by_wall_distance(
      setup.x, pairs, setup.box, setup.diameter / 2,
      static_cast<int>(std::ceil(setup.box.minCoeff() / setup.diameter)));
  r.solid_fraction = 1 - r.porosity;
  r.interior_solid_fraction =
      interior_solid_fraction(setup.x, setup.radius, setup.box, 2 * setup.diameter);
  r.packing_draw_fraction = setup.packing.draw_fraction;
  r.packing_trials = setup.packing.trials;
  r.packing_fire_iterations = setup.packing.fire_iterations;
}

// The bonded model of the scene, with what the Result reports of the sample and its tools.
Model build_scene_model(const SceneSetup& setup, const Material& material, const RunOptions& opt,
                        Result& r) {
  r.scene = setup.name;
  // Bonds join spheres whose gap is below the scene's tolerance (1e-6 of the radius sum for
  // a lattice), widened to cover the jitter.
  const Real gap_tolerance = setup.bond_gap + 3.5 * material.position_jitter;
  Model model = build_model(setup.x, setup.radius, material, gap_tolerance);
  model.tools = setup.tools;
  if (opt.gravity) model.gravity = Vec3(0, 0, -9.81);
  r.particles = model.particles.size();
  r.bonds = static_cast<Index>(model.bonds.size());
  std::vector<BondPair> pairs;
  pairs.reserve(model.bonds.size());
  for (const BondParams& b : model.bonds) pairs.push_back({b.i, b.j});
  const PackingStats st = packing_stats(setup.x, setup.radius, pairs, setup.box_volume);
  r.porosity = st.porosity;
  r.coordination = st.coordination;
  r.fabric_anisotropy = st.fabric_anisotropy;
  if (setup.box.minCoeff() > 0) report_random_packing(setup, pairs, r);
  r.radius = setup.radius;
  r.section = to_string(setup.section);
  r.section_width = setup.section_width;
  r.section_height = setup.section_height;
  r.loading_speed = setup.loading_speed;
  r.approach_speed = approach_speed(setup, material);
  return model;
}

// The time step: the damped critical step of the model (docs/model.md, Eq. 8) times dt_fraction.
void set_time_step(Simulation& run, const RunOptions& opt, Result& r) {
  const CriticalStep crit = critical_step(run.model(), run.state());
  r.dt_critical =
      damped_critical_step(crit.dt, opt.damping, opt.local_damping, opt.viscous_damping);
  r.dt = opt.dt_fraction * r.dt_critical;
  run.set_dt(r.dt);
}

std::string divergence_message(const State& s, const std::string& why, Real dt, Real dt_fraction) {
  return "simulation diverged at step " + std::to_string(s.step) +
         " (t = " + std::to_string(s.time) + " s): " + why + "; dt = " + std::to_string(dt) +
         " s is " + std::to_string(dt_fraction) + " of the critical step";
}

// What the Result reports once the loop has stopped: energies, strength, modulus, breaks and
// the reactions up to the peak.
void finish(const Simulation& run, const SceneSetup& setup, const LoadRecord& load,
            const Healthy& healthy, Result& r) {
  const State& s = run.state();
  if (r.status == Status::Diverged) {
    healthy.restore(r);
  } else {
    r.kinetic_energy = run.kinetic_energy();
    r.strain_energy = run.strain_energy();
  }
  r.peak_stress = r.peak_force * setup.stress_per_force;
  // A loss of contact after the peak (the beam slid once the measurement was made) is harmless.
  if (r.contact_lost_step >= 0 &&
      (load.peak_step < r.contact_lost_step || r.status == Status::Diverged))
    r.contact_lost_step = -1;
  if (r.contact_lost_step >= 0)
    r.warning =
        "the loading tool lost contact with the sample at step " +
        std::to_string(r.contact_lost_step) +
        ", before any bond broke (the sample slid on the other tools): the peak is not a strength";
  r.strain_at_peak = r.deflection_at_peak * setup.strain_per_displacement;
  r.modulus = initial_slope(r.curve.force, r.curve.displacement, r.peak_force) *
              setup.modulus_per_stiffness;
  if (!r.curve.sample_strain.empty())
    r.sample_modulus = fitted_slope(r.curve.stress, r.curve.sample_strain, r.peak_stress);
  r.broken_tension = s.broken_tension;
  r.broken_shear = s.broken_shear;
  r.broken_shear_softened = s.broken_shear_softened;
  r.breaks = run.breaks();
  r.span = setup.span;
  r.span_requested = setup.span_requested;
  const bool beam = setup.beam_axis.squaredNorm() > 0;
  if (r.peak_force > 0) {
    r.max_horizontal_reaction_fraction =
        (beam ? load.max_along_to_peak : load.max_across_to_peak) / r.peak_force;
    if (beam) r.max_transverse_reaction_fraction = load.max_across_to_peak / r.peak_force;
  }
  locate_breaks(setup, load.peak_step, r);
  r.steps = s.step;
  const Real work = run.work_to_tool_position();
  r.work_input = std::isfinite(work) ? work : 0;
}

}  // namespace

Real tool_speed_factor(const Scene& scene, const Material& m) {
  constexpr Real kE = 1e9, kRho = 920, kSigmaN = 0.74e6;  // Table 1
  const SpeedScaling rule = std::visit([](const auto& s) { return s.speed_scaling; }, scene);
  if (rule == SpeedScaling::None) return 1;
  return m.sigma_n / kSigmaN * std::sqrt(kE * kRho / (m.youngs_modulus * m.density));
}

namespace {

// What may end a run at a check step.
struct RunEnd {
  bool complete = false;  // the stop rule is met
  bool at_limit = false;  // the displacement or the step limit is reached
  bool at_step_limit = false;
};

// The check made every run.check_every steps and whenever the run could end. A run never ends,
// healthy, without it: a diverged run ends with its step named; a healthy one is marked, then
// ends when complete, at a limit or cancelled. True when the run ends (r says how).
bool ends_at_check(Simulation& run, Step step, const RunEnd& end, const DivergenceCheck& diverged,
                   Real peak, const RunOptions& opt, const Hooks& hooks, Healthy& healthy,
                   Result& r) {
  const State& s = run.state_without_bond_history();
  if (const std::string why = diverged(run, step, peak); !why.empty()) {
    r.status = Status::Diverged;
    r.failed_step = s.step;
    r.message = divergence_message(s, why, r.dt, opt.dt_fraction);
    return true;
  }
  healthy.mark(r);
  if (end.complete) {
    r.status = Status::Ok;
    r.message.clear();
    return true;
  }
  if (end.at_limit) {
    if (end.at_step_limit)
      r.message = "step limit reached (run.max_steps = " + std::to_string(opt.max_steps) +
                  ") before the load fell below the stop fraction";
    return true;
  }
  if (hooks.cancel && hooks.cancel->load(std::memory_order_relaxed)) {
    r.status = Status::Cancelled;
    r.message = "cancelled";
    return true;
  }
  return false;
}

StepSettings step_settings(const RunOptions& opt) {
  StepSettings settings;
  settings.damping = opt.damping;
  settings.local_damping = opt.local_damping;
  settings.viscous_damping = opt.viscous_damping;
  settings.threads = opt.threads;
  return settings;
}

}  // namespace

Result simulate(const Scene& scene, const Material& material, const RunOptions& opt,
                const Hooks& hooks) {
  const auto start = Clock::now();
  material.validate();
  opt.validate();
  std::visit([](const auto& s) { s.validate(); }, scene);
  const SceneSetup setup = setup_scene(scene, material, hooks.packing);
  Result r;
  Simulation run(build_scene_model(setup, material, opt, r), setup.x, step_settings(opt));
  set_time_step(run, opt, r);

  const Real max_disp =
      opt.max_displacement > 0 ? opt.max_displacement : setup.default_max_displacement;
  const Index tool = setup.loading_tool;
  // Compression: the strain inside the sample, for the modulus without the tool springs.
  const StrainGauge gauge = setup.strain_per_displacement > 0
                                ? StrainGauge(setup.x, setup.load_direction)
                                : StrainGauge();
  Real sample_mass = 0;
  for (Real m : run.model().particles.mass) sample_mass += m;
  LoadRecord load;
  Healthy healthy;
  StopRule stop(opt, sample_mass);
  const DivergenceCheck diverged(setup, material, opt, r.dt);
  ConfiningServo servo(setup, run.model(), r.dt, r.approach_speed);  // docs/model.md 5.8
  auto next_progress = start + std::chrono::duration<double>(hooks.progress_interval_s);
  r.status = Status::NoPeak;
  r.message = "displacement limit reached before the load fell below the stop fraction";

  // docs/model.md 5.7: the elastic approach to the first damage is rate-independent when
  // quasi-static, so it may run faster; after it the protocol sets the pace.
  LoadingPacer pacer({setup.loading_protocol, r.loading_speed, r.approach_speed,
                      setup.unbalanced_ratio, setup.rate_per_period, sample_mass,
                      setup.taper_from_utilization, setup.taper_to_utilization});
  run.set_tool_speed_factor(pacer.factor(run, 0, 0));
  for (Step step = 0;; ++step) {
    const State& s = run.state_without_bond_history();
    const Real disp = run.tool_displacement(tool).norm();
    const Real force = s.tool_force[tool].dot(setup.load_direction);
    if (r.softening_step < 0 && s.softening_bonds > 0)
      r.softening_step = s.step, r.softening_speed = r.loading_speed * s.tool_speed_factor;
    if (r.contact_lost_step < 0 && s.softening_bonds > 0 &&
        s.broken_tension + s.broken_shear == 0 && force <= 0)
      r.contact_lost_step = s.step;
    load.observe(step, s, setup, disp, force, r);
    if (step % opt.curve_every == 0) record_curve(r.curve, setup, gauge, s, disp, force);
    if (opt.snapshot_every > 0 && step % opt.snapshot_every == 0) take_snapshot(run, r);

    const bool at_disp_limit = disp >= max_disp;
    const bool complete = stop.complete(s, force, load.peak, r.deflection_at_peak, at_disp_limit);
    const bool at_limit = at_disp_limit || step >= opt.max_steps;
    // A run never ends, healthy, without a final divergence check.
    if (complete || at_limit || step % opt.check_every == 0) {
      const RunEnd end{complete, at_limit, at_limit && disp < max_disp};
      if (ends_at_check(run, step, end, diverged, load.peak, opt, hooks, healthy, r)) break;
      if (hooks.progress && Clock::now() >= next_progress) {
        next_progress = Clock::now() + std::chrono::duration<double>(hooks.progress_interval_s);
        hooks.progress({s.step, s.time, disp, force * setup.stress_per_force,
                        load.peak * setup.stress_per_force, s.broken_tension + s.broken_shear});
      }
    }
    // Set after the check, which books the last move at the factor it was made with, and before
    // the servo, which reads it.
    run.set_tool_speed_factor(pacer.factor(run, force, disp));
    servo.control(run, force);
    run.step();
  }
  finish(run, setup, load, healthy, r);
  servo.report(r);
  r.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

}  // namespace dem
