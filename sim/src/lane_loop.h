// The lane-blocked pair loop, written once for every pass (density, normals, forces).
//
// Each candidate row of a particle (a contiguous range of sorted indices, see NeighbourGrid) is
// walked in blocks of kLanes candidates; lane l of every block adds into its own partial sum
// acc[l], which lives across all rows of the particle, and the kLanes partial sums are added once
// per particle in a fixed order (lane_sum). The last block of a row reads up to kLanes - 1
// entries past the row (the columns carry zeroed padding) and masks them with a select, so there
// is no scalar remainder loop and no horizontal reduction per row: rows hold only ~20
// candidates, and per-row `omp simd reduction` epilogues cost about as much as the pair terms.
// The summation order depends only on the particle's candidate rows, never on the thread, so
// results are bit-identical for any number of threads (they may differ in the last bits between
// builds for different instruction sets). Only -fopenmp-simd is used: no OpenMP runtime, no
// threads other than TBB's.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "tait/sim/grid.h"

namespace tait::sim {

/// Candidates per block: 32 bytes of lanes (8 floats, 4 doubles), one AVX register or two SSE
/// registers; rows hold ~20 candidates, so wider blocks would waste most lanes of a row's last
/// block.
template <typename Real> inline constexpr int kLanes = static_cast<int>(32 / sizeof(Real));

/// `Width` partial sums of one particle (zeroed), kept apart so a loop's additions do not wait
/// on each other, and their total in the fixed lane order (so results do not depend on timing).
template <typename Real, int Width, std::size_t Align = alignof(Real)> struct PartialSums {
  alignas(Align) Real lane[Width] = {};
  Real sum() const {
    Real s = 0;
    for (int l = 0; l < Width; ++l)
      s += lane[l];
    return s;
  }
};
/// Three PartialSums: the partial sums of a vector quantity.
template <class Sums> struct PartialSums3 { Sums x, y, z; };

/// One partial sum per lane of the grid loop's blocks.
template <typename Real> using LaneSums = PartialSums<Real, kLanes<Real>, 64>;
template <typename Real> using LaneSums3 = PartialSums3<LaneSums<Real>>;

/// One candidate pair as a lane sees it: the offset x_i - x_j, its square and length, the
/// candidate's sorted index, and whether the lane holds a candidate at all (false: padding past
/// the end of its row, whose terms must be masked to 0).
template <typename Real> struct Lane {
  Real dx, dy, dz, r2, r;
  std::size_t j;
  bool in;
};

/// Walks the particle's candidate rows in blocks: calls block(j0, live) for each block of
/// kLanes candidates starting at sorted index j0, of which the first `live` are in the row.
/// Returns the number of candidates (what the pair counters count).
template <typename Real, class Block>
[[gnu::always_inline]] inline std::uint64_t
for_each_lane_block(const typename NeighbourGrid<Real>::CandidateRows& rows, Block&& block) {
  std::uint64_t candidates = 0;
  for (int k = 0; k < rows.count; ++k) {
    const std::uint32_t b = rows.begin[k], e = rows.end[k];
    candidates += e - b;
    for (std::uint32_t j0 = b; j0 < e; j0 += kLanes<Real>)
      block(j0, static_cast<int>(e - j0));
  }
  return candidates;
}

/// The vectorised loop over the lanes of one block: fn(lane) for lane l = 0..kLanes-1 with the
/// geometry of candidate j0 + l (positions X, Y, Z; particle at xi, yi, zi). `fn` adds into
/// per-lane sums indexed by l (never across lanes), so the loop vectorises. fn and the terms it
/// calls take the Lane by value: an object whose address is taken inside an omp simd loop is
/// privatised into a per-lane array in memory, and the loop is then no longer if-converted
/// (measured: the Mueller density and the fused pressure + viscosity loops ran scalar).
template <typename Real, class Fn>
[[gnu::always_inline]] inline void
for_each_lane(std::uint32_t j0, int live, Real xi, Real yi, Real zi, const Real* __restrict X,
              const Real* __restrict Y, const Real* __restrict Z, Fn&& fn) {
#pragma omp simd
  for (int l = 0; l < kLanes<Real>; ++l) {
    const std::size_t j = std::size_t(j0) + std::size_t(l);
    const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
    const Real r2 = dx * dx + dy * dy + dz * dz;
    fn(l, Lane<Real>{dx, dy, dz, r2, std::sqrt(r2), j, l < live});
  }
}

/// a b + c as GCC contracts it on a target with FMA instructions (one rounding), and rounded
/// twice where there are none (it contracts nothing there): for the sums of products whose
/// result must not depend on which of the products the compiler chooses to fuse (measured: moving
/// code between functions changed that choice for the pressure force's fluid and wall halves).
template <typename Real> inline Real fused_multiply_add(Real a, Real b, Real c) {
#if defined(__FMA__)
  return std::fma(a, b, c);
#else
  return a * b + c;
#endif
}

} // namespace tait::sim
