// The run report: run.json (docs/pipeline.md lists its keys) and its per-frame records, whose
// fields are listed once (frame_record_fields) for the writer and the reader of checkpoints.
#include "tait/sim/run.h"

#include <type_traits>

namespace tait::sim {

namespace {

// Every field of a frame record with its run.json key, in one list: visit(key, member).
template <class Record, class Visit> void frame_record_fields(Record& r, Visit&& visit) {
  visit("frame", r.frame);
  visit("time", r.time);
  visit("steps", r.steps);
  visit("dt_min", r.dt_min);
  visit("dt_max", r.dt_max);
  visit("dt_limit", r.dt_limit);
  visit("dt_floor_hits", r.dt_floor_hits);
  visit("density_error_mean", r.stats.density_error_mean);
  visit("density_error_max", r.stats.density_error_max);
  visit("density_ratio_min", r.stats.density_ratio_min);
  visit("max_speed", r.stats.max_speed);
  visit("peak_speed", r.peak_speed);
  visit("peak_density_error", r.peak_density_error);
  visit("kinetic_energy", r.stats.kinetic_energy);
  visit("potential_energy", r.stats.potential_energy);
  visit("momentum", r.stats.momentum);
  visit("escaped", r.stats.escaped);
  visit("particles", r.stats.particles);
  visit("removed", r.removed);
  visit("emitted", r.emitted);
  visit("wall_clamps", r.wall_clamps);
  visit("density_iterations_mean", r.density_iterations_mean);
  visit("density_iterations_max", r.density_iterations_max);
  visit("divergence_iterations_mean", r.divergence_iterations_mean);
  visit("divergence_iterations_max", r.divergence_iterations_max);
  visit("solver_density_error", r.solver_density_error);
  visit("iteration_cap_hits", r.iteration_cap_hits);
  visit("wall_seconds", r.wall_seconds);
  visit("probe_samples", r.probe_samples);
}

} // namespace

nlohmann::json frame_record_json(const FrameRecord& r) {
  nlohmann::json f;
  frame_record_fields(r, [&](const char* key, const auto& value) { f[key] = value; });
  return f;
}

FrameRecord frame_record_from_json(const nlohmann::json& f) {
  FrameRecord r;
  frame_record_fields(r, [&](const char* key, auto& value) {
    value = f.at(key).get<std::decay_t<decltype(value)>>();
  });
  r.stats.time = r.time;
  return r;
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
  // Openings: which faces are open, how many particles left through them, how many are left.
  json open = json::array();
  for (int f = 0; f < kFaceCount; ++f)
    if (scene.open_faces[f]) open.push_back(face_name(f));
  doc["open_faces"] = open;
  std::vector<std::string> slip;
  for (int f = 0; f < kFaceCount; ++f)
    if (scene.slip_faces[f]) slip.push_back(face_name(f));
  doc["slip_faces"] = slip;
  doc["particles_removed"] = result.counters.removed;
  doc["particles_emitted"] = result.counters.emitted;
  doc["fluid_particles_at_end"] =
      result.frames.empty() ? result.fluid_particles : result.frames.back().stats.particles;
  doc["threads"] = threads;
  doc["wall_seconds"] = result.wall_seconds;
  doc["particle_mass"] = result.particle_mass;
  doc["particle_spacing"] = scene.particle_spacing;
  doc["support_radius"] = scene.support_radius();
  doc["kernel"] = scene.solver.kernel == KernelFamily::muller ? "muller" : "cubic_spline";
  doc["pressure_force"] =
      scene.solver.pressure_form == PressureForm::average ? "average" : "density_weighted";
  doc["precision"] = scene.solver.precision == Precision::double_precision ? "double" : "float";
  doc["pressure_solver"] = pressure_solver_name(scene.solver.pressure_solver);
  if (scene.solver.pressure_solver == PressureSolverKind::dfsph) {
    doc["density_tolerance"] = scene.solver.density_tolerance;
    doc["divergence_tolerance"] = scene.solver.divergence_tolerance;
  }
  doc["stiffness"] = result.stiffness;
  doc["stiffness_source"] = scene.material.stiffness_source;
  doc["speed_of_sound"] = result.speed_of_sound;
  doc["surface_tension_sigma"] = result.surface_tension_sigma;
  doc["surface_tension_coefficient"] = result.surface_tension_coefficient;
  doc["memory_bytes"] = result.memory_bytes;
  // The probes (scene "probes"): what each column of OUT/probes.csv measures.
  json probes = json::array();
  for (const ProbeSpec& probe : scene.probes) {
    json p{{"name", probe.name}, {"type", probe_type_name(probe.type)}};
    if (probe.type == ProbeSpec::Type::front)
      p["axis"] = std::string(1, char('x' + probe.axis));
    else
      p["at"] = probe.at;
    p["unit"] =
        probe.type == ProbeSpec::Type::pressure || probe.type == ProbeSpec::Type::wall_pressure
            ? "Pa"
            : "m";
    probes.push_back(p);
  }
  doc["probes"] = probes;
  doc["probe_rate"] = scene.probe_rate;
  doc["probe_file"] = scene.probes.empty() ? json() : json("../probes.csv");
  json counters;
  counters["steps"] = result.counters.steps;
  counters["density_pairs"] = result.counters.density_pairs;
  counters["wall_clamps"] = result.counters.wall_clamps;
  counters["particles_removed"] = result.counters.removed;
  counters["particles_emitted"] = result.counters.emitted;
  counters["relaxation_steps"] = result.counters.relaxation_steps;
  json evaluations = json::object();
  for (const EffectInfo& row : kEffectTable)
    evaluations[row.name] = result.counters.evaluations[effect_index(row.effect)];
  counters["evaluations"] = evaluations;
  doc["counters"] = counters;
  std::uint64_t total_steps = 0;
  json frames = json::array();
  for (const FrameRecord& r : result.frames) {
    total_steps += r.steps;
    frames.push_back(frame_record_json(r));
  }
  doc["steps"] = total_steps;
  doc["frames"] = frames;
  doc["finished"] = result.finished;
  return doc;
}

} // namespace tait::sim
