// The particle cache that joins the solver and the reconstruction (docs/architecture.md, "The
// contracts"): one OpenVDB PointDataGrid file per frame, named `particles`, with attributes
// P (m), v (m/s), rho (kg/m^3), p (Pa) and id, plus metadata describing the run.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "tait/errors.h"

namespace tait::cache {

using Vec3d = std::array<double, 3>;
using Vec3f = std::array<float, 3>;

/// Version of the on-disk layout; bumped whenever an attribute or metadata key changes meaning.
inline constexpr int kFormatVersion = 1;
/// Value of the `tait_format` metadata key: tells a tait cache from any other VDB file.
inline constexpr const char* kFormatMagic = "tait-particle-cache";
/// Name of the PointDataGrid inside each frame file.
inline constexpr const char* kGridName = "particles";

/// Metadata stored on the grid of every frame.
struct FrameMetadata {
  int format_version = kFormatVersion;
  int frame = 0;                 ///< frame index (frame 0 is the initial state)
  double time = 0.0;             ///< simulated time of the frame, s
  double particle_mass = 0.0;    ///< mass of every fluid particle, kg
  double rest_density = 0.0;     ///< rho0, kg/m^3
  double particle_spacing = 0.0; ///< initial lattice spacing, m
  double support_radius = 0.0;   ///< kernel support radius, m
  std::string kernel;            ///< kernel name, e.g. "cubic_spline"
  std::string scene_name;        ///< the scene's "name"
  std::string scene_hash;        ///< hex digest of the scene file's contents
};

/// One frame of fluid particles as structure of arrays, ordered by id.
struct ParticleFrame {
  FrameMetadata meta;
  std::vector<Vec3d> position;  ///< m (world, Y-up)
  std::vector<Vec3f> velocity;  ///< m/s
  std::vector<float> density;   ///< kg/m^3
  std::vector<float> pressure;  ///< Pa
  std::vector<std::int32_t> id; ///< stable particle id

  std::size_t size() const { return position.size(); }
  /// Resizes every attribute array to n.
  void resize(std::size_t n);
  /// Throws InputError (prefixed by `where`) unless position and id have the same length and
  /// velocity, density and pressure are each either empty (absent) or of that length too.
  void check_consistent(const std::string& where) const;
};

/// How a frame is written.
struct WriteSettings {
  /// Voxel size of the point grid, m; 0 chooses kVoxelsPerSpacing * particle_spacing.
  double voxel_size = 0.0;
  /// Test hook: called with the temporary file's path after it is complete and before the
  /// rename that publishes it. Throwing from it (or killing the process) must leave no frame.
  std::function<void(const std::string& temporary_path)> before_rename;
};

/// Point-grid voxel size in particle spacings. Two spacings put about 8 particles in an interior
/// voxel, OpenVDB's recommended density for point grids (few, well-filled leaves; cheap index
/// arrays), while positions are stored as float offsets within the voxel, so precision is
/// about 2 * 6e-8 spacings regardless of the distance from the origin.
inline constexpr double kVoxelsPerSpacing = 2.0;

/// Writes a frame atomically (temporary file in the same folder, then rename).
/// Throws RunError on I/O failure, InputError for inconsistent arrays or non-finite values;
/// never leaves a partial `path` behind.
void write_frame(const std::string& path, const ParticleFrame& frame,
                 const WriteSettings& settings = {});

/// Reads a frame written by write_frame. Throws InputError naming the file and the fault for a
/// missing or truncated file, a file that is not a tait cache, a missing or mistyped attribute,
/// or a non-finite value.
ParticleFrame read_frame(const std::string& path);

/// Reads only the metadata and the particle count (no attribute data).
std::pair<FrameMetadata, std::size_t> read_frame_header(const std::string& path);

/// `frame_%05d.vdb`
std::string frame_file_name(int frame);

/// The frame files of a cache folder, sorted by frame index: (index, path).
std::vector<std::pair<int, std::string>> list_frames(const std::string& directory);

} // namespace tait::cache
