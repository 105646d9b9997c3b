// The baseline users would otherwise pick: OpenVDB's own particle surfacer
// (openvdb::tools::ParticlesToLevelSet, as `vdb_tool -points2ls` and Houdini's "VDB from
// Particles" use it: a union of spheres as a narrow-band level set) meshed with volumeToMesh.
#pragma once

#include "tait/cache/frame.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {

/// Settings of the OpenVDB baseline; lengths in particle spacings, as ReconstructionSettings.
struct OpenVdbSurfacerSettings {
  /// Particle spacing dx, m; 0 takes the frame's metadata.
  double particle_spacing = 0.0;
  /// Voxel edge, in spacings (compare uses the same voxel size for every method).
  double voxel_size = 0.5;
  /// Sphere radius, in spacings. 1 dx, the usual "radius = spacing" of VDB from Particles: a
  /// union of smaller spheres leaves a void at every lattice cube centre (0.87 dx from the
  /// nearest particle), and larger ones inflate the surface further.
  double radius = 1.0;
  /// Narrow-band half width, voxels (OpenVDB's LEVEL_SET_HALF_WIDTH is 3).
  double half_width = 3.0;
};

/// Union-of-spheres surface of one frame: mesh with outward faces and normals from the level
/// set's gradient, metrics and timings (in SurfaceResult's fields; anisotropy time is 0).
SurfaceResult reconstruct_openvdb_surfacer(const tait::cache::ParticleFrame& frame,
                                           const OpenVdbSurfacerSettings& settings);

} // namespace tait::reconstruct
