// tait simulate SCENE.json -o OUT [--threads N] [--frames N] [--resume] [--time-budget S] [--quiet]
// Runs the WCSPH solver (tait_sim) and writes OUT/cache/frame_%05d.vdb for every frame plus
// OUT/cache/run.json (docs/architecture.md, "The contracts").
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common.h"
#include "stages.h"

#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/reconstruct/settings.h"
#include "tait/sim/run.h"
#include "tait/sim/scene.h"

namespace tait::cli {

namespace {

struct SimulateOptions {
  std::string scene;
  std::string out;
  int frames = 0;
  bool resume = false;
  double time_budget = 0.0; // seconds; 0 = none
  CommonOptions common;
};

int run_simulate(const SimulateOptions& options) {
  const sim::Scene scene = sim::load_scene(options.scene);
  // The reconstruction block is checked here too: a scene is found wrong before it runs.
  reconstruct::parse_meshing_settings(scene.reconstruction, options.scene);
  if (options.frames < 0) throw InputError("--frames: must not be negative");
  if (!std::isfinite(options.time_budget) || options.time_budget < 0)
    throw InputError("--time-budget: must be a number of seconds, not negative");
  const auto threads_guard = limit_threads(options.common);
  const int threads = active_threads();
  Progress progress("simulate " + scene.name,
                    static_cast<std::size_t>(frames_to_simulate(scene, options.frames)),
                    options.common.quiet);
  const sim::RunResult result =
      simulate_to_cache(scene, options.out, options.frames, options.common, progress, {},
                        options.resume, options.time_budget);

  std::ostringstream extra;
  std::uint64_t steps = 0;
  double particle_steps = 0; // with the count at each frame's end (open faces remove some)
  for (const sim::FrameRecord& r : result.frames) {
    steps += r.steps;
    particle_steps += double(r.steps) * double(r.stats.particles);
  }
  const std::string cache_dir = (std::filesystem::path(options.out) / "cache").string();
  extra << result.fluid_particles << " fluid + " << result.boundary_particles
        << " boundary particles, " << steps << " steps, "
        << (result.wall_seconds > 0 ? particle_steps / result.wall_seconds / 1e6 : 0.0)
        << " M particle-steps/s, " << threads << " threads -> " << cache_dir;
  progress.finish(extra.str());
  std::cout << cache_dir << "\n";
  if (!result.finished) {
    if (!options.common.quiet)
      std::cerr << "tait: simulate: stopped after frame " << result.frames.back().frame
                << " for the time budget; continue with --resume\n";
    return kExitNotFinished;
  }
  return 0;
}

} // namespace

Command add_simulate_command(CLI::App& root) {
  auto options = std::make_shared<SimulateOptions>();
  auto* app = root.add_subcommand(
      "simulate", "Run the SPH solver on a scene; writes OUT/cache/frame_%05d.vdb and run.json");
  app->add_option("scene", options->scene, "scene file (JSON, see docs/scene-format.md)")
      ->required();
  app->add_option("-o,--output", options->out, "output folder (the cache goes to OUT/cache)")
      ->required();
  app->add_option("--frames", options->frames,
                  "stop after N frames (frame 0 is the initial state); default all")
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--resume", options->resume,
                "continue a killed run from OUT/cache/checkpoint.tait (after its last whole "
                "frame); the caches come out bit-identical to an uninterrupted run");
  app->add_option("--time-budget", options->time_budget,
                  "seconds: stop cleanly at the last frame boundary that fits (checkpoint "
                  "written, exit status 75: not finished, resume me with --resume)");
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_simulate(*options); }};
}

} // namespace tait::cli
