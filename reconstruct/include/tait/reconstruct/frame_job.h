// One unit of batch work: read one input (cache frame or point file), reconstruct it, write the
// mesh (and optionally the colour field) atomically. Self-contained and thread-safe, so a
// scheduler can keep several frames in flight (issue 5) and resume by skipping finished ones.
#pragma once

#include <string>
#include <vector>

#include "tait/cache/frame.h"
#include "tait/reconstruct/export.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {

/// What the frame's input is and where its outputs go.
struct FrameJob {
  int frame = 0;            ///< frame index (for a point file: 0)
  std::string input;        ///< cache frame (.vdb) or point file (.ply, .vtk, .xyz)
  std::string output;       ///< mesh file
  std::string field_output; ///< colour-field .vdb; empty = none
  MeshFormat format = kDefaultMeshFormat;
};

/// Metadata a point file does not carry, from the command line.
struct PointFileDefaults {
  double particle_spacing = 0.0; ///< m; required for point files
  double rest_density = 0.0;     ///< kg/m^3; 0 = unknown (volumes become dx^3)
};

/// Outcome of one job (the per-frame entry of report.json).
struct FrameOutcome {
  FrameJob job;
  bool skipped = false; ///< output newer than input: not redone
  std::size_t particles = 0;
  std::size_t active_voxels = 0;
  double voxel_size = 0.0;                ///< m, the voxel used (after thin-feature refinement)
  int refinement = 1;                     ///< see SurfaceResult
  std::size_t thin_feature_particles = 0; ///< see SurfaceResult
  double thinnest_band = 0.0;             ///< spacings; see SurfaceResult
  MeshMetrics metrics;
  PhaseTimings seconds; ///< reconstruct_surface's phases
  double read_seconds = 0.0;
  double write_seconds = 0.0;
  double wall_seconds = 0.0;
  std::vector<std::string> warnings;
};

/// True when `job.output` (and `job.field_output`, if asked for) exists and is not older than
/// `job.input` (the resume rule; settings are not compared: --force redoes a frame).
bool output_is_current(const FrameJob& job);

/// Reads the particles of a job's input: a cache frame, or a point file completed with
/// `defaults` (spacing required; mass from the rest density). Throws InputError naming the file.
cache::ParticleFrame load_particles(const std::string& input, const PointFileDefaults& defaults);

/// Reconstructs already-read particles and writes the job's mesh (and field); what
/// run_frame_job does after reading. `read_seconds` is recorded in the outcome.
FrameOutcome mesh_particles(const FrameJob& job, const cache::ParticleFrame& frame,
                            const ReconstructionSettings& settings, double read_seconds = 0.0);

/// Reads, reconstructs and writes one frame. Point files (by extension) get `defaults`;
/// `settings.field_path` is replaced by job.field_output. Throws InputError (naming the input)
/// for bad input, RunError for write failures.
FrameOutcome run_frame_job(const FrameJob& job, const ReconstructionSettings& settings,
                           const PointFileDefaults& defaults = {});

/// True for the point-file extensions read_point_file accepts (.ply, .vtk, .xyz).
bool is_point_file(const std::string& path);

} // namespace tait::reconstruct
