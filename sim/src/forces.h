// The force stage: every active pair term fused into one neighbour pass (fluid candidates, then
// boundary candidates), composed at compile time from the term list (effects/terms.h), so an
// absent effect costs nothing: no pass, no branch per pair. Each step dispatches once to the
// pass compiled for exactly the active effect set.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <tuple>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core.h"
#include "effects/terms.h"
#include "lane_loop.h"
#include "pressure_solver.h"

namespace tait::sim {

/// What one task of the fused pass reads: the columns, the grids and the kernels.
template <typename Real, class K> struct PassInputs {
  FluidView<Real> fluid;
  BoundaryView<Real> boundary;
  const NeighbourGrid<Real>& fluid_grid;
  const NeighbourGrid<Real>& boundary_grid;
  K kernels;
  Real radius; ///< support radius, m
};

/// The acceleration of particle `pi` from the terms Ts: their sums over its fluid candidates
/// (the fused lane loop, then the terms with lane loops of their own, block by block) and over
/// its boundary candidates, then their finishes in list order. Adds the candidates visited to
/// the pair counts.
template <typename Real, class K, class... Ts>
[[gnu::always_inline]] inline Accel<Real>
particle_acceleration(const std::tuple<Ts...>& terms, const PassInputs<Real, K>& in,
                      const Particle<Real>& pi, std::uint64_t& fluid_pairs,
                      std::uint64_t& boundary_pairs) {
  constexpr bool kFluidLanes = (Ts::fluid_pairs || ...);
  constexpr bool kFluid = kFluidLanes || (Ts::own_block || ...);
  constexpr bool kBoundary = (Ts::boundary_pairs || ...);
  constexpr bool kGradient = ((Ts::fluid_pairs && Ts::uses_gradient) || ...);
  const FluidView<Real>& f = in.fluid;
  const BoundaryView<Real>& b = in.boundary;
  TermSums<Ts...> all{{std::get<Ts>(terms).start(pi, f)...}};
  auto& sums = all.sums;
  if constexpr (kFluid) {
    typename NeighbourGrid<Real>::CandidateRows rows;
    in.fluid_grid.candidate_rows(pi.x, pi.y, pi.z, in.radius, rows);
    fluid_pairs += for_each_lane_block<Real>(rows, [&](std::uint32_t j0, int live) {
      if constexpr (kFluidLanes) {
        for_each_lane(j0, live, pi.x, pi.y, pi.z, f.x, f.y, f.z, [&](int l, Lane<Real> p) {
          Real g = 0;
          if constexpr (kGradient) g = in.kernels.gradient_factor(p.r2, p.r);
          (
              [&] {
                if constexpr (Ts::fluid_pairs)
                  std::get<Ts>(terms).fluid_lane(std::get<index_in<Ts, Ts...>()>(sums), l, p, g,
                                                 in.kernels, pi, f);
              }(),
              ...);
        });
      }
      (
          [&] {
            if constexpr (Ts::own_block)
              std::get<Ts>(terms).fluid_block(std::get<index_in<Ts, Ts...>()>(sums), j0, live,
                                              in.kernels, pi, f);
          }(),
          ...);
    });
  }
  if constexpr (kBoundary) {
    typename NeighbourGrid<Real>::CandidateRows rows;
    in.boundary_grid.candidate_rows(pi.x, pi.y, pi.z, in.radius, rows);
    boundary_pairs += for_each_lane_block<Real>(rows, [&](std::uint32_t j0, int live) {
      for_each_lane(j0, live, pi.x, pi.y, pi.z, b.x, b.y, b.z, [&](int l, Lane<Real> p) {
        (
            [&] {
              if constexpr (Ts::boundary_pairs)
                std::get<Ts>(terms).boundary_lane(std::get<index_in<Ts, Ts...>()>(sums), l, p,
                                                  in.kernels, pi, b);
            }(),
            ...);
      });
    });
  }
  Accel<Real> a;
  (std::get<Ts>(terms).finish(std::get<index_in<Ts, Ts...>()>(sums), all, a, pi), ...);
  return a;
}

/// The fused pass over the terms Ts (all active).
template <typename Real, class K, class... Ts>
void force_pass_of(SolverCore<Real>& core, const K& kernels, TermList<Ts...>) {
  // Passes of their own that some terms need first (Akinci's normals).
  (Ts::prepass(core, kernels), ...);
  FluidParticles<Real>& fl = core.fluid;
  const BoundaryParticles<Real>& bd = core.boundary;
  std::atomic<std::uint64_t> pairs_fluid{0}, pairs_boundary{0};
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, fl.n, kGrain),
      [&](const tbb::blocked_range<std::size_t>& r) {
        // The inputs, the terms (their constants) and the kernels, local to the task.
        const PassInputs<Real, K> in{{fl.x.data(), fl.y.data(), fl.z.data(), fl.vx.data(),
                                      fl.vy.data(), fl.vz.data(), fl.pterm.data(), fl.rho.data(),
                                      fl.inv_rho.data(), fl.nx.data(), fl.ny.data(), fl.nz.data()},
                                     {bd.x.data(), bd.y.data(), bd.z.data(), bd.psi.data(),
                                      bd.vx.data(), bd.vy.data(), bd.vz.data()},
                                     fl.grid,
                                     bd.grid,
                                     kernels,
                                     Real(core.H)};
        const std::tuple<Ts...> terms{Ts(core, kernels)...};
        const FluidView<Real>& f = in.fluid;
        Real* __restrict AX = fl.ax.data();
        Real* __restrict AY = fl.ay.data();
        Real* __restrict AZ = fl.az.data();
        std::uint64_t local_fluid = 0, local_boundary = 0;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Particle<Real> pi{i,       f.x[i],  f.y[i],     f.z[i],   f.vx[i],
                                  f.vy[i], f.vz[i], f.pterm[i], f.rho[i], f.inv_rho[i]};
          const Accel<Real> a = particle_acceleration(terms, in, pi, local_fluid, local_boundary);
          AX[i] = a.x, AY[i] = a.y, AZ[i] = a.z;
        }
        pairs_fluid += local_fluid;
        pairs_boundary += local_boundary;
      });
  // The evaluation counters, by the table's pairs column.
  const std::uint64_t fluid = pairs_fluid.load(), boundary = pairs_boundary.load();
  for (const EffectInfo& row : kEffectTable) {
    if (!core.has(row.effect)) continue;
    std::uint64_t& counter = core.counters.evaluations[effect_index(row.effect)];
    counter += row.pairs == EffectPairs::fluid      ? fluid
               : row.pairs == EffectPairs::boundary ? boundary
                                                    : std::uint64_t(fl.n);
  }
}

/// The pass compiled for the pair-effect set `Mask` (closed under the table's requirements).
template <typename Real, class K, PressureForm F, unsigned Mask>
void force_pass(SolverCore<Real>& core, const K& kernels) {
  force_pass_of(core, kernels, typename ActiveTerms<Mask, PairTerms<Real, K, F>>::type{});
}

template <typename Real, class K> using ForcePass = void (*)(SolverCore<Real>&, const K&);

template <typename Real, class K, PressureForm F, std::size_t... I>
constexpr std::array<ForcePass<Real, K>, sizeof...(I)> make_force_table(std::index_sequence<I...>) {
  // Sets the scene parser refuses (a term without its requirement) reuse the pass without it.
  return {{&force_pass<Real, K, F, close_requirements(unpack_pair_effects(unsigned(I)))>...}};
}

/// The force stage: the fused pass for the active effect set and the scene's kernel set and
/// pressure form.
template <typename Real> void force_stage(SolverCore<Real>& core) {
  with_kernels(core, [&](const auto& kernels) {
    using K = std::decay_t<decltype(kernels)>;
    constexpr std::size_t kPasses = std::size_t(1) << kPairEffectCount;
    static constexpr std::array<ForcePass<Real, K>, kPasses> average =
        make_force_table<Real, K, PressureForm::average>(std::make_index_sequence<kPasses>{});
    static constexpr std::array<ForcePass<Real, K>, kPasses> weighted =
        make_force_table<Real, K, PressureForm::density_weighted>(
            std::make_index_sequence<kPasses>{});
    const unsigned mask =
        core.active | (core.pressure->pressure_in_force_pass() ? kPressureForceBit : 0u);
    const unsigned index = pack_pair_effects(mask);
    (core.density_weighted() ? weighted : average)[index](core, kernels);
  });
}

} // namespace tait::sim
