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
  case 16:
    return 0.02;
  case 64:
    return 0.0126;
  default:
    return 0.01;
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
    for (int i = 0; i < kStepsPerIteration; ++i)
      solver.step(1.0);
  }
  const double n = double(solver.fluid_count());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kStepsPerIteration * n));
  state.counters["fluid"] = n;
  state.counters["boundary"] = double(solver.boundary_count());
  state.counters["bytes_per_fluid"] = double(solver.memory_bytes()) / n;
  state.counters["threads"] = threads;
}

void BM_CornerDamBreak(benchmark::State& state) {
  run(state, true);
}
void BM_CornerDamBreakNoViscosity(benchmark::State& state) {
  run(state, false);
}
void BM_CornerDamBreakDouble(benchmark::State& state) {
  run(state, true, true);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (int size : {16, 64, 130})
    for (int threads : {1, 2})
      b->Args({size, threads});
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

// What each effect costs: the same corner dam break at about 64k fluid particles on 2 threads,
// first with only gravity and pressure, then with each effect added alone (wall friction, a
// mesh collider and an open face need the walls, so their rows add them to the walls row; the
// two surface tension rows add one model each).
// The row's label names its effect set; compare items_per_second with the base row.
enum EffectRow : int {
  kBase,
  kViscosity,
  kArtificialViscosity,
  kWalls,
  kWallsFriction,
  kWallsCollider,
  kWallsOpenFace,
  kEmitter,
  kSurfaceAkinci,
  kSurfaceBeckerTeschner,
  kRowCount
};

void BM_EffectCost(benchmark::State& state) {
  const int row = static_cast<int>(state.range(0));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  Scene scene = scene_for(64, true, false);
  scene.effects = EffectSet{};
  scene.effects.add(Effect::gravity);
  scene.effects.add(Effect::pressure);
  scene.material.viscosity = 0;
  const char* label = "gravity + pressure";
  switch (row) {
  case kViscosity:
    scene.effects.add(Effect::viscosity);
    scene.material.viscosity = 0.1; // the scene's own
    label = "+ viscosity";
    break;
  case kArtificialViscosity:
    scene.effects.add(Effect::artificial_viscosity);
    scene.material.artificial_viscosity = 0.1; // a common alpha
    label = "+ artificial_viscosity";
    break;
  case kWalls:
    scene.effects.add(Effect::walls);
    label = "+ walls";
    break;
  case kWallsFriction:
    scene.effects.add(Effect::walls);
    scene.effects.add(Effect::wall_friction);
    scene.material.wall_friction = 0.1; // as sticky as the scene's viscosity
    label = "+ walls + wall_friction";
    break;
  case kWallsCollider: {
    scene.effects.add(Effect::walls);
    ColliderSpec sphere;
    sphere.mesh = std::string(TAIT_SOURCE_DIR) + "/data/meshes/sphere.obj";
    sphere.translation = {0.8, 0.15, 0.8};
    sphere.scale = 0.15;
    scene.colliders.push_back(sphere);
    label = "+ walls + mesh collider (sphere r = 0.15 m)";
    break;
  }
  case kWallsOpenFace:
    scene.effects.add(Effect::walls);
    scene.open_faces[1] = true; // x_max
    label = "+ walls + open face (x_max)";
    break;
  case kEmitter: {
    Emitter e;
    e.shape = Emitter::Shape::circle;
    e.center = {0.9, 0.7, 0.9};
    e.radius = 0.05;
    e.velocity = {0, -2, 0};
    e.end = 10;
    e.max_particles = 100000;
    scene.emitters.push_back(e);
    label = "+ emitter (r = 5 cm, 2 m/s)";
    break;
  }
  // The coefficient changes the forces, not the work per step (the capillary step limit is
  // not what is timed here): water-like values.
  case kSurfaceAkinci:
    scene.effects.add(Effect::surface_tension);
    scene.material.surface_tension_model = SurfaceTensionModel::akinci;
    scene.material.surface_tension = 0.05;
    label = "+ surface_tension (akinci)";
    break;
  case kSurfaceBeckerTeschner:
    scene.effects.add(Effect::surface_tension);
    scene.material.surface_tension_model = SurfaceTensionModel::becker_teschner;
    scene.material.surface_tension = 2e-3;
    label = "+ surface_tension (becker_teschner)";
    break;
  default:
    break;
  }
  Solver solver(scene);
  solver.advance_to(kWarmupSeconds);
  std::uint64_t particle_steps = 0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      solver.step(1.0);
      particle_steps += solver.fluid_count();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(particle_steps));
  state.SetLabel(label);
  state.counters["fluid"] = double(solver.fluid_count());
  state.counters["boundary"] = double(solver.boundary_count());
}
BENCHMARK(BM_EffectCost)
    ->DenseRange(0, kRowCount - 1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

BENCHMARK_MAIN();
