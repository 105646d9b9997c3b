// Surface reconstruction (docs/reconstruction.md): one frame of particles -> colour
// field c(x) = sum_j (m_j / rho_j) W(x - x_j) in a sparse OpenVDB grid (isotropic kernel, or the
// anisotropic kernels of Yu & Turk 2010) -> the c = 1/2 isosurface (openvdb::tools::volumeToMesh)
// -> an outward-oriented, closed, manifold triangle mesh with vertex normals from grad c and
// per-vertex velocity.
//
// Every length in the settings is relative to the particle spacing dx, so a scene scaled by any
// factor gives the same mesh scaled by that factor.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tait/cache/frame.h"
#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct {

/// How a frame is turned into a surface. Defaults are justified in docs/reconstruction.md.
struct ReconstructionSettings {
  /// "iso" (radial kernel) or "aniso" (Yu & Turk 2010 ellipsoidal kernels).
  std::string kernel = "iso";
  /// Particle spacing dx, m; 0 takes the frame's metadata (particle_spacing). Must end up > 0.
  double particle_spacing = 0.0;
  /// Kernel support radius R, in spacings (W = 0 beyond R); 0 = the kernel's default: 2 for
  /// "iso" (the smallest support that gives a smooth field on a lattice, ~33 particles inside),
  /// 4 for "aniso" (a surface kernel flattened to ~0.3 R must still bridge the one-spacing gap
  /// to the next layer of particles).
  double support_radius = 0.0;
  /// Aniso only: support radius of particles deep inside (full neighbourhood, no pull), in
  /// spacings; their kernels never shape the surface, so a small one saves time. 0 = use
  /// support_radius for them too.
  double interior_support_radius = 2.0;
  /// Voxel edge of the colour-field grid, in spacings; 0 = the kernel's default: 1 for "iso"
  /// (half its support radius: the accuracy tests pass, and it meets the speed target), 0.75
  /// for "aniso" (its flattened surface kernels are ~1.2 spacings thick; at 1 the flat-top test
  /// fails). The lattice is fixed in world space (voxel centres at integer multiples of the
  /// voxel size), so a still surface never flickers.
  double voxel_size = 0.0;
  /// Particle volume m_j / rho_j: "rest" (m / rho0, the default: summation densities are
  /// deficient at a free surface and would inflate it) or "summation" (m / rho_j, the cached
  /// density). Without mass or rest density in the frame the volume is dx^3.
  std::string volume = "rest";

  // --- anisotropic kernel (Yu & Turk 2010, section 4) ---
  /// Neighbourhood radius r_i for the covariance (and the smoothing of particles away from a
  /// free surface), in spacings (the paper uses r_i = 2 h). 5: with 4 the covariance of a noisy
  /// surface is noisy enough to tilt the flattened kernels and roughen a flat surface.
  double neighbourhood_radius = 5.0;
  /// Radius of the in-layer smoothing of free-surface particles (bias_correction), in spacings;
  /// 0 = neighbourhood_radius. Wider than r_i because a layer is two-dimensional: it takes more
  /// of it to average the noise away.
  double smoothing_radius = 6.0;
  /// Laplacian smoothing of kernel centres, lambda (Yu & Turk eq. 6), dimensionless in [0, 1].
  double lambda = 0.9;
  /// Remove the free-surface bias of the smoothing (tait's addition; false = the paper's plain
  /// eq. 6). Near a free surface the neighbourhood is one-sided, so plain smoothing pulls a flat
  /// surface about one spacing inwards (the sphere test loses ~24% of its volume). With the
  /// correction a particle with a one-sided neighbourhood (mean offset > 0.25 spacing) weighs
  /// its neighbours also by exp(-(distance along that offset / 0.5 spacing)^2): it is averaged
  /// within its own layer, so noise is smoothed away but the layer stays where it is.
  bool bias_correction = true;
  /// Take the covariance (step 2) of the neighbours' smoothed centres rather than of their raw
  /// positions (tait's addition; false = the paper): kernels on a noisy flat surface then lie
  /// flat instead of tilting with the noise.
  bool smoothed_covariance = false;
  /// Largest ratio of covariance eigenvalues, k_r (eq. 10), dimensionless.
  double k_r = 4.0;
  /// Covariance scale k_s (eq. 10), in Yu & Turk's units: the covariance is first divided by
  /// 1400 times the covariance of a full rest-lattice neighbourhood, so the default makes an
  /// interior kernel exactly the isotropic one and any scene scale gives the same kernels.
  double k_s = 1400.0;
  /// Isotropic kernel scale for particles with few neighbours, k_n (eq. 10), dimensionless.
  double k_n = 0.5;
  /// Fewest neighbours (within r_i, self excluded) for an anisotropic kernel, N_eps.
  int n_eps = 25;

  // --- mesh ---
  /// Remove degenerate and duplicate faces and repair non-manifold spots (CGAL where needed).
  bool cleanup = true;
  /// Tangential smoothing iterations of the mesh (CGAL angle and area smoothing); 0 = off.
  int smoothing_iterations = 0;
  /// Decimation: keep this fraction of the triangles (CGAL edge collapse), in (0, 1]; 1 = off.
  double decimation_ratio = 1.0;
  /// Decimation error bound, in spacings: no collapse moves the surface farther than this
  /// (CGAL Bounded_distance_placement); 0 = off. With it alone, collapsing runs until the bound
  /// stops it.
  double decimation_error = 0.0;
  /// Interpolate particle velocity to the vertices (when the frame has velocities).
  bool velocity = true;
  /// When not empty, the colour field is also written to this .vdb file (FloatGrid "density").
  std::string field_path;
};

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
  double voxel_size = 0.0;               ///< m
  std::size_t anisotropic_particles = 0; ///< particles with >= N_eps neighbours (aniso only)
  std::vector<std::string> warnings;     ///< e.g. "empty mesh: c never reaches 1/2"
};

/// Reconstructs the c = 1/2 surface of one frame. Deterministic: the same frame and settings give
/// the same mesh, bit for bit, with any number of TBB threads. Throws tait::InputError for bad
/// settings (unknown kernel, non-positive spacing) or non-finite particle data.
SurfaceResult reconstruct_surface(const tait::cache::ParticleFrame& frame,
                                  const ReconstructionSettings& settings);

/// The support radius and voxel size actually used (the kernel defaults when 0), in spacings.
double effective_support_radius(const ReconstructionSettings& settings);
double effective_voxel_size(const ReconstructionSettings& settings);

/// Throws tait::InputError unless the settings are valid (names the field at fault).
void validate_settings(const ReconstructionSettings& settings);

} // namespace tait::reconstruct
