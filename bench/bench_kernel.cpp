// Kernel throughput (particle-steps/s, bond-steps/s) on the Table 1 compression block, intact
// and with 30 % of its bonds broken (contacts searched), and whole forward runs of both scenes.
#include <benchmark/benchmark.h>

#include "dem/critical_step.h"
#include "dem/random.h"
#include "dem/scenes/scene.h"
#include "dem/simulate.h"
#include "dem/simulation.h"

namespace {

dem::Simulation table1_block(double broken_fraction) {
  const dem::CompressionScene scene;
  const dem::Material material;
  dem::SceneSetup setup = dem::setup_compression(scene);
  dem::Model model = dem::build_model(setup.x, setup.radius, material, 1e-6);
  model.tools = setup.tools;
  dem::Simulation sim(std::move(model), setup.x, dem::StepSettings{});
  sim.set_dt(dem::RunOptions{}.dt_fraction * dem::critical_step(sim.model(), sim.state()).dt);
  // Break a seeded random subset by making those bonds infinitely weak in shear at the first
  // step: they then become frictional contacts and their particles are searched.
  if (broken_fraction > 0) {
    dem::Rng rng(7);
    dem::Model& m = const_cast<dem::Model&>(sim.model());
    for (auto& b : m.bonds)
      if (rng.uniform() < broken_fraction) b.shear_strength = -1;
  }
  // Some motion so that nothing is trivially zero.
  dem::Rng rng(3);
  for (auto& v : sim.state().v) v = dem::Vec3(rng.symmetric(), rng.symmetric(), rng.symmetric()) * 1e-3;
  return sim;
}

void run_steps(benchmark::State& state, double broken_fraction) {
  dem::Simulation sim = table1_block(broken_fraction);
  sim.step();  // breaks happen here, outside the timing
  for (auto _ : state) {
    for (int k = 0; k < 100; ++k) sim.step();
    benchmark::ClobberMemory();
  }
  const double steps = 100.0 * state.iterations();
  state.counters["particle_steps/s"] =
      benchmark::Counter(steps * sim.model().particles.size(), benchmark::Counter::kIsRate);
  state.counters["bond_steps/s"] =
      benchmark::Counter(steps * sim.model().bonds.size(), benchmark::Counter::kIsRate);
  state.counters["contacts"] = static_cast<double>(sim.state().contacts.size());
}

void BM_IntactBlock(benchmark::State& state) { run_steps(state, 0.0); }
void BM_Block30PercentBroken(benchmark::State& state) { run_steps(state, 0.3); }

template <class Scene>
void forward_run(benchmark::State& state) {
  dem::Result r;
  for (auto _ : state) r = dem::simulate(Scene{}, dem::Material{}, dem::RunOptions{});
  state.counters["steps"] = static_cast<double>(r.steps);
  state.counters["peak_MPa"] = r.peak_stress / 1e6;
}

BENCHMARK(BM_IntactBlock)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Block30PercentBroken)->Unit(benchmark::kMicrosecond);
BENCHMARK(forward_run<dem::CompressionScene>)->Name("BM_CompressionForwardRun")->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(forward_run<dem::BendingScene>)->Name("BM_BendingForwardRun")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
