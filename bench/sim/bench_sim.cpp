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

#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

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
// first with only gravity and pressure, then one row per other effect of the effect table
// (kEffectTable), each added with the effects it needs and its typical strength (the table's
// example value of its material key), then the scene features (a mesh collider and an open face
// need the walls, so their rows add them) and the second surface tension model. The row's label
// names its effect set; compare items_per_second with the base row.
struct EffectRow {
  std::string label;
  std::vector<std::string> effects;
  std::vector<std::pair<std::string, std::string>> material; ///< key, JSON value
  std::function<void(Scene&)> feature;                       ///< scene features beyond effects
};

std::vector<EffectRow> effect_rows() {
  const std::vector<std::string> base = {"gravity", "pressure"};
  std::vector<EffectRow> rows = {{"gravity + pressure", base, {}, {}}};
  for (const EffectInfo& e : kEffectTable) {
    if (e.effect == Effect::gravity || e.effect == Effect::pressure) continue;
    EffectRow row{"+", base, {}, {}};
    for (const EffectInfo& needed : kEffectTable)
      if ((e.needs & effect_bit(needed.effect)) && needed.effect != Effect::pressure)
        row.effects.push_back(needed.name), row.label += std::string(" ") + needed.name + " +";
    row.effects.push_back(e.name);
    row.label += std::string(" ") + e.name;
    if (*e.parameter) row.material.emplace_back(e.parameter, e.example);
    rows.push_back(row);
  }
  const std::vector<std::string> walls = {"gravity", "pressure", "walls"};
  rows.push_back({"+ walls + mesh collider (sphere r = 0.15 m)", walls, {}, [](Scene& scene) {
                    ColliderSpec sphere;
                    sphere.mesh = std::string(TAIT_SOURCE_DIR) + "/data/meshes/sphere.obj";
                    sphere.translation = {0.8, 0.15, 0.8};
                    sphere.scale = 0.15;
                    scene.colliders.push_back(sphere);
                  }});
  rows.push_back({"+ walls + open face (x_max)", walls, {}, [](Scene& scene) {
                    scene.open_faces[1] = true; // x_max
                  }});
  rows.push_back({"+ emitter (r = 5 cm, 2 m/s)", base, {}, [](Scene& scene) {
                    Emitter e;
                    e.shape = Emitter::Shape::circle;
                    e.center = {0.9, 0.7, 0.9};
                    e.radius = 0.05;
                    e.velocity = {0, -2, 0};
                    e.end = 10;
                    e.max_particles = 100000;
                    scene.emitters.push_back(e);
                  }});
  // The coefficient changes the forces, not the work per step (the capillary step limit is
  // not what is timed here): a water-like value.
  rows.push_back({"+ surface_tension (becker_teschner)",
                  {"gravity", "pressure", "surface_tension"},
                  {{"surface_tension", R"({"model": "becker_teschner", "coefficient": 2e-3})"}},
                  {}});
  return rows;
}

// The corner dam break at 64k with the row's effects and material keys, through the scene
// parser (so a row is what a scene file with those keys gives).
Scene effect_row_scene(const EffectRow& row) {
  const std::string file = std::string(TAIT_SOURCE_DIR) + "/data/scenes/corner_dam_break.json";
  std::ifstream in(file);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["particle_spacing"] = spacing_for(64);
  doc["effects"] = row.effects;
  doc["material"].erase("viscosity");
  for (const auto& [key, value] : row.material)
    doc["material"][key] = nlohmann::json::parse(value);
  Scene scene = parse_scene(doc.dump(), file);
  if (row.feature) row.feature(scene);
  return scene;
}

void BM_EffectCost(benchmark::State& state) {
  const EffectRow row = effect_rows()[static_cast<std::size_t>(state.range(0))];
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  Solver solver(effect_row_scene(row));
  solver.advance_to(kWarmupSeconds);
  std::uint64_t particle_steps = 0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      solver.step(1.0);
      particle_steps += solver.fluid_count();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(particle_steps));
  state.SetLabel(row.label);
  state.counters["fluid"] = double(solver.fluid_count());
  state.counters["boundary"] = double(solver.boundary_count());
}
BENCHMARK(BM_EffectCost)
    ->DenseRange(0, static_cast<int>(effect_rows().size()) - 1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

BENCHMARK_MAIN();
