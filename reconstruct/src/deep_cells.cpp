// Deep particles from cell occupancy (deep_cells.h): a cell is full when it holds at least
// kDeepCellFill of a rest lattice's particles; a particle is deep when every cell within reach
// is full, which is an erosion of the dense occupancy mask by a box, separable along x, y, z.
#include "deep_cells.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace tait::reconstruct::detail {
namespace {

/// A deep-test cell counts as full with at least this fraction of a rest lattice's particles
/// (a compressed or jittered interior stays above it, a free surface falls below).
constexpr double kDeepCellFill = 0.75;
/// Distance to the nearest not-full cell beyond which a particle is deep, spacings: twice the
/// interior support radius, so a deep particle's kernel stays clear of the free-surface layers
/// (whose covariance it no longer needs).
constexpr double kDeepReach = 4.0;
/// Largest dense occupancy mask for the deep-cell test (cells); beyond it the test is skipped.
constexpr long long kMaxDenseCells = 1LL << 25;

} // namespace

/// Marks particles whose every neighbour cell within r spacings is at least kDeepCellFill full:
/// no free surface near, so their kernels cannot shape the surface. Cells are a whole number of
/// spacings wide (so a lattice never aliases into half-empty cells); the "all neighbours full"
/// test is an erosion of a dense occupancy mask by a box of the radius, separable along x, y,
/// z. Skipped (nothing marked) when the particles' box holds too many cells for a dense mask.
void mark_deep_cells(const std::vector<Vec3f>& x, double vs, double r,
                     std::vector<std::uint8_t>& deep) {
  const std::size_t n = x.size();
  if (n == 0) return;
  const double cell_spacings = std::max(2.0, std::floor(r / 2.0));
  const float cell = static_cast<float>(cell_spacings / vs); // voxels
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::numeric_limits<int>::max();
    hi[a] = std::numeric_limits<int>::min();
  }
  std::vector<std::array<int, 3>> c(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      c[i][a] = static_cast<int>(std::floor(x[i][a] / cell));
      lo[a] = std::min(lo[a], c[i][a]);
      hi[a] = std::max(hi[a], c[i][a]);
    }
  const long long dims[3] = {hi[0] - lo[0] + 1LL, hi[1] - lo[1] + 1LL, hi[2] - lo[2] + 1LL};
  if (dims[0] * dims[1] * dims[2] > kMaxDenseCells) return;
  const std::size_t nx = dims[0], ny = dims[1], nz = dims[2];
  auto at = [&](std::size_t i, std::size_t j, std::size_t k) { return (k * ny + j) * nx + i; };
  std::vector<std::uint32_t> count(nx * ny * nz, 0);
  for (std::size_t i = 0; i < n; ++i)
    ++count[at(c[i][0] - lo[0], c[i][1] - lo[1], c[i][2] - lo[2])];
  const double threshold = kDeepCellFill * cell_spacings * cell_spacings * cell_spacings;
  std::vector<std::uint8_t> full(count.size());
  for (std::size_t q = 0; q < count.size(); ++q)
    full[q] = count[q] >= threshold;
  // Erode by `reach` cells along each axis (outside the box counts as empty).
  const int reach = static_cast<int>(std::ceil(std::min(r, kDeepReach) / cell_spacings));
  std::vector<std::uint8_t> tmp(full.size());
  const std::size_t dim[3] = {nx, ny, nz};
  for (int axis = 0; axis < 3; ++axis) {
    // Each output cell depends only on `full`: slices in parallel, same result.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nz, 1), [&](const auto& slices) {
      for (std::size_t k = slices.begin(); k != slices.end(); ++k)
        for (std::size_t j = 0; j < ny; ++j)
          for (std::size_t i = 0; i < nx; ++i) {
            const std::size_t idx[3] = {i, j, k};
            std::uint8_t v = 1;
            for (int d = -reach; d <= reach && v; ++d) {
              const long long t = static_cast<long long>(idx[axis]) + d;
              if (t < 0 || t >= static_cast<long long>(dim[axis])) {
                v = 0;
                break;
              }
              std::size_t jdx[3] = {i, j, k};
              jdx[axis] = static_cast<std::size_t>(t);
              v = full[at(jdx[0], jdx[1], jdx[2])];
            }
            tmp[at(i, j, k)] = v;
          }
    });
    full.swap(tmp);
  }
  for (std::size_t i = 0; i < n; ++i)
    deep[i] = full[at(c[i][0] - lo[0], c[i][1] - lo[1], c[i][2] - lo[2])];
}

} // namespace tait::reconstruct::detail
