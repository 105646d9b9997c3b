// Fluid particle-steps per second of the WCSPH solver on the lecture's corner dam break
// (data/scenes/corner_dam_break.json: gravity, pressure, viscosity, walls), at about 16k, 64k
// and 130k fluid particles, 1 and 2 threads; bytes of memory per fluid particle; and the same
// scene without viscosity, to show what an absent effect saves, and in double precision.
//
//   build/bin/bench_sim --benchmark_counters_tabular=true
//
// items_per_second is fluid particle-steps per second. Each benchmark first lets the dam fall
// for kWarmupSeconds of simulated time, so the neighbour counts are those of a moving flow
// rather than of the initial lattice.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include <tbb/global_control.h>

#include "tait/sim/solver.h"

using namespace tait::sim;

namespace {

// Simulated time before measuring: the column has started to move (pressure has built up).
constexpr double kWarmupSeconds = 0.01;
// Steps per benchmark iteration: long enough that timer overhead is nothing.
constexpr int kStepsPerIteration = 5;

// Particle spacings giving about 16k, 64k and 130k fluid particles in the corner column.
double spacing_for(int size) {
  switch (size) {
  case 16: return 0.02;
  case 64: return 0.0126;
  default: return 0.01;
  }
}

Scene scene_for(int size, bool viscosity, bool double_precision) {
  Scene scene = load_scene(std::string(TAIT_SOURCE_DIR) + "/data/scenes/corner_dam_break.json");
  scene.particle_spacing = spacing_for(size);
  if (!viscosity) scene.effects.remove(Effect::viscosity);
  if (double_precision) scene.solver.precision = Precision::double_precision;
  return scene;
}

void run(benchmark::State& state, bool viscosity, bool double_precision = false) {
  const int size = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  Solver solver(scene_for(size, viscosity, double_precision));
  solver.advance_to(kWarmupSeconds);
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) solver.step(1.0);
  }
  const double n = double(solver.fluid_count());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kStepsPerIteration * n));
  state.counters["fluid"] = n;
  state.counters["boundary"] = double(solver.boundary_count());
  state.counters["bytes_per_fluid"] = double(solver.memory_bytes()) / n;
  state.counters["threads"] = threads;
}

void BM_CornerDamBreak(benchmark::State& state) { run(state, true); }
void BM_CornerDamBreakNoViscosity(benchmark::State& state) { run(state, false); }
void BM_CornerDamBreakDouble(benchmark::State& state) { run(state, true, true); }

void sizes(benchmark::internal::Benchmark* b) {
  for (int size : {16, 64, 130})
    for (int threads : {1, 2}) b->Args({size, threads});
  b->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(1.0);
}

} // namespace

BENCHMARK(BM_CornerDamBreak)->Apply(sizes);
BENCHMARK(BM_CornerDamBreakNoViscosity)
    ->Args({130, 2})
    ->Args({16, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
// What double precision costs in speed and memory (the accuracy side is in tests/sim).
BENCHMARK(BM_CornerDamBreakDouble)
    ->Args({130, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

BENCHMARK_MAIN();
