// Surface reconstruction (docs/reconstruction.md): one frame of particles -> colour
// field c(x) = sum_j (m_j / rho_j) W(x - x_j) in a sparse OpenVDB grid (isotropic kernel, or the
// anisotropic kernels of Yu & Turk 2010) -> the c = 1/2 isosurface (openvdb::tools::volumeToMesh)
// -> an outward-oriented, closed, manifold triangle mesh with vertex normals from grad c and
// per-vertex velocity.
//
// The settings and their defaults are in tait/reconstruct/settings.h.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tait/cache/frame.h"
#include "tait/reconstruct/mesh.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct {

/// Wall-clock seconds per phase of reconstruct_surface.
struct PhaseTimings {
  double neighbours = 0.0; ///< spatial sort of the particles
  double anisotropy = 0.0; ///< smoothing, covariance, SVD (aniso only)
  double field = 0.0;      ///< colour-field rasterisation
  double mesh = 0.0;       ///< volumeToMesh and triangulation
  double attributes = 0.0; ///< normals and velocities at the vertices
  double cleanup = 0.0;    ///< clean-up, optional smoothing and decimation
  double total = 0.0;
};

/// Result of reconstructing one frame.
struct SurfaceResult {
  TriangleMesh mesh;
  MeshMetrics metrics;
  PhaseTimings seconds;
  std::size_t particles = 0;
  std::size_t active_voxels = 0;
  double voxel_size = 0.0;               ///< m, the voxel used (after any thin-feature refinement)
  std::size_t anisotropic_particles = 0; ///< particles with >= N_eps neighbours (aniso only)
  /// Thin features (aniso with thin_features = refine): particles holding a thin sheet or
  /// filament, the thinnest c >= 1/2 band across one (spacings, 0 = none) and the refinement
  /// factor of the voxel it asked for (voxel_size = effective_voxel_size / refinement).
  std::size_t thin_feature_particles = 0;
  double thinnest_band = 0.0;
  int refinement = 1;
  std::vector<std::string> warnings; ///< e.g. "empty mesh: c never reaches 1/2"
};

/// Reconstructs the c = 1/2 surface of one frame. Deterministic: the same frame and settings give
/// the same mesh, bit for bit, with any number of TBB threads. Throws tait::InputError for bad
/// settings (unknown kernel, non-positive spacing) or non-finite particle data.
SurfaceResult reconstruct_surface(const tait::cache::ParticleFrame& frame,
                                  const ReconstructionSettings& settings);

} // namespace tait::reconstruct
