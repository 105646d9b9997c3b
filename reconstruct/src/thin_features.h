// Thin sheets and filaments held by construction: the c >= 1/2 band of every thin feature is
// measured from the kernels themselves, and the voxel is refined until that band is sampled
// finely enough that marching cubes cannot cut it (docs/reconstruction.md, "Thin features").
// Not a public header.
#pragma once

#include <cstddef>

#include "anisotropy.h"
#include "field.h"
#include "particles.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct::detail {

/// What the thin-feature measurement found.
struct ThinFeatureReport {
  std::size_t particles = 0;  ///< thin candidates whose kernel field holds a band (c >= 1/2)
  double thinnest_band = 0.0; ///< thinnest c >= 1/2 band across a thin feature, spacings (0: none)
  int refinement = 1;         ///< voxel_size / the voxel used
  bool limited = false;       ///< the band needed more than max_refinement
};

/// Measures, for every thin candidate of `aniso`, the width of the c >= 1/2 band along its
/// kernel's thinnest axis through its centre (c summed from every kernel of `kernels`, in the
/// voxel units of p), and chooses the refinement: the smallest m with
/// (voxel / m) * thin_band_samples <= thinnest band.
ThinFeatureReport measure_thin_features(const KernelSet& kernels, const AnisotropyResult& aniso,
                                        const Prepared& p, const ReconstructionSettings& settings);

} // namespace tait::reconstruct::detail
