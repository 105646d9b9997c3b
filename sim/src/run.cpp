// run_simulation: frames at exact frame times, one record per frame, and the run.json document.
#include "tait/sim/run.h"

#include <algorithm>
#include <chrono>
#include <fstream>

#include "tait/cache/atomic_file.h"
#include "tait/errors.h"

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
  for (int f = first; f < frames; ++f) {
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
    record.removed = solver.counters().removed;
    record.emitted = solver.counters().emitted;
    record.wall_seconds = seconds_since(frame_start);
    solver.fill_frame(frame, f);
    if (settings.on_frame) settings.on_frame(frame, record);
    result.frames.push_back(record);
    if (settings.on_checkpoint) settings.on_checkpoint(record, solver.checkpoint(), result.frames);
    frame_start = std::chrono::steady_clock::now();
  }
  result.counters = solver.counters();
  result.wall_seconds = seconds_since(run_start);
  return result;
}

nlohmann::json frame_record_json(const FrameRecord& r) {
  nlohmann::json f;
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
  f["momentum"] = r.stats.momentum;
  f["escaped"] = r.stats.escaped;
  f["particles"] = r.stats.particles;
  f["removed"] = r.removed;
  f["emitted"] = r.emitted;
  f["wall_clamps"] = r.wall_clamps;
  f["wall_seconds"] = r.wall_seconds;
  return f;
}

FrameRecord frame_record_from_json(const nlohmann::json& f) {
  FrameRecord r;
  r.frame = f.at("frame").get<int>();
  r.time = f.at("time").get<double>();
  r.stats.time = r.time;
  r.steps = f.at("steps").get<std::uint64_t>();
  r.dt_min = f.at("dt_min").get<double>();
  r.dt_max = f.at("dt_max").get<double>();
  r.dt_limit = f.at("dt_limit").get<std::string>();
  r.dt_floor_hits = f.at("dt_floor_hits").get<std::uint64_t>();
  r.stats.density_error_mean = f.at("density_error_mean").get<double>();
  r.stats.density_error_max = f.at("density_error_max").get<double>();
  r.stats.density_ratio_min = f.at("density_ratio_min").get<double>();
  r.stats.max_speed = f.at("max_speed").get<double>();
  r.stats.kinetic_energy = f.at("kinetic_energy").get<double>();
  r.stats.potential_energy = f.at("potential_energy").get<double>();
  r.stats.momentum = f.at("momentum").get<std::array<double, 3>>();
  r.stats.escaped = f.at("escaped").get<std::size_t>();
  r.stats.particles = f.at("particles").get<std::size_t>();
  r.removed = f.at("removed").get<std::uint64_t>();
  r.emitted = f.at("emitted").get<std::uint64_t>();
  r.wall_clamps = f.at("wall_clamps").get<std::uint64_t>();
  r.wall_seconds = f.at("wall_seconds").get<double>();
  return r;
}

namespace {
// First line of a checkpoint file; the state bytes follow the newline.
constexpr const char* kCheckpointFormat = "tait-checkpoint-2";
} // namespace

void write_checkpoint_file(const std::string& path, const FrameRecord& record,
                           const std::vector<char>& state,
                           const std::vector<FrameRecord>& records) {
  nlohmann::json header;
  header["format"] = kCheckpointFormat;
  header["frame"] = record.frame;
  header["time"] = record.time;
  header["state_bytes"] = state.size();
  nlohmann::json list = nlohmann::json::array();
  for (const FrameRecord& r : records)
    list.push_back(frame_record_json(r));
  header["records"] = list;
  std::string contents = header.dump();
  contents += '\n';
  contents.append(state.begin(), state.end());
  write_file_atomically(path, contents);
}

ResumePoint read_checkpoint_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the checkpoint");
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": empty checkpoint");
  ResumePoint point;
  try {
    const nlohmann::json header = nlohmann::json::parse(line);
    if (header.at("format").get<std::string>() != kCheckpointFormat)
      throw InputError(path + ": format: not " + std::string(kCheckpointFormat));
    point.frame = header.at("frame").get<int>();
    const std::size_t bytes = header.at("state_bytes").get<std::size_t>();
    for (const nlohmann::json& r : header.at("records"))
      point.records.push_back(frame_record_from_json(r));
    if (point.records.size() != static_cast<std::size_t>(point.frame) + 1)
      throw InputError(path + ": records: " + std::to_string(point.records.size()) +
                       " records for frame " + std::to_string(point.frame));
    point.state.resize(bytes);
    in.read(point.state.data(), static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(in.gcount()) != bytes || in.peek() != EOF)
      throw InputError(path + ": state: truncated or oversized checkpoint");
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": header: " + e.what());
  }
  return point;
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
  doc["stiffness"] = result.stiffness;
  doc["stiffness_source"] = scene.material.stiffness_source;
  doc["speed_of_sound"] = result.speed_of_sound;
  doc["surface_tension_sigma"] = result.surface_tension_sigma;
  doc["surface_tension_coefficient"] = result.surface_tension_coefficient;
  doc["memory_bytes"] = result.memory_bytes;
  json counters;
  counters["steps"] = result.counters.steps;
  counters["density_pairs"] = result.counters.density_pairs;
  counters["wall_clamps"] = result.counters.wall_clamps;
  counters["particles_removed"] = result.counters.removed;
  counters["particles_emitted"] = result.counters.emitted;
  counters["relaxation_steps"] = result.counters.relaxation_steps;
  json evaluations = json::object();
  for (Effect e : all_effects())
    evaluations[effect_name(e)] = result.counters.evaluations[effect_index(e)];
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
  return doc;
}

} // namespace tait::sim
