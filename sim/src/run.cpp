// run_simulation: frames at exact frame times, one record per frame, and the run.json document.
#include "tait/sim/run.h"

#include <algorithm>
#include <chrono>

namespace tait::sim {

namespace {
double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}
} // namespace

RunResult run_simulation(const Scene& scene, const RunSettings& settings) {
  const auto run_start = std::chrono::steady_clock::now();
  auto frame_start = run_start;
  Solver solver(scene);
  if (settings.on_warning) solver.set_warning_handler(settings.on_warning);

  RunResult result;
  result.effects = scene.effects.names();
  result.fluid_particles = solver.fluid_count();
  result.boundary_particles = solver.boundary_count();
  result.particle_mass = solver.particle_mass();
  result.stiffness = scene.material.stiffness;
  result.speed_of_sound = solver.speed_of_sound();
  result.memory_bytes = solver.memory_bytes();
  if (settings.on_start) settings.on_start(result);

  int frames = scene.time.frame_count();
  if (settings.max_frames > 0) frames = std::min(frames, settings.max_frames);
  cache::ParticleFrame frame;
  for (int f = 0; f < frames; ++f) {
    FrameRecord record;
    record.frame = f;
    // Frame times are computed from the index, never accumulated, so they land exactly.
    const double target = f / scene.time.fps;
    if (f > 0) {
      const AdvanceReport report = solver.advance_to(target);
      record.steps = report.steps;
      record.dt_min = report.dt_min;
      record.dt_max = report.dt_max;
      record.dt_floor_hits = report.dt_floor_hits;
      const auto most = std::max_element(report.limits.begin(), report.limits.end());
      record.dt_limit = step_limit_name(static_cast<StepLimit>(most - report.limits.begin()));
    }
    record.time = solver.time();
    record.stats = solver.stats();
    record.wall_clamps = solver.counters().wall_clamps;
    record.wall_seconds = seconds_since(frame_start);
    solver.fill_frame(frame, f);
    if (settings.on_frame) settings.on_frame(frame, record);
    result.frames.push_back(record);
    frame_start = std::chrono::steady_clock::now();
  }
  result.counters = solver.counters();
  result.wall_seconds = seconds_since(run_start);
  return result;
}

nlohmann::json run_report(const Scene& scene, const RunResult& result, int threads) {
  using nlohmann::json;
  json doc;
  doc["scene"] = scene.name;
  doc["scene_file"] = scene.source;
  doc["scene_hash"] = scene.hash;
  doc["effects"] = result.effects;
  doc["fluid_particles"] = result.fluid_particles;
  doc["boundary_particles"] = result.boundary_particles;
  doc["threads"] = threads;
  doc["wall_seconds"] = result.wall_seconds;
  doc["particle_mass"] = result.particle_mass;
  doc["particle_spacing"] = scene.particle_spacing;
  doc["support_radius"] = scene.support_radius();
  doc["kernel"] = scene.solver.kernel == KernelFamily::muller ? "muller" : "cubic_spline";
  doc["pressure_force"] =
      scene.solver.pressure_form == PressureForm::average ? "average" : "density_weighted";
  doc["precision"] =
      scene.solver.precision == Precision::double_precision ? "double" : "float";
  doc["stiffness"] = result.stiffness;
  doc["stiffness_source"] = scene.material.stiffness_source;
  doc["speed_of_sound"] = result.speed_of_sound;
  doc["memory_bytes"] = result.memory_bytes;
  json counters;
  counters["steps"] = result.counters.steps;
  counters["density_pairs"] = result.counters.density_pairs;
  counters["wall_clamps"] = result.counters.wall_clamps;
  json evaluations = json::object();
  for (Effect e : all_effects())
    evaluations[effect_name(e)] = result.counters.evaluations[effect_index(e)];
  counters["evaluations"] = evaluations;
  doc["counters"] = counters;
  std::uint64_t total_steps = 0;
  json frames = json::array();
  for (const FrameRecord& r : result.frames) {
    total_steps += r.steps;
    json f;
    f["frame"] = r.frame;
    f["time"] = r.time;
    f["steps"] = r.steps;
    f["dt_min"] = r.dt_min;
    f["dt_max"] = r.dt_max;
    f["dt_limit"] = r.dt_limit;
    f["dt_floor_hits"] = r.dt_floor_hits;
    f["density_error_mean"] = r.stats.density_error_mean;
    f["density_error_max"] = r.stats.density_error_max;
    f["density_ratio_min"] = r.stats.density_ratio_min;
    f["max_speed"] = r.stats.max_speed;
    f["kinetic_energy"] = r.stats.kinetic_energy;
    f["potential_energy"] = r.stats.potential_energy;
    f["escaped"] = r.stats.escaped;
    f["wall_clamps"] = r.wall_clamps;
    f["wall_seconds"] = r.wall_seconds;
    frames.push_back(f);
  }
  doc["steps"] = total_steps;
  doc["frames"] = frames;
  return doc;
}

} // namespace tait::sim
