// Yu & Turk (2010, "Reconstructing Surfaces of Particle-Based Fluids Using Anisotropic
// Kernels", ACM TOG 32(1), section 4): each particle's kernel from the weighted covariance of its
// neighbourhood, with Laplacian-smoothed centres. Not a public header.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "field.h"
#include "particles.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct::detail {

/// What the anisotropy found besides the kernels, in particle order.
struct AnisotropyResult {
  /// Particles with an anisotropic kernel (>= N_eps neighbours) or the interior kernel.
  std::size_t anisotropic = 0;
  /// 1 for a particle whose kernel may hold a thin sheet or filament: anisotropic, not deep,
  /// with a two-sided neighbourhood (mean offset under kSurfacePull) that fills at most
  /// kThinFill of a full one (a sheet at most two particles thick, or a filament). A sheet's rim is
  /// one-sided and left out: where its band tapers, the speck clean-up takes what the grid
  /// leaves.
  std::vector<std::uint8_t> thin_candidate;
};

/// Sets kernels.centre (smoothed, eq. 6), metric, amplitude and extent of every particle of p
/// (voxel units) with volumes `volume` (voxel units).
AnisotropyResult set_anisotropic(KernelSet& kernels, const ReconstructionSettings& settings,
                                 const Prepared& p, const std::vector<float>& volume);

} // namespace tait::reconstruct::detail
