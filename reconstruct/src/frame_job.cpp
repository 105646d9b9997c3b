#include "tait/reconstruct/frame_job.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>

#include "tait/cache/frame.h"
#include "tait/cache/point_files.h"
#include "tait/errors.h"
#include "tait/timing.h"

namespace tait::reconstruct {
namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

} // namespace

bool is_point_file(const std::string& path) {
  const std::string ext = lower_extension(path);
  return ext == ".ply" || ext == ".vtk" || ext == ".xyz";
}

bool output_is_current(const FrameJob& job) {
  std::error_code ec;
  const auto out_time = std::filesystem::last_write_time(job.output, ec);
  if (ec) return false;
  const auto in_time = std::filesystem::last_write_time(job.input, ec);
  if (ec) return false;
  if (out_time < in_time) return false;
  if (!job.field_output.empty()) {
    const auto field_time = std::filesystem::last_write_time(job.field_output, ec);
    if (ec || field_time < in_time) return false;
  }
  return true;
}

cache::ParticleFrame load_particles(const std::string& input, const PointFileDefaults& defaults) {
  if (!is_point_file(input)) return cache::read_frame(input);
  cache::ParticleFrame frame = cache::read_point_file(input);
  if (defaults.particle_spacing > 0.0) frame.meta.particle_spacing = defaults.particle_spacing;
  if (defaults.rest_density > 0.0) frame.meta.rest_density = defaults.rest_density;
  if (!(frame.meta.particle_spacing > 0.0))
    throw InputError(input + ": the point file carries no particle spacing; give "
                             "--particle-spacing");
  if (frame.meta.rest_density > 0.0 && !(frame.meta.particle_mass > 0.0)) {
    const double dx = frame.meta.particle_spacing;
    frame.meta.particle_mass = frame.meta.rest_density * dx * dx * dx;
  }
  return frame;
}

FrameOutcome mesh_particles(const FrameJob& job, const cache::ParticleFrame& frame,
                            const ReconstructionSettings& settings, double read_seconds) {
  const auto start = Clock::now();
  FrameOutcome outcome;
  outcome.job = job;
  outcome.read_seconds = read_seconds;
  outcome.particles = frame.size();

  ReconstructionSettings s = settings;
  s.field_path = job.field_output;
  // Only PLY and GLB (attribute _VELOCITY) can carry velocity; skip its cost for the others.
  s.velocity =
      settings.velocity && (job.format == MeshFormat::ply || job.format == MeshFormat::glb);
  SurfaceResult result;
  try {
    result = reconstruct_surface(frame, s);
  } catch (const InputError& e) {
    throw InputError(job.input + ": " + e.what());
  }
  const auto t = Clock::now();
  export_mesh(job.output, result.mesh, job.format);
  outcome.write_seconds = seconds_since(t);

  outcome.active_voxels = result.active_voxels;
  outcome.voxel_size = result.voxel_size;
  outcome.refinement = result.refinement;
  outcome.thin_feature_particles = result.thin_feature_particles;
  outcome.thinnest_band = result.thinnest_band;
  outcome.metrics = result.metrics;
  outcome.seconds = result.seconds;
  outcome.warnings = result.warnings;
  outcome.wall_seconds = read_seconds + seconds_since(start);
  return outcome;
}

FrameOutcome run_frame_job(const FrameJob& job, const ReconstructionSettings& settings,
                           const PointFileDefaults& defaults) {
  const auto t = Clock::now();
  const cache::ParticleFrame frame = load_particles(job.input, defaults);
  return mesh_particles(job, frame, settings, seconds_since(t));
}

} // namespace tait::reconstruct
