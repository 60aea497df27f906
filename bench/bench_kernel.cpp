// Kernel throughput (particle-steps/s, bond-steps/s) on the Table 1 compression block, intact
// and with 30 % of its bonds broken (contacts searched), and whole forward runs of both scenes.
//
// Every iteration of a kernel benchmark times the same 100 steps from the same preloaded state
// (restored outside the timing): the block is first compressed elastically to about 40 % of its
// peak, so bonds carry load and the particles move. (Stepping one block on and on, as an
// earlier version did, let the moving plate crush it during the benchmark: the "intact" block
// had 1,115 contacts by the end, and what was timed depended on the iteration count.)
//
// The kernel benchmarks run once per bond-kernel lane width the CPU has (/lanes:2 SSE2, 4
// AVX2, 8 AVX-512F; the results are the same bits); the forward runs use the default width
// (the widest, or ICEDEM_LANES). The large samples, the D = 5 mm compression block (20,520
// spheres, 115,189 bonds; /sample:0) and a random packing of the compression box at a mean
// D = 3.33 mm (51,228 spheres, 148,164 bonds; /sample:1), time steps inside one run at 1, 2,
// ... threads up to the cores (dem/step_threads.h; the results are the same bits): their bond
// columns (36 and 46 MB) do not fit in the caches, so they also show what memory bandwidth
// allows.
#include <benchmark/benchmark.h>

#include "dem/bond_kernel.h"
#include "dem/critical_step.h"
#include "dem/random.h"
#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "dem/simulation.h"
#include "dem/step_threads.h"

namespace {

constexpr int kPreloadSteps = 1000;  // at the approach speed: ~0.2 mm, ~40 % of the peak load
constexpr int kTimedSteps = 100;

dem::Simulation table1_block(double broken_fraction, int lane_width) {
  const dem::CompressionScene scene;
  const dem::Material material;
  dem::SceneSetup setup = dem::setup_compression(scene);
  dem::Model model = dem::build_model(setup.x, setup.radius, material, 1e-6);
  model.tools = setup.tools;
  // Break a seeded random subset by making those bonds infinitely weak in shear: they break at
  // the first step and become frictional contacts, and their particles are searched. (Before
  // the Simulation is made: it copies the bond constants. The critical step does not depend on
  // the strengths.)
  if (broken_fraction > 0) {
    dem::Rng rng(7);
    for (auto& b : model.bonds)
      if (rng.uniform() < broken_fraction) b.shear_strength = -1;
  }
  dem::StepSettings settings;
  settings.lane_width = lane_width;
  dem::Simulation sim(std::move(model), setup.x, settings);
  sim.set_dt(dem::RunOptions{}.dt_fraction *
             dem::damped_critical_step(dem::critical_step(sim.model(), sim.state()).dt,
                                       dem::Damping::Local, 0.7));
  sim.set_tool_speed_factor(setup.approach_speed / setup.loading_speed);
  for (int k = 0; k < kPreloadSteps; ++k) sim.step();
  return sim;
}

void run_steps(benchmark::State& state, double broken_fraction) {
  const dem::Simulation preloaded = table1_block(broken_fraction, static_cast<int>(state.range(0)));
  dem::Simulation sim = preloaded;
  for (auto _ : state) {
    state.PauseTiming();
    sim = preloaded;
    state.ResumeTiming();
    for (int k = 0; k < kTimedSteps; ++k) sim.step();
    benchmark::ClobberMemory();
  }
  const dem::State& s = preloaded.state();
  const double intact = static_cast<double>(s.bonds.size() - s.broken_tension - s.broken_shear);
  const double steps = static_cast<double>(kTimedSteps) * state.iterations();
  state.counters["particle_steps/s"] =
      benchmark::Counter(steps * sim.model().particles.size(), benchmark::Counter::kIsRate);
  state.counters["bond_steps/s"] = benchmark::Counter(steps * intact, benchmark::Counter::kIsRate);
  state.counters["intact_bonds"] = intact;
  state.counters["contacts"] = static_cast<double>(s.contacts.size());
  state.counters["load_kN"] = s.tool_force[1].norm() / 1e3;
  state.counters["lanes"] = sim.lane_width();
}

void BM_IntactBlock(benchmark::State& state) {
  run_steps(state, 0.0);
}
void BM_Block30PercentBroken(benchmark::State& state) {
  run_steps(state, 0.3);
}

template <class Scene>
void forward_run(benchmark::State& state) {
  dem::Result r;
  // r is read after the loop, so the runs cannot be optimised away.
  for (auto _ : state) r = dem::simulate(Scene{}, dem::Material{}, dem::RunOptions{});
  state.counters["steps"] = static_cast<double>(r.steps);
  state.counters["peak_MPa"] = r.peak_stress / 1e6;
  state.counters["peak_kN"] = r.peak_force / 1e3;
  state.counters["particle_steps/s"] = benchmark::Counter(
      static_cast<double>(r.steps) * r.particles * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["lanes"] = dem::default_lane_width();
}

dem::Simulation large_sample(bool random) {
  dem::CompressionScene scene;
  scene.diameter = random ? 0.00333 : 0.005;
  if (random) scene.lattice = dem::Lattice::Random;
  dem::SceneSetup setup = dem::setup_compression(scene);
  dem::Model model = dem::build_model(setup.x, setup.radius, dem::Material{}, setup.bond_gap);
  model.tools = setup.tools;
  dem::Simulation sim(std::move(model), setup.x, dem::StepSettings{});
  sim.set_dt(dem::RunOptions{}.dt_fraction *
             dem::damped_critical_step(dem::critical_step(sim.model(), sim.state()).dt,
                                       dem::Damping::Local, 0.7));
  sim.set_tool_speed_factor(setup.approach_speed / setup.loading_speed);
  for (int k = 0; k < 200; ++k) sim.step();
  return sim;
}

// 20 steps of large sample state.range(0) from its preloaded state, at state.range(1) threads.
void BM_LargeSample(benchmark::State& state) {
  static const dem::Simulation lattice = large_sample(false);
  static const dem::Simulation random = large_sample(true);
  const dem::Simulation& preloaded = state.range(0) ? random : lattice;
  dem::Simulation sim = preloaded;
  constexpr int kSteps = 20;
  for (auto _ : state) {
    state.PauseTiming();
    sim = preloaded;
    sim.set_threads(static_cast<int>(state.range(1)));
    state.ResumeTiming();
    for (int k = 0; k < kSteps; ++k) sim.step();
    benchmark::ClobberMemory();
  }
  const double steps = static_cast<double>(kSteps) * state.iterations();
  state.counters["particle_steps/s"] =
      benchmark::Counter(steps * sim.model().particles.size(), benchmark::Counter::kIsRate);
  state.counters["threads"] = sim.threads_last_step();
  state.counters["lanes"] = sim.lane_width();
}

void each_thread_count(benchmark::internal::Benchmark* b) {
  b->ArgNames({"sample", "threads"});
  for (int sample : {0, 1})
    for (int t = 1; t <= std::max(2, dem::usable_cores()); ++t) b->Args({sample, t});
}

void each_lane_width(benchmark::internal::Benchmark* b) {
  b->ArgName("lanes");
  for (int w : dem::available_lane_widths()) b->Arg(w);
}

BENCHMARK(BM_IntactBlock)->Apply(each_lane_width)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Block30PercentBroken)->Apply(each_lane_width)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_LargeSample)
    ->Apply(each_thread_count)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(forward_run<dem::CompressionScene>)
    ->Name("BM_CompressionForwardRun")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);
BENCHMARK(forward_run<dem::BendingScene>)
    ->Name("BM_BendingForwardRun")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

}  // namespace
