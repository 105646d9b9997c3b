// The neighbours stage: a stable counting sort of the fluid particles by grid cell every step
// (NeighbourGrid, grid.h), then a gather of every particle column into the new order, so that
// the pair loops walk contiguous, cell-sorted arrays.
#pragma once

#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core.h"

namespace tait::sim {

/// column[i] = column[order[i]] for the first n entries, through `scratch` (which becomes the
/// old column: the two swap).
template <typename T>
void gather(Column<T>& column, Column<T>& scratch, const Column<std::uint32_t>& order_column,
            std::size_t n) {
  const std::uint32_t* __restrict order = order_column.data();
  const T* __restrict src = column.data();
  T* __restrict dst = scratch.data();
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain * 8),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        dst[i] = src[order[i]];
                    });
  // Both buffers were allocated with distinct page offsets, so after the swap they still are.
  column.swap(scratch);
}

/// Sorts the fluid by cell and binds the grid to the sorted positions. The accelerations and
/// derived columns are not carried along: the density and force stages that follow recompute
/// them.
template <typename Real> void sort_by_cell(SolverCore<Real>& core) {
  FluidParticles<Real>& f = core.fluid;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i)
                        f.keys[i] = f.grid.key_of(f.x[i], f.y[i], f.z[i]);
                    });
  f.grid.sort(f.keys.data(), f.n, f.order.data());
  for (Column<Real>* c : {&f.x, &f.y, &f.z, &f.vx, &f.vy, &f.vz})
    gather(*c, f.scratch, f.order, f.n);
  for (std::size_t k = 0; k < f.solver_state_count; ++k)
    gather(f.solver_state[k], f.scratch, f.order, f.n);
  gather(f.id, f.iscratch, f.order, f.n);
  f.grid.attach(f.x.data(), f.y.data(), f.z.data(), Real(core.H));
}

} // namespace tait::sim
