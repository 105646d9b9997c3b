// Internals of the reconstruction: spatial sorting, per-particle kernels (isotropic or Yu & Turk
// 2010 anisotropic) and the sparse colour-field rasterisation. Not a public header.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <openvdb/openvdb.h>

namespace tait::reconstruct::detail {

using Vec3f = std::array<float, 3>;

/// An allocator whose resize() leaves trivially constructible elements uninitialised, so that a
/// large array is first touched, and its pages faulted in, by the parallel loop that fills it
/// rather than by a serial zero fill (page faults are the dearest part of filling a fresh array
/// in this VM: 16% of a 1M-particle reconstruction's samples).
template <typename T> struct UninitialisedAllocator : std::allocator<T> {
  template <typename U> struct rebind { using other = UninitialisedAllocator<U>; };
  UninitialisedAllocator() = default;
  template <typename U> UninitialisedAllocator(const UninitialisedAllocator<U>&) noexcept {}
  template <typename U> void construct(U* p) noexcept { ::new (static_cast<void*>(p)) U; }
  template <typename U, typename... Args> void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};
/// A per-particle array filled in parallel after resize() (see UninitialisedAllocator).
template <typename T> using Buffer = std::vector<T, UninitialisedAllocator<T>>;

/// Particles bucketed into cubic cells of edge `cell`, sorted by (cell key, particle index) so
/// that every traversal has one fixed order whatever the thread count.
class CellIndex {
public:
  /// `points` in any unit; `cell` in the same unit. Throws InputError if the points span more
  /// than 2^21 cells along an axis.
  CellIndex(const Vec3f* points, std::size_t count, float cell);
  template <typename Allocator>
  CellIndex(const std::vector<Vec3f, Allocator>& points, float cell)
      : CellIndex(points.data(), points.size(), cell) {}

  /// Calls fn(j) for every point j whose cell may hold points within `radius` of p (rows of
  /// cells farther than radius are skipped; the caller tests the distance). Order is fixed.
  template <typename Fn> void for_each_candidate(const Vec3f& p, float radius, Fn&& fn) const;

  /// As for_each_candidate, but fn(s) gets the slot s in the sorted order (order()[s] is the
  /// point index), so callers can keep their data in sorted order for locality.
  template <typename Fn> void for_each_slot(const Vec3f& p, float radius, Fn&& fn) const;

  /// As for_each_slot, but calls fn(begin, end) once per row of cells with the contiguous slot
  /// range [begin, end) of that row, for vectorisable inner loops.
  template <typename Fn> void for_each_run(const Vec3f& p, float radius, Fn&& fn) const;

  /// Calls fn(j) for every point in the cells from..to (inclusive, cell coordinates).
  template <typename Fn>
  void for_each_in_cells(const std::array<int, 3>& from, const std::array<int, 3>& to,
                         Fn&& fn) const;

  /// As for_each_in_cells, but fn(s) gets the slot s in the sorted order (see for_each_slot).
  template <typename Fn>
  void for_each_slot_in_cells(const std::array<int, 3>& from, const std::array<int, 3>& to,
                              Fn&& fn) const;

  float cell() const { return cell_; }
  const std::vector<std::uint32_t>& order() const { return order_; }
  const std::vector<std::uint64_t>& keys() const { return keys_; }
  const std::vector<std::uint32_t>& starts() const { return start_; }
  std::array<int, 3> cell_of(const Vec3f& p) const;
  std::uint64_t key(int x, int y, int z) const;
  /// Cell coordinates of the k-th occupied cell (keys()[k]).
  std::array<int, 3> cell_coords(std::size_t k) const {
    const std::uint64_t key = keys_[k], mask = (1u << 21) - 1;
    return {static_cast<int>(key & mask) + lo_[0], static_cast<int>((key >> 21) & mask) + lo_[1],
            static_cast<int>(key >> 42) + lo_[2]};
  }
  /// out[k] = first slot of cell (x0 + k, y, z) or of the next occupied cell after it, for
  /// k = 0 .. x1 - x0 + 1 (so [out[a], out[b + 1]) are the slots of cells x0 + a .. x0 + b).
  void row_bounds(int x0, int x1, int y, int z, std::uint32_t* out) const;
  /// Number of points in cell (x, y, z) (0 when empty or outside).
  std::uint32_t cell_count(int x, int y, int z) const {
    if (x < lo_[0] || y < lo_[1] || z < lo_[2] || x > hi_[0] || y > hi_[1] || z > hi_[2]) return 0;
    const std::uint64_t k = key(x, y, z);
    auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
    if (it == keys_.end() || *it != k) return 0;
    const std::size_t i = static_cast<std::size_t>(it - keys_.begin());
    return start_[i + 1] - start_[i];
  }
  std::array<int, 3> lo() const { return lo_; }
  std::array<int, 3> hi() const { return hi_; }

private:
  float cell_;
  std::array<int, 3> lo_{0, 0, 0}, hi_{-1, -1, -1};
  std::vector<std::uint64_t> keys_;  // sorted unique cell keys
  std::vector<std::uint32_t> start_; // keys_.size() + 1 offsets into order_
  std::vector<std::uint32_t> order_; // point indices sorted by (cell key, index)
};

/// The neighbourhood runs of CellIndex::for_each_run for points inside one "home" cell, found
/// without searching: the slot bounds of every cell row within `reach` cells of the home cell
/// are looked up once per home cell (one binary search per row instead of two per row and
/// point). The rows and their order are the grid's; each row is clipped to the cells that its
/// chord of the sphere reaches (fewer candidates, still every point within the radius).
class RowTable {
public:
  /// Table for neighbourhoods of radius up to `max_radius` (the grid's units).
  RowTable(const CellIndex& grid, float max_radius);
  /// Looks up the rows around cell `home` (cell coordinates of an occupied cell).
  void set_home(const std::array<int, 3>& home);
  /// As grid.for_each_run(p, radius, fn) with rows clipped to their chords, for p inside the
  /// home cell and radius <= max_radius (falls back to the grid's search otherwise).
  template <typename Fn> void for_each_run(const Vec3f& p, float radius, Fn&& fn) const;

private:
  const CellIndex& grid_;
  int reach_;
  std::array<int, 3> home_{0, 0, 0};
  std::vector<std::uint32_t> bounds_; // per row (z, y): 2 reach + 2 slot bounds along x
};

/// Kernels in local voxel units (voxel centres at integer coordinates): the contribution of
/// kernel i at voxel x is amplitude[i] * P(q^2) with q^2 = (x - centre)^T M (x - centre),
/// P(q^2) = (1 - q^2)^3 inside q^2 < 1 (poly6 shape, Mueller et al. 2003, eq. 20).
struct KernelSet {
  Buffer<Vec3f> centre;
  Buffer<std::array<float, 6>> metric; ///< M = G^T G: xx, xy, xz, yy, yz, zz (1/voxel^2)
  Buffer<float> amplitude;             ///< (m/rho) * sigma * det(G), dimensionless
  Buffer<Vec3f> extent;                ///< half-extent of the ellipsoid's box, voxels
  Buffer<Vec3f> velocity;              ///< m/s, empty when not interpolated
};

/// The rasterised field: c and (optionally) sum of kernel-weighted velocity, both in local
/// voxel index space (identity transform).
struct Field {
  openvdb::FloatGrid::Ptr colour;
  openvdb::Vec3SGrid::Ptr velocity; ///< null when the kernels carry no velocity
  std::size_t active_voxels = 0;
};

/// Splats every kernel into a sparse grid, one 8^3 leaf at a time (a gather: each leaf sums the
/// kernels that reach it in a fixed order, so the result does not depend on the thread count).
Field rasterise(const KernelSet& kernels);

} // namespace tait::reconstruct::detail

#include "field_inl.h"
