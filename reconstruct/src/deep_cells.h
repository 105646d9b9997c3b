// Which particles sit deep inside the fluid, found cheaply from cell occupancy before any
// neighbour sum: their kernels cannot shape the surface, so the anisotropy gives them the
// interior kernel without computing a covariance. Not a public header.
#pragma once

#include <cstdint>
#include <vector>

#include "field.h"

namespace tait::reconstruct::detail {

/// Marks (deep[i] = 1) the points x (voxels) whose every neighbour cell within r spacings is at
/// least kDeepCellFill full (docs in deep_cells.cpp); vs = spacings per voxel. Marks nothing
/// when the points' box holds too many cells for a dense mask.
void mark_deep_cells(const std::vector<Vec3f>& x, double vs, double r,
                     std::vector<std::uint8_t>& deep);

} // namespace tait::reconstruct::detail
