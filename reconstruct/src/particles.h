// The particles of one frame made ready for the reconstruction: positions in a local voxel frame
// (float, leaf-aligned origin fixed in world space), particle volumes, and the isotropic kernel.
// Not a public header.
#pragma once

#include <string>
#include <vector>

#include "field.h"
#include "tait/cache/frame.h"
#include "tait/numbers.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct::detail {

/// Normalisation of the poly6 shape (1 - q^2)^3 over the unit ball: 315 / (64 pi)
/// (Mueller, Charypar & Gross 2003, eq. 20).
inline constexpr double kPoly6Sigma = 315.0 / (64.0 * kPi);

/// Positions in local voxel units: world = (local + anchor) * voxel.
struct Prepared {
  double spacing = 0.0;            ///< m
  double voxel = 0.0;              ///< m
  long long anchor[3] = {0, 0, 0}; ///< voxel index of the local origin (multiple of 8)
  Buffer<Vec3f> local;             ///< positions, voxels
};

/// Checks the positions and moves them into the local frame of `voxel_spacings` voxels. Throws
/// InputError for an unknown spacing or a non-finite position (naming the particle).
Prepared prepare(const cache::ParticleFrame& frame, const ReconstructionSettings& settings,
                 double voxel_spacings);

/// Particle volumes m_j / rho_j in voxel units (V / voxel^3), as settings.volume says.
std::vector<float> particle_volumes(const cache::ParticleFrame& frame,
                                    const ReconstructionSettings& settings, const Prepared& p,
                                    std::vector<std::string>& warnings);

/// Kernel i becomes the radial poly6 kernel of radius radius_vox (voxels).
void set_isotropic(KernelSet& kernels, std::size_t i, double radius_vox, double volume_vox);

/// Moves kernels and frame to a voxel `factor` times finer: the same kernels in world space,
/// on a lattice that contains the old one (anchor * factor stays leaf-aligned).
void refine_voxels(KernelSet& kernels, Prepared& p, int factor);

} // namespace tait::reconstruct::detail
