// Uniform-grid neighbour search over cell-sorted points (Green 2008, "Particle Simulation using
// CUDA"; Ihmsen et al. 2011 "A Parallel SPH Implementation on Multi-Core CPUs", sec. 4): cells
// of edge >= the support radius, points sorted by cell with a stable counting sort, cells
// numbered x fastest so that the three cells of a row (dx = -1, 0, 1) form one contiguous index
// range. Neighbours are visited in a fixed order (rows by dz, dy; points by sorted index), which
// makes every per-particle gather deterministic for any number of threads.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "tait/sim/column.h"

namespace tait::sim {

/// Cell-sorted uniform grid over a box of local coordinates.
template <typename Real> class NeighbourGrid {
public:
  NeighbourGrid() = default;

  /// Grid covering [lower, upper] with cells of edge at least `cell_size` (grown when the box
  /// would need more than `max_cells` cells; correctness needs only edge >= support radius).
  /// Points outside the box are clamped into the edge cells, which keeps the search exact.
  NeighbourGrid(const std::array<Real, 3>& lower, const std::array<Real, 3>& upper, Real cell_size,
                std::size_t max_cells) {
    double edge = cell_size;
    for (;;) {
      std::size_t total = 1;
      for (int a = 0; a < 3; ++a) {
        dims_[a] = std::max(1, static_cast<int>(std::ceil((upper[a] - lower[a]) / edge)));
        total *= static_cast<std::size_t>(dims_[a]);
      }
      if (total <= max_cells) break;
      edge *= 1.25;
    }
    lower_ = lower;
    cell_ = static_cast<Real>(edge);
    inv_cell_ = static_cast<Real>(1.0 / edge);
    cell_start_.assign(cell_count() + 1, 0);
  }

  std::size_t cell_count() const {
    return static_cast<std::size_t>(dims_[0]) * dims_[1] * dims_[2];
  }
  const std::array<int, 3>& dims() const { return dims_; }
  Real cell_size() const { return cell_; }

  /// Clamped cell coordinate of a point along axis a.
  int coordinate(Real v, int a) const {
    Real c = std::floor((v - lower_[a]) * inv_cell_);
    const Real hi = static_cast<Real>(dims_[a] - 1);
    c = c >= Real(0) ? c : Real(0); // also maps NaN to cell 0 (the step then reports it)
    return static_cast<int>(c <= hi ? c : hi);
  }
  std::uint32_t key(int cx, int cy, int cz) const {
    return static_cast<std::uint32_t>((static_cast<std::size_t>(cz) * dims_[1] + cy) * dims_[0] +
                                      cx);
  }
  std::uint32_t key_of(Real x, Real y, Real z) const {
    return key(coordinate(x, 0), coordinate(y, 1), coordinate(z, 2));
  }

  /// Stable counting sort of points by cell: `keys[i]` must hold key_of(point i). Fills
  /// order[new_index] = old_index and the cell ranges. Serial and linear (a few ms for 10^6).
  void sort(const std::uint32_t* keys, std::size_t n, std::uint32_t* order) {
    std::fill(cell_start_.begin(), cell_start_.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) ++cell_start_[keys[i] + 1];
    for (std::size_t c = 0; c < cell_count(); ++c) cell_start_[c + 1] += cell_start_[c];
    cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[cursor_[keys[i]]++] = static_cast<std::uint32_t>(i);
    count_ = n;
  }

  /// Calls fn(begin, end) for the (up to) nine contiguous sorted-index ranges that cover the
  /// 3x3x3 cells around the cell of (x, y, z), in a fixed order.
  template <class Fn> void for_each_candidate_range(Real x, Real y, Real z, Fn&& fn) const {
    const int cx = coordinate(x, 0), cy = coordinate(y, 1), cz = coordinate(z, 2);
    const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, dims_[0] - 1);
    const int y0 = std::max(cy - 1, 0), y1 = std::min(cy + 1, dims_[1] - 1);
    const int z0 = std::max(cz - 1, 0), z1 = std::min(cz + 1, dims_[2] - 1);
    for (int iz = z0; iz <= z1; ++iz)
      for (int iy = y0; iy <= y1; ++iy) {
        const std::uint32_t begin = cell_start_[key(x0, iy, iz)];
        const std::uint32_t end = cell_start_[key(x1, iy, iz) + 1];
        if (begin < end) fn(begin, end);
      }
  }

  /// Binds the sorted coordinate arrays used by for_each_neighbour.
  void attach(const Real* x, const Real* y, const Real* z, Real radius) {
    x_ = x, y_ = y, z_ = z;
    radius2_ = radius * radius;
  }

  /// Calls fn(j, r2) for every sorted point j (i itself included, r2 = 0) with
  /// |x_i - x_j|^2 < radius^2, in the fixed order. Needs attach().
  template <class Fn> void for_each_neighbour(std::size_t i, Fn&& fn) const {
    const Real xi = x_[i], yi = y_[i], zi = z_[i];
    for_each_candidate_range(xi, yi, zi, [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t j = begin; j < end; ++j) {
        const Real dx = xi - x_[j], dy = yi - y_[j], dz = zi - z_[j];
        const Real r2 = dx * dx + dy * dy + dz * dz;
        if (r2 < radius2_) fn(static_cast<std::size_t>(j), r2);
      }
    });
  }

  std::size_t point_count() const { return count_; }
  /// Bytes held by the cell tables.
  std::size_t bytes() const {
    return (cell_start_.capacity() + cursor_.capacity()) * sizeof(std::uint32_t);
  }

private:
  std::array<Real, 3> lower_{};
  std::array<int, 3> dims_{1, 1, 1};
  Real cell_ = 1, inv_cell_ = 1;
  std::vector<std::uint32_t> cell_start_{0, 0};
  std::vector<std::uint32_t> cursor_;
  std::size_t count_ = 0;
  const Real* x_ = nullptr;
  const Real* y_ = nullptr;
  const Real* z_ = nullptr;
  Real radius2_ = 0;
};

} // namespace tait::sim
