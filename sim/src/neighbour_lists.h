// Neighbour lists built once per step for the passes that run many times on one set of
// positions: DFSPH's Jacobi iterations (dfsph_passes.h) read the same neighbourhoods 10-15 times
// a step. A pass over the cell grid walks ~165 candidates per particle to find ~32 neighbours
// (grid.h); a pass over the lists reads only the neighbours, by index.
//
// Layout: the particles are cut into fixed chunks of kListChunk; a chunk's lists lie one after
// another in the chunk's own array, so the chunks are built in parallel in one pass, with no
// count pass, and the layout does not depend on the thread count. Each particle keeps the end of
// its list within its chunk (its begin is the previous particle's end). An entry is the
// neighbour's index less the chunk's smallest neighbour index, in 16 bits when the chunk's
// neighbours span fewer than 65,536 indices (particles in cell order: a chunk's neighbours lie
// within a few cell layers, ~20k indices at most in the 130k-particle corner dam break), else
// in 32 bits: 2 bytes per neighbour instead of 4, and the passes read half the bytes. The
// particle itself is not listed. Indices are 32-bit signed in the passes: up to 2^31 particles.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/sim/grid.h"

#include "lane_loop.h"

namespace tait::sim {

/// Particles per chunk of the lists: large enough that a chunk is a task worth scheduling (~8k
/// neighbours, a few microseconds of work), small enough that a chunk's neighbours fit 16-bit
/// offsets and both threads get even work.
inline constexpr std::size_t kListChunk = 256;

/// One chunk's lists: offsets from `base` in one of the two arrays (the other empty).
struct ListChunk {
  std::uint32_t base = 0;
  bool wide = false;
  std::size_t count = 0; ///< entries
  std::vector<std::uint16_t> narrow_entries;
  std::vector<std::uint32_t> wide_entries;
  std::size_t bytes() const {
    return narrow_entries.capacity() * sizeof(std::uint16_t) +
           wide_entries.capacity() * sizeof(std::uint32_t);
  }
};

/// One kind of neighbour (fluid or wall) of every fluid particle: see the file comment.
struct NeighbourList {
  std::vector<ListChunk> chunks;
  std::vector<std::uint32_t> ends; ///< per particle: its list's end in its chunk

  /// Particle i's neighbours: `count` entries from `first` (16 or 32 bits), each plus `base`.
  struct Range {
    const void* first;
    std::uint32_t count;
    std::uint32_t base;
    bool wide;
    std::uint32_t chunk, begin; ///< where the list lies: its chunk, its first entry there
  };
  Range of(std::size_t i) const {
    const ListChunk& c = chunks[i / kListChunk];
    const std::uint32_t begin = i % kListChunk == 0 ? 0u : ends[i - 1];
    const void* first = c.wide ? static_cast<const void*>(c.wide_entries.data() + begin)
                               : static_cast<const void*>(c.narrow_entries.data() + begin);
    return {first, ends[i] - begin, c.base, c.wide, std::uint32_t(i / kListChunk), begin};
  }
  /// Particle i's neighbours as indices (for tests and diagnostics).
  std::vector<std::uint32_t> indices(std::size_t i) const {
    const Range r = of(i);
    std::vector<std::uint32_t> out(r.count);
    for (std::uint32_t k = 0; k < r.count; ++k)
      out[k] = r.base + (r.wide ? static_cast<const std::uint32_t*>(r.first)[k]
                                : static_cast<const std::uint16_t*>(r.first)[k]);
    return out;
  }
  std::size_t entries() const {
    std::size_t total = 0;
    for (const ListChunk& c : chunks)
      total += c.count;
    return total;
  }
  std::size_t bytes() const {
    std::size_t total = ends.capacity() * sizeof(std::uint32_t);
    for (const ListChunk& c : chunks)
      total += c.bytes();
    return total;
  }
};

/// The fluid and wall neighbours within the support radius of every fluid particle.
struct NeighbourLists {
  NeighbourList fluid, walls;
  std::size_t bytes() const { return fluid.bytes() + walls.bytes(); }
};

/// Points sorted by cell with their grid attached (NeighbourGrid::attach): what lists are built
/// over.
template <typename Real> struct SortedPoints {
  const NeighbourGrid<Real>* grid = nullptr;
  const Real* x = nullptr;
  const Real* y = nullptr;
  const Real* z = nullptr;
  std::size_t n = 0;
};

namespace detail {

// Appends to out[used..] the indices of the candidates of `rows` (positions X, Y, Z) closer to
// (xi, yi, zi) than sqrt(radius2), leaving out `self` (pass SIZE_MAX for none); returns the new
// `used`. `out` grows (never shrinks) to hold every candidate. The distance test runs on a lane
// block at a time, so it vectorises; the append writes every lane and advances past the kept
// ones, with no branch to mispredict (about one candidate in five is kept).
template <typename Real>
std::size_t append_neighbours(const typename NeighbourGrid<Real>::CandidateRows& rows, Real xi,
                              Real yi, Real zi, const Real* __restrict X, const Real* __restrict Y,
                              const Real* __restrict Z, Real radius2, std::size_t self,
                              std::vector<std::uint32_t>& out, std::size_t used) {
  std::size_t candidates = 0;
  for (int k = 0; k < rows.count; ++k)
    candidates += rows.end[k] - rows.begin[k];
  if (out.size() < used + candidates + kLanes<Real>)
    out.resize(2 * (used + candidates + kLanes<Real>));
  std::uint32_t* __restrict dst = out.data();
  for_each_lane_block<Real>(rows, [&](std::uint32_t j0, int live) {
    alignas(32) int keep[kLanes<Real>];
#pragma omp simd
    for (int l = 0; l < kLanes<Real>; ++l) {
      const std::size_t j = std::size_t(j0) + std::size_t(l);
      const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
      keep[l] = l < live && dx * dx + dy * dy + dz * dz < radius2 && j != self;
    }
    for (int l = 0; l < kLanes<Real>; ++l) {
      dst[used] = j0 + std::uint32_t(l);
      used += std::size_t(keep[l]);
    }
  });
  return used;
}

// Sized for `n` entries, with an eighth to spare so that a chunk growing by a
// few neighbours from step to step does not reallocate every step.
template <typename T> void fit(std::vector<T>& v, std::size_t n) {
  if (v.capacity() < n) v.reserve(n + n / 8);
  v.resize(n);
}

// Stores a chunk's `count` indices as offsets from their
// smallest, in 16 bits when they fit; the array not used is freed.
template <typename Real>
void encode(const std::uint32_t* indices, std::size_t count, ListChunk& chunk) {
  std::uint32_t lo = 0, hi = 0;
  if (count > 0) {
    const auto [a, b] = std::minmax_element(indices, indices + count);
    lo = *a, hi = *b;
  }
  chunk.base = lo;
  chunk.wide = hi - lo > 0xffffu;
  chunk.count = count;
  const std::size_t n = count;
  if (chunk.wide) {
    std::vector<std::uint16_t>().swap(chunk.narrow_entries);
    fit(chunk.wide_entries, n);
    for (std::size_t k = 0; k < count; ++k)
      chunk.wide_entries[k] = indices[k] - lo;
  } else {
    std::vector<std::uint32_t>().swap(chunk.wide_entries);
    fit(chunk.narrow_entries, n);
    for (std::size_t k = 0; k < count; ++k)
      chunk.narrow_entries[k] = std::uint16_t(indices[k] - lo);
  }
}

} // namespace detail

/// Builds, for every point of `fluid`, the list of the other fluid points and (when `walls` is
/// not null) of the wall points closer than `radius` (m). Valid until the points next move.
template <typename Real>
void build_neighbour_lists(const SortedPoints<Real>& fluid, const SortedPoints<Real>* walls,
                           Real radius, NeighbourLists& lists) {
  const std::size_t n = fluid.n, chunks = (n + kListChunk - 1) / kListChunk;
  lists.fluid.chunks.resize(chunks);
  lists.fluid.ends.resize(n);
  lists.walls.chunks.resize(walls ? chunks : 0);
  lists.walls.ends.resize(walls ? n : 0);
  const Real radius2 = radius * radius;
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, chunks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
        // Per task, reused by its chunks: a chunk's indices before encoding.
        std::vector<std::uint32_t> near, wall;
        typename NeighbourGrid<Real>::CandidateRows rows;
        for (std::size_t c = r.begin(); c != r.end(); ++c) {
          std::size_t near_used = 0, wall_used = 0;
          const std::size_t end = std::min(n, (c + 1) * kListChunk);
          for (std::size_t i = c * kListChunk; i != end; ++i) {
            const Real xi = fluid.x[i], yi = fluid.y[i], zi = fluid.z[i];
            fluid.grid->candidate_rows(xi, yi, zi, radius, rows);
            near_used = detail::append_neighbours<Real>(rows, xi, yi, zi, fluid.x, fluid.y, fluid.z,
                                                        radius2, i, near, near_used);
            lists.fluid.ends[i] = std::uint32_t(near_used);
            if (!walls) continue;
            walls->grid->candidate_rows(xi, yi, zi, radius, rows);
            wall_used = detail::append_neighbours<Real>(
                rows, xi, yi, zi, walls->x, walls->y, walls->z, radius2, SIZE_MAX, wall, wall_used);
            lists.walls.ends[i] = std::uint32_t(wall_used);
          }
          detail::encode<Real>(near.data(), near_used, lists.fluid.chunks[c]);
          if (walls) detail::encode<Real>(wall.data(), wall_used, lists.walls.chunks[c]);
        }
      });
}

/// One listed neighbour as a pass sees it: the offset x_i - x_j, its square and length, the
/// neighbour's index, the pair's stored weight and its entry in the particle's list.
template <typename Real> struct ListedLane {
  Real dx, dy, dz, r2, r;
  std::int32_t j;
  Real weight;     ///< the pair's stored weight (PairWeights), 0 without
  std::uint32_t k; ///< the pair's entry in the particle's list
};

/// A value per listed pair, in the lists' layout (per chunk, one after another): what a pass that
/// runs many times on one set of positions computes once.
template <typename T> struct PairWeights {
  std::vector<std::vector<T>> chunks;
  /// Sized like `list`'s chunks (contents left to the caller).
  void shape_like(const NeighbourList& list) {
    chunks.resize(list.chunks.size());
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      const std::size_t n = list.chunks[c].count;
      if (chunks[c].capacity() < n) chunks[c].reserve(n + n / 8);
      chunks[c].resize(n);
    }
  }
  T* of(const NeighbourList::Range& r) { return chunks[r.chunk].data() + r.begin; }
  const T* of(const NeighbourList::Range& r) const { return chunks[r.chunk].data() + r.begin; }
  std::size_t bytes() const {
    std::size_t total = 0;
    for (const auto& c : chunks)
      total += c.capacity() * sizeof(T);
    return total;
  }
};

/// Independent sums a listed loop keeps per particle. The loop is scalar: its loads are scattered
/// by index, and on the development machine (AMD EPYC, AVX-512) a vector gather of 8 costs more
/// than 8 scalar loads (measured on a kick-like loop of 130k particles x 32 neighbours, one
/// thread: 2.95 ns per pair with omp simd gathers, 1.23 ns scalar with 4 chains, 1.88 ns with
/// one chain, whose additions wait on each other).
inline constexpr int kListChains = 4;
/// The kListChains partial sums of a listed loop (one per chain), and their total.
template <typename Real> using ChainSums = PartialSums<Real, kListChains>;
template <typename Real> using ChainSums3 = PartialSums3<ChainSums<Real>>;

namespace detail {

template <typename Index, typename Real, typename Weights, class Fn>
[[gnu::always_inline]] inline void
listed_lanes(const Index* __restrict offsets, std::uint32_t count, std::int32_t base,
             Weights weights, Real xi, Real yi, Real zi, const Real* __restrict X,
             const Real* __restrict Y, const Real* __restrict Z, Fn&& fn) {
  auto lane = [&](int l, std::uint32_t k) {
    const std::int32_t j = base + std::int32_t(offsets[k]);
    const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
    const Real r2 = dx * dx + dy * dy + dz * dz;
    Real w = Real(0);
    if constexpr (!std::is_same_v<Weights, std::nullptr_t>) w = Real(weights[k]);
    fn(l, ListedLane<Real>{dx, dy, dz, r2, std::sqrt(r2), j, w, k});
  };
  std::uint32_t k = 0;
  for (; k + kListChains <= count; k += kListChains) {
#pragma GCC unroll 4
    for (int l = 0; l < kListChains; ++l)
      lane(l, k + std::uint32_t(l));
  }
  for (int l = 0; k < count; ++k, ++l)
    lane(l, k);
}

} // namespace detail

/// The loop over one particle's listed neighbours: fn(l, lane) for each, in order, with lane l
/// = the entry's position modulo kListChains (so fn's per-lane sums are kListChains independent
/// chains) and each pair's weight from `weights` (the list's PairWeights
/// entries; nullptr: none).
template <typename Real, typename Weights, class Fn>
[[gnu::always_inline]] inline void
for_each_listed_lane(NeighbourList::Range range, Weights weights, Real xi, Real yi, Real zi,
                     const Real* __restrict X, const Real* __restrict Y, const Real* __restrict Z,
                     Fn&& fn) {
  const std::int32_t base = std::int32_t(range.base);
  if (range.wide)
    detail::listed_lanes(static_cast<const std::uint32_t*>(range.first), range.count, base, weights,
                         xi, yi, zi, X, Y, Z, fn);
  else
    detail::listed_lanes(static_cast<const std::uint16_t*>(range.first), range.count, base, weights,
                         xi, yi, zi, X, Y, Z, fn);
}

} // namespace tait::sim
