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
#include <limits>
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
    for (int a = 0; a < 3; ++a)
      rounding_ = std::max(rounding_, Real(8) * std::numeric_limits<Real>::epsilon() *
                                          std::max(std::abs(lower[a]), std::abs(upper[a])));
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
    Real c = (v - lower_[a]) * inv_cell_;
    const Real hi = static_cast<Real>(dims_[a] - 1);
    c = c >= Real(0) ? c : Real(0); // also maps NaN to cell 0 (the step then reports it)
    // Truncation of a value in [0, hi] is its floor (and needs no libm call).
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
    for (std::size_t i = 0; i < n; ++i)
      ++cell_start_[keys[i] + 1];
    for (std::size_t c = 0; c < cell_count(); ++c)
      cell_start_[c + 1] += cell_start_[c];
    cursor_.assign(cell_start_.begin(), cell_start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i)
      order[cursor_[keys[i]]++] = static_cast<std::uint32_t>(i);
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

  /// Calls fn(begin, end) for the contiguous sorted-index ranges, one per row of cells along x,
  /// that cover every cell meeting the box [lower, upper] (cells clamped as in the sort), in a
  /// fixed order: every point inside the box is in one of them.
  template <class Fn>
  void for_each_range_in_box(const std::array<Real, 3>& lower, const std::array<Real, 3>& upper,
                             Fn&& fn) const {
    const int x0 = coordinate(lower[0], 0), x1 = coordinate(upper[0], 0);
    const int y0 = coordinate(lower[1], 1), y1 = coordinate(upper[1], 1);
    const int z0 = coordinate(lower[2], 2), z1 = coordinate(upper[2], 2);
    for (int iz = z0; iz <= z1; ++iz)
      for (int iy = y0; iy <= y1; ++iy) {
        const std::uint32_t begin = cell_start_[key(x0, iy, iz)];
        const std::uint32_t end = cell_start_[key(x1, iy, iz) + 1];
        if (begin < end) fn(begin, end);
      }
  }

  /// Like for_each_candidate_range, but each row is clipped to the sphere of `radius` around
  /// (x, y, z): a row whose cells lie entirely beyond the radius in y and z is skipped, and of
  /// the others only the cells that the sphere's chord along x reaches are visited (Ihmsen et
  /// al. 2011 sec. 4 discuss such per-row tests). With cells of edge = support radius this
  /// visits about 165 instead of 216 candidates per particle at 8 particles per cell. The
  /// bounds use the same clamped cells as the sort (edge cells extend to infinity), and the
  /// radius is widened by kClipSlack so that rounding never drops a true neighbour.
  template <class Fn>
  void for_each_candidate_range(Real x, Real y, Real z, Real radius, Fn&& fn) const {
    CandidateRows rows;
    candidate_rows(x, y, z, radius, rows);
    for (int k = 0; k < rows.count; ++k)
      fn(rows.begin[k], rows.end[k]);
  }

  /// The ranges for_each_candidate_range visits, as plain data: the pair loops walk them in
  /// their own body, where the compiler sees every pointer (a lambda per row hides them
  /// behind the closure and blocks vectorisation).
  struct CandidateRows {
    int count = 0;
    std::uint32_t begin[9], end[9];
  };
  void candidate_rows(Real x, Real y, Real z, Real radius, CandidateRows& rows) const {
    // Everything in cell units: t = (v - lower) / cell, so a cell's near face is an integer.
    const Real tx = scaled(x, 0), ty = scaled(y, 1), tz = scaled(z, 2);
    const int cx = cell_of(tx, 0), cy = cell_of(ty, 1), cz = cell_of(tz, 2);
    const Real r = (radius * (Real(1) + kClipSlack) + rounding_) * inv_cell_;
    const Real r2 = r * r;
    // Cells beyond cx +- 1 hold no neighbour (edge >= radius), whatever the slack adds.
    const int x0 = std::max(cx - 1, 0), x1 = std::min(cx + 1, dims_[0] - 1);
    const int y0 = std::max(cy - 1, 0), y1 = std::min(cy + 1, dims_[1] - 1);
    const int z0 = std::max(cz - 1, 0), z1 = std::min(cz + 1, dims_[2] - 1);
    int count = 0;
    for (int iz = z0; iz <= z1; ++iz) {
      const Real gz = face_gap(tz, iz, cz);
      for (int iy = y0; iy <= y1; ++iy) {
        const Real gy = face_gap(ty, iy, cy);
        const Real d2 = gy * gy + gz * gz;
        if (d2 >= r2) continue;
        // The sphere's chord along x at this row's nearest point.
        const Real w = std::sqrt(r2 - d2);
        const int a = std::max(cell_of(tx - w, 0), x0);
        const int b = std::min(cell_of(tx + w, 0), x1);
        const std::uint32_t begin = cell_start_[key(a, iy, iz)];
        const std::uint32_t end = cell_start_[key(b, iy, iz) + 1];
        if (begin < end) {
          rows.begin[count] = begin;
          rows.end[count] = end;
          ++count;
        }
      }
    }
    rows.count = count;
  }

  /// Binds the sorted coordinate arrays used by for_each_neighbour.
  void attach(const Real* x, const Real* y, const Real* z, Real radius) {
    x_ = x, y_ = y, z_ = z;
    radius_ = radius;
    radius2_ = radius * radius;
  }

  /// Calls fn(j, r2) for every sorted point j (i itself included, r2 = 0) with
  /// |x_i - x_j|^2 < radius^2, in the fixed order. Needs attach().
  template <class Fn> void for_each_neighbour(std::size_t i, Fn&& fn) const {
    const Real xi = x_[i], yi = y_[i], zi = z_[i];
    for_each_candidate_range(xi, yi, zi, radius_, [&](std::uint32_t begin, std::uint32_t end) {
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

  /// Relative widening of the clipping radius: float rounding of the row gaps is ~1e-7.
  static constexpr Real kClipSlack = Real(1e-4);

private:
  // Cell units along axis a, limited to [-2, dims + 2] (NaN becomes -2): far enough outside
  // that clamped points keep correct gaps, near enough that the int conversion cannot overflow.
  Real scaled(Real v, int a) const {
    const Real t = (v - lower_[a]) * inv_cell_;
    const Real lo = Real(-2), hi = Real(dims_[a] + 2);
    return t >= lo ? (t <= hi ? t : hi) : lo;
  }
  // Clamped cell of a scaled coordinate: the same cell coordinate() gives (truncation of a
  // non-negative value is its floor; every negative value is clamped to cell 0).
  int cell_of(Real t, int a) const {
    if (!(t > Real(0))) return 0;
    const int c = static_cast<int>(t);
    return c < dims_[a] ? c : dims_[a] - 1;
  }
  // Gap (cell units) from scaled coordinate t (in cell c) to the near face of cell `cell`:
  // every point of that cell lies at least this far away, edge cells included (their
  // clamped points lie beyond the far face).
  static Real face_gap(Real t, int cell, int c) {
    if (cell < c) return std::max(t - Real(cell + 1), Real(0));
    if (cell > c) return std::max(Real(cell) - t, Real(0));
    return Real(0);
  }

  std::array<Real, 3> lower_{};
  Real rounding_ = 0; // m: bound on the rounding of a cell edge or gap in this box
  std::array<int, 3> dims_{1, 1, 1};
  Real cell_ = 1, inv_cell_ = 1;
  std::vector<std::uint32_t> cell_start_{0, 0};
  std::vector<std::uint32_t> cursor_;
  std::size_t count_ = 0;
  const Real* x_ = nullptr;
  const Real* y_ = nullptr;
  const Real* z_ = nullptr;
  Real radius_ = 0, radius2_ = 0;
};

} // namespace tait::sim
