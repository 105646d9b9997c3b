// run_simulation: frames at exact frame times, one record per frame (run_report.cpp writes
// run.json, checkpoint_file.cpp the checkpoint files).
#include "tait/sim/run.h"

#include <algorithm>

#include "tait/errors.h"
#include "tait/timing.h"

namespace tait::sim {

RunResult run_simulation(const Scene& scene, const RunSettings& settings) {
  const auto run_start = Clock::now();
  auto frame_start = run_start;
  Solver solver(scene);
  if (settings.on_warning) {
    solver.set_warning_handler(settings.on_warning);
    for (const std::string& w : solver.setup_warnings())
      settings.on_warning(w);
  }

  RunResult result;
  result.effects = scene.effects.names();
  result.fluid_particles = solver.fluid_count();
  result.boundary_particles = solver.boundary_count();
  result.particle_mass = solver.particle_mass();
  result.stiffness = scene.material.stiffness;
  result.speed_of_sound = solver.speed_of_sound();
  result.pressure_solver = solver.pressure_solver();
  result.surface_tension_sigma = solver.surface_tension_sigma();
  result.surface_tension_coefficient = solver.surface_tension_coefficient();
  result.memory_bytes = solver.memory_bytes();
  if (settings.on_start) settings.on_start(result);

  int frames = scene.time.frame_count();
  if (settings.max_frames > 0) frames = std::min(frames, settings.max_frames);
  int first = 0;
  if (settings.resume.frame >= 0) {
    solver.restore(settings.resume.state);
    result.frames = settings.resume.records;
    first = settings.resume.frame + 1;
  }
  cache::ParticleFrame frame;
  std::uint64_t probe_samples = result.frames.empty() ? 0 : result.frames.back().probe_samples;
  std::vector<ProbeSample> samples;
  for (int f = first; f < frames; ++f) {
    FrameRecord record;
    record.frame = f;
    samples.clear();
    // Frame times are computed from the index, never accumulated, so they land exactly.
    const double target = f / scene.time.fps;
    if (f > 0) {
      const AdvanceReport report = solver.advance_to(target);
      record.steps = report.steps;
      record.dt_min = report.dt_min;
      record.dt_max = report.dt_max;
      record.dt_floor_hits = report.dt_floor_hits;
      const double steps = report.steps > 0 ? double(report.steps) : 1.0;
      record.density_iterations_mean = double(report.density_iterations) / steps;
      record.density_iterations_max = report.density_iterations_max;
      record.divergence_iterations_mean = double(report.divergence_iterations) / steps;
      record.divergence_iterations_max = report.divergence_iterations_max;
      record.solver_density_error = report.solver_density_error_max;
      record.iteration_cap_hits = report.iteration_cap_hits;
      record.peak_speed = report.peak_speed;
      record.peak_density_error = report.peak_density_error;
      samples = report.probe_samples;
      const auto most = std::max_element(report.limits.begin(), report.limits.end());
      record.dt_limit = step_limit_name(static_cast<StepLimit>(most - report.limits.begin()));
    }
    record.time = solver.time();
    record.stats = solver.stats();
    if (f == 0) {
      record.peak_speed = record.stats.max_speed;
      record.peak_density_error = record.stats.density_error_max;
      samples = solver.start_probes();
    }
    probe_samples += samples.size();
    record.probe_samples = probe_samples;
    record.wall_clamps = solver.counters().wall_clamps;
    record.removed = solver.counters().removed;
    record.emitted = solver.counters().emitted;
    record.wall_seconds = seconds_since(frame_start);
    solver.fill_frame(frame, f);
    if (settings.on_probe_samples && !scene.probes.empty())
      settings.on_probe_samples(samples, record);
    if (settings.on_frame) settings.on_frame(frame, record);
    result.frames.push_back(record);
    if (settings.on_checkpoint) settings.on_checkpoint(record, solver.checkpoint(), result.frames);
    frame_start = Clock::now();
    if (f + 1 < frames && settings.stop_after && settings.stop_after(record)) {
      result.finished = false;
      break;
    }
  }
  result.counters = solver.counters();
  result.wall_seconds = seconds_since(run_start);
  return result;
}

} // namespace tait::sim
