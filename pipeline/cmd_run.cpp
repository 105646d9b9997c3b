// tait run SCENE.json -o OUT: simulate, and mesh each finished frame as the scene's
// "reconstruction" block says while the solver computes the next ones. Writes the cache and
// run.json of `tait simulate` and the meshes and report.json of `tait reconstruct`.
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <thread>

#include "common.h"
#include "stages.h"
#include "tait/errors.h"
#include "tait/reconstruct/export.h"
#include "tait/reconstruct/settings.h"

namespace tait::cli {
namespace {

namespace fs = std::filesystem;

struct RunOptions {
  CommonOptions common;
  std::string scene;
  std::string out;
  int frames = 0;
  std::string kernel; // overrides the scene's reconstruction block when set
  std::string format;
};

// Frames the solver has published and the mesher has not taken yet.
class JobQueue {
public:
  void push(reconstruct::FrameJob job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      jobs_.push_back(std::move(job));
    }
    ready_.notify_one();
  }
  void close() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
    }
    ready_.notify_one();
  }
  /// The next job; false once closed and empty.
  bool pop(reconstruct::FrameJob& job) {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return closed_ || !jobs_.empty(); });
    if (jobs_.empty()) return false;
    job = std::move(jobs_.front());
    jobs_.pop_front();
    return true;
  }

private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<reconstruct::FrameJob> jobs_;
  bool closed_ = false;
};

int run_run(const RunOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const sim::Scene scene = sim::load_scene(options.scene);
  if (options.frames < 0) throw InputError("--frames: must not be negative");
  const auto threads_guard = limit_threads(options.common);
  const int threads = active_threads();

  // The library's defaults, overridden by the scene's block (every field of it), then by the
  // command line.
  const reconstruct::MeshingSettings meshing =
      reconstruct::parse_meshing_settings(scene.reconstruction, options.scene);
  reconstruct::ReconstructionSettings settings = meshing.surface;
  if (!options.kernel.empty())
    settings.kernel = reconstruct::parse_kernel(options.kernel, "--kernel");
  reconstruct::validate_settings(settings);
  const reconstruct::MeshFormat format =
      options.format.empty() ? meshing.format : reconstruct::parse_mesh_format(options.format);
  const fs::path mesh_dir = fs::path(options.out) / "mesh";
  std::error_code ec;
  fs::create_directories(mesh_dir, ec);
  if (ec) throw RunError(mesh_dir.string() + ": cannot create the output folder: " + ec.message());

  const int total = frames_to_simulate(scene, options.frames);
  Progress progress("run " + scene.name, 2 * static_cast<std::size_t>(total), options.common.quiet);

  // The mesher: one thread taking published frames in order; its TBB work shares the cores
  // with the solver's.
  JobQueue queue;
  std::vector<reconstruct::FrameOutcome> outcomes;
  std::exception_ptr mesh_failure;
  std::thread mesher([&] {
    reconstruct::FrameJob job;
    while (queue.pop(job)) {
      if (mesh_failure) continue; // drain; the failure is reported after the solver stops
      try {
        outcomes.push_back(reconstruct::run_frame_job(job, settings));
        progress.phase("meshed frame " + std::to_string(job.frame));
        progress.advance();
      } catch (...) {
        mesh_failure = std::current_exception();
      }
    }
  });

  sim::RunResult result;
  try {
    result = simulate_to_cache(
        scene, options.out, options.frames, options.common, progress,
        [&](int frame, const std::string& path) {
          reconstruct::FrameJob job;
          job.frame = frame;
          job.input = path;
          char name[32];
          std::snprintf(name, sizeof name, "frame_%05d.", frame);
          job.output = (mesh_dir / (name + reconstruct::mesh_format_extension(format))).string();
          job.format = format;
          queue.push(job);
        });
  } catch (...) {
    queue.close();
    mesher.join();
    throw;
  }
  queue.close();
  mesher.join();
  if (mesh_failure) std::rethrow_exception(mesh_failure);

  const double wall = seconds_since(start);
  write_json_atomically(
      (mesh_dir / "report.json").string(),
      mesh_report(settings, format, threads, wall, scene.particle_spacing, outcomes));
  std::size_t triangles = 0;
  for (const auto& o : outcomes)
    triangles += o.metrics.triangles;
  progress.finish(std::to_string(result.frames.size()) + " frames, " +
                  std::to_string(result.fluid_particles) + " particles, " +
                  std::to_string(triangles) + " triangles, " +
                  reconstruct::to_string(settings.kernel) + " kernel");
  std::cout << (fs::path(options.out) / "cache").string() << "\n" << mesh_dir.string() << "\n";
  return 0;
}

} // namespace

Command add_run_command(CLI::App& root) {
  auto options = std::make_shared<RunOptions>();
  auto* app = root.add_subcommand(
      "run", "Simulate a scene and mesh every frame as its reconstruction block says");
  app->add_option("scene", options->scene, "scene file (JSON, see docs/scene-format.md)")
      ->required();
  app->add_option("-o,--output", options->out, "output folder (OUT/cache and OUT/mesh)")
      ->required();
  app->add_option("--frames", options->frames, "stop after N frames (frame 0 is the initial state)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--kernel", options->kernel, "aniso or iso (default: the scene's)")
      ->check(CLI::IsMember(reconstruct::names(reconstruct::Kernel{})));
  app->add_option("--format", options->format, "glb, ply, obj or stl (default: the scene's)")
      ->check(CLI::IsMember(reconstruct::names(reconstruct::MeshFormat{})));
  add_common_options(app, options->common);
  return {app, [options]() { return run_run(*options); }};
}

} // namespace tait::cli
