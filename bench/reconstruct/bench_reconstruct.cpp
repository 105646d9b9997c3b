// End-to-end reconstruction throughput (read cache frame -> colour field -> mesh -> write GLB),
// for both kernels, on a dam-break-like frame (~130k particles: a block that has started to
// collapse into a wedge, with a jittered free surface) and on a 1M-particle one, at the default
// voxel size, and on the dense jittered cube of issue 17 (100^3 at 1 cm, jitter +-0.25 spacing,
// voxel one spacing), with 1 and 2 threads. Reports particles/s and the peak resident memory.
//
//   build/bin/bench_reconstruct --benchmark_min_time=1
//
// TAIT_BENCH_VOXEL overrides the voxel size (spacings). If TAIT_BENCH_FRAME names a solver cache
// frame, it is used instead of the generated 130k one.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include <tbb/global_control.h>

#include "tait/cache/frame.h"
#include "tait/cache/lattice.h"
#include "tait/reconstruct/export.h"
#include "tait/reconstruct/frame_job.h"
#include "tait/reconstruct/reconstruct.h"

namespace {

using namespace tait;

/// A dam-break-like frame: a column w x h x d spacings whose top slopes down towards +x (the
/// collapsing front), particles jittered by 0.1 spacing, spacing 0.01 m.
cache::ParticleFrame dam_break_frame(int w, int h, int d) {
  const double dx = 0.01;
  cache::ParticleFrame f = cache::lattice_frame(dx);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-0.1, 0.1);
  for (int i = 0; i < w; ++i) {
    const double t = double(i) / w;
    const int height = static_cast<int>(h * (t < 0.5 ? 1.0 : 1.0 - 1.4 * (t - 0.5)));
    for (int j = 0; j < height; ++j)
      for (int k = 0; k < d; ++k) {
        const double a = jitter(rng), b = jitter(rng), c = jitter(rng);
        cache::add_lattice_particle(
            f, {(i + 0.5 + a) * dx, (j + 0.5 + b) * dx, (k + 0.5 + c) * dx},
            {static_cast<float>(t), -static_cast<float>(0.1 * j / h), 0.0f});
      }
  }
  return f;
}

std::string bench_dir() {
  const auto dir = std::filesystem::temp_directory_path() / "tait_bench_reconstruct";
  std::filesystem::create_directories(dir);
  return dir.string();
}

/// Cache file for a set: 0 = the 130k dam break, 1 = the 1M dam break, 2 = the 1M jittered cube
/// (generated once per process).
const std::string& frame_file(int size) {
  static std::string files[3];
  std::string& path = files[size];
  if (!path.empty()) return path;
  if (size == 0 && std::getenv("TAIT_BENCH_FRAME")) return path = std::getenv("TAIT_BENCH_FRAME");
  const char* names[3] = {"/frame_130k.vdb", "/frame_1M.vdb", "/cube_1M.vdb"};
  path = bench_dir() + names[size];
  const cache::ParticleFrame f = size == 0   ? dam_break_frame(64, 48, 52)
                                 : size == 1 ? dam_break_frame(128, 96, 100)
                                             : cache::jittered_box(0.01, {100, 100, 100}, 0.25, 7);
  cache::write_frame(path, f);
  return path;
}

double peak_rss_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0; // Linux: KiB
}

/// Voxel of the jittered cube, spacings: the reference setting (splashsurf at the same).
constexpr double kCubeVoxel = 1.0;

void end_to_end(benchmark::State& state, reconstruct::Kernel kernel) {
  const int size = static_cast<int>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  const std::string& in = frame_file(size);
  const std::string out = bench_dir() + "/mesh_" + reconstruct::to_string(kernel) + ".glb";
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  reconstruct::ReconstructionSettings settings;
  settings.kernel = kernel;
  if (size == 2) settings.voxel_size = kCubeVoxel;
  if (const char* v = std::getenv("TAIT_BENCH_VOXEL")) settings.voxel_size = std::atof(v);
  std::size_t particles = 0, triangles = 0;
  reconstruct::PhaseTimings phases;
  reconstruct::FrameJob job;
  job.input = in;
  job.output = out;
  job.format = reconstruct::kDefaultMeshFormat;
  for (auto _ : state) {
    // What `tait reconstruct` does per frame: read the cache file, reconstruct, write the mesh.
    const reconstruct::FrameOutcome o = reconstruct::run_frame_job(job, settings);
    particles = o.particles;
    triangles = o.metrics.triangles;
    phases = o.seconds;
    state.counters["s_read"] = o.read_seconds;
    state.counters["s_write"] = o.write_seconds;
  }
  state.counters["particles"] = static_cast<double>(particles);
  state.counters["triangles"] = static_cast<double>(triangles);
  state.counters["particles_per_s"] = benchmark::Counter(
      static_cast<double>(particles), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_rss_MiB"] = peak_rss_mib();
  state.counters["s_aniso"] = phases.anisotropy;
  state.counters["s_field"] = phases.field;
  state.counters["s_mesh"] = phases.mesh;
  state.counters["s_attr"] = phases.attributes;
  state.counters["s_cleanup"] = phases.cleanup;
  state.counters["s_total"] = phases.total;
}

void BM_Iso(benchmark::State& state) {
  end_to_end(state, reconstruct::Kernel::iso);
}
void BM_Aniso(benchmark::State& state) {
  end_to_end(state, reconstruct::Kernel::aniso);
}

// Args: {set (0 = 130k dam break, 1 = 1M dam break, 2 = 1M jittered cube), threads}
BENCHMARK(BM_Iso)
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Args({2, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Aniso)
    ->Args({0, 1})
    ->Args({0, 2})
    ->Args({1, 1})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Args({2, 2})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

} // namespace

BENCHMARK_MAIN();
