// The density stage: rho_i by summation over fluid neighbours, self term included (Mueller et al.
// 2003 eq. 3), plus the boundary particles' contribution sum_b psi_b W_ib (Akinci et al. 2012
// eq. 6) with walls; and 1/rho_i, which the force terms read.
#pragma once

#include <atomic>
#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core.h"
#include "lane_loop.h"

namespace tait::sim {

template <typename Real, class K, bool kWalls>
void density_pass(SolverCore<Real>& core, const K& kernels) {
  FluidParticles<Real>& f = core.fluid;
  const BoundaryParticles<Real>& b = core.boundary;
  const Real m = Real(core.mass), radius = Real(core.H);
  std::atomic<std::uint64_t> pairs{0};
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, f.n, kGrain),
      [&](const tbb::blocked_range<std::size_t>& r) {
        const Real* __restrict X = f.x.data();
        const Real* __restrict Y = f.y.data();
        const Real* __restrict Z = f.z.data();
        const Real* __restrict BX = b.x.data();
        const Real* __restrict BY = b.y.data();
        const Real* __restrict BZ = b.z.data();
        const Real* __restrict BPSI = b.psi.data();
        std::uint64_t local_pairs = 0;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Real xi = X[i], yi = Y[i], zi = Z[i];
          LaneSums<Real> fluid;
          typename NeighbourGrid<Real>::CandidateRows rows;
          f.grid.candidate_rows(xi, yi, zi, radius, rows);
          local_pairs += for_each_lane_block<Real>(rows, [&](std::uint32_t j0, int live) {
            for_each_lane(j0, live, xi, yi, zi, X, Y, Z, [&](int l, Lane<Real> p) {
              const Real w = kernels.density(p.r2, p.r);
              fluid.lane[l] += p.in ? w : Real(0);
            });
          });
          Real rho = m * fluid.sum();
          if constexpr (kWalls) {
            LaneSums<Real> wall;
            typename NeighbourGrid<Real>::CandidateRows brows;
            b.grid.candidate_rows(xi, yi, zi, radius, brows);
            local_pairs += for_each_lane_block<Real>(brows, [&](std::uint32_t j0, int live) {
              for_each_lane(j0, live, xi, yi, zi, BX, BY, BZ, [&](int l, Lane<Real> p) {
                const Real w = BPSI[p.j] * kernels.density(p.r2, p.r);
                wall.lane[l] += p.in ? w : Real(0);
              });
            });
            rho += wall.sum();
          }
          f.rho[i] = rho;
          f.inv_rho[i] = Real(1) / rho;
        }
        pairs += local_pairs;
      });
  core.counters.density_pairs += pairs.load();
}

/// The density stage for the scene's kernel set, with the boundary's contribution when walls
/// are on.
template <typename Real> void density_stage(SolverCore<Real>& core) {
  with_kernels(core, [&](const auto& kernels) {
    using K = std::decay_t<decltype(kernels)>;
    if (core.has(Effect::walls))
      density_pass<Real, K, true>(core, kernels);
    else
      density_pass<Real, K, false>(core, kernels);
  });
}

} // namespace tait::sim
