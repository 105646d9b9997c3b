// Cache write and read rates (particles per second) and bytes per particle.
//   build/bin/bench_cache --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <random>

#include "tait/cache/frame.h"

namespace {

namespace fs = std::filesystem;

// A block of water on a jittered lattice, as the solver writes it (positions in spatial order,
// smooth velocity and density fields), so compression sees realistic data.
tait::cache::ParticleFrame water_block(std::size_t n) {
  const double spacing = 0.01;
  const auto side = static_cast<std::size_t>(std::ceil(std::cbrt(static_cast<double>(n))));
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> jitter(-0.1 * spacing, 0.1 * spacing);
  tait::cache::ParticleFrame frame;
  frame.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = (i % side) * spacing, y = (i / side % side) * spacing,
                 z = (i / side / side) * spacing;
    frame.position[i] = {x + jitter(rng), y + jitter(rng), z + jitter(rng)};
    frame.velocity[i] = {static_cast<float>(0.5 * y), static_cast<float>(-0.2 * x), 0.1f};
    frame.density[i] = static_cast<float>(1000.0 + 3.0 * jitter(rng) / spacing);
    frame.pressure[i] = static_cast<float>(1000.0 * 9.81 * (side * spacing - y));
    frame.id[i] = static_cast<std::int32_t>(i);
  }
  frame.meta.particle_spacing = spacing;
  frame.meta.rest_density = 1000.0;
  frame.meta.particle_mass = 1e-3;
  frame.meta.support_radius = 2 * spacing;
  frame.meta.kernel = "cubic_spline";
  frame.meta.scene_name = "bench";
  return frame;
}

std::string scratch_file() {
  return (fs::temp_directory_path() / ("tait_bench_cache_" + std::to_string(getpid()) + ".vdb"))
      .string();
}

void BM_CacheWrite(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto frame = water_block(n);
  const std::string path = scratch_file();
  for (auto _ : state)
    tait::cache::write_frame(path, frame);
  state.counters["particles_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bytes_per_particle"] = static_cast<double>(fs::file_size(path)) / n;
  fs::remove(path);
}

void BM_CacheRead(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  const std::string path = scratch_file();
  tait::cache::write_frame(path, water_block(n));
  for (auto _ : state)
    benchmark::DoNotOptimize(tait::cache::read_frame(path));
  state.counters["particles_per_s"] =
      benchmark::Counter(static_cast<double>(n), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["bytes_per_particle"] = static_cast<double>(fs::file_size(path)) / n;
  fs::remove(path);
}

BENCHMARK(BM_CacheWrite)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CacheRead)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

} // namespace

BENCHMARK_MAIN();
