// The neighbour passes of DFSPH's solves (Bender & Koschier 2015, 2017) over the neighbour lists
// of the step (neighbour_lists.h), fluid and, with walls, boundary neighbours (Akinci et al. 2012:
// boundary particle b of volume psi_b / rho0 at rest):
//   listed_density_pass rho_i as density.h sums it, and each pair's gradient factor g(r_ij)
//                       (psi_b g(r_ib) for walls), stored for the passes below (PairGradients):
//                       they run 10-15 times a step on the same positions, and the stored
//                       factor saves each pair its square root, division and kernel branches
//                       (measured on corner_dam_break_preview's first 0.5 s: 3.0 s against 5.4 s;
//                       the cost is 4 bytes per listed pair, ~125 B per particle)
//   factor_pass         alpha_i = rho_i / (|sum_j m grad W_ij + sum_b psi_b grad W_ib|^2
//                                          + sum_j |m grad W_ij|^2)          (2017 eq. 11)
//   density_rate_pass   S_i = m sum_j (v_i - v_j).grad W_ij + sum_b psi_b (v_i - v_b).grad W_ib,
//   the
//                       density's rate of change (2017 eq. 9), handed to a per-particle rule
//                       whose results are summed deterministically
//   pressure_kick_pass  v_i -= dt (m sum_j (K_i + K_j) grad W_ij + K_i sum_b psi_b grad W_ib),
//                       K = kappa / rho of the iteration (2017 eqs. 10, 12 with the boundary's
//                       term of Akinci et al. 2012 eq. 10)
// All three with the kernel set's pressure gradient (Mueller's spiky too: measured in the
// hydrostatic tank, poly6's gradient in the rate and the factor leaves the fluid 11% expanded or
// shaking at 76% of its peak kinetic energy, the spiky throughout at 27%).
#pragma once

#include <algorithm>
#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "core.h"
#include "effects/term.h"
#include "neighbour_lists.h"

namespace tait::sim {

/// The gradient factors g(r_ij) of the listed pairs (fluid), psi_b g(r_ib) (walls): computed
/// once per step with the density, read by every pass until the next drift.
template <typename Real> struct PairGradients {
  PairWeights<Real> fluid, walls;
  std::size_t bytes() const { return fluid.bytes() + walls.bytes(); }
};

/// The columns a DFSPH pass reads, local to its task.
template <typename Real> struct DfsphView {
  const Real* __restrict x;
  const Real* __restrict y;
  const Real* __restrict z;
  BoundaryView<Real> walls; ///< the boundary particles, as the force pass sees them
  explicit DfsphView(const SolverCore<Real>& core)
      : x(core.fluid.x.data()), y(core.fluid.y.data()),
        z(core.fluid.z.data()), walls{core.boundary.x.data(),  core.boundary.y.data(),
                                      core.boundary.z.data(),  core.boundary.psi.data(),
                                      core.boundary.vx.data(), core.boundary.vy.data(),
                                      core.boundary.vz.data()} {}

  /// fluid(l, lane) over particle i's listed fluid neighbours, then, with walls, wall(l, lane)
  /// over its boundary neighbours, in kListChains sums (neighbour_lists.h); with `gradients`, each
  /// lane's weight is the pair's stored gradient factor.
  template <bool kWalls, class FluidLane, class WallLane>
  [[gnu::always_inline]] void lanes(const NeighbourLists& lists,
                                    const PairGradients<Real>* gradients, std::size_t i, Real xi,
                                    Real yi, Real zi, FluidLane&& fluid, WallLane&& wall) const {
    const NeighbourList::Range fr = lists.fluid.of(i);
    if (gradients)
      for_each_listed_lane(fr, gradients->fluid.of(fr), xi, yi, zi, x, y, z, fluid);
    else
      for_each_listed_lane(fr, nullptr, xi, yi, zi, x, y, z, fluid);
    if constexpr (kWalls) {
      const NeighbourList::Range wr = lists.walls.of(i);
      if (gradients)
        for_each_listed_lane(wr, gradients->walls.of(wr), xi, yi, zi, walls.x, walls.y, walls.z,
                             wall);
      else
        for_each_listed_lane(wr, nullptr, xi, yi, zi, walls.x, walls.y, walls.z, wall);
    }
  }
};

/// The density stage over the lists: rho_i = m (W(0) + sum_j W_ij) + sum_b psi_b W_ib (density.h
/// sums the same terms over the grid's candidates); counts the listed pairs.
template <typename Real, class K, bool kWalls>
void listed_density_pass(SolverCore<Real>& core, const NeighbourLists& lists, const K& kernels,
                         PairGradients<Real>& gradients) {
  FluidParticles<Real>& f = core.fluid;
  const Real m = Real(core.mass), self = kernels.density(Real(0), Real(0));
  gradients.fluid.shape_like(lists.fluid);
  if (kWalls) gradients.walls.shape_like(lists.walls);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      const DfsphView<Real> d(core);
                      const K kern = kernels;
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        ChainSums<Real> s, w;
                        Real* __restrict gf = gradients.fluid.of(lists.fluid.of(i));
                        Real* __restrict gw =
                            kWalls ? gradients.walls.of(lists.walls.of(i)) : nullptr;
                        d.template lanes<kWalls>(
                            lists, nullptr, i, d.x[i], d.y[i], d.z[i],
                            [&](int l, ListedLane<Real> p) {
                              s.lane[l] += kern.density(p.r2, p.r);
                              gf[p.k] = kern.gradient_factor(p.r2, p.r);
                            },
                            [&](int l, ListedLane<Real> p) {
                              const Real psi = d.walls.psi[p.j];
                              w.lane[l] += psi * kern.density(p.r2, p.r);
                              gw[p.k] = psi * kern.gradient_factor(p.r2, p.r);
                            });
                        const Real rho = m * (self + s.sum()) + w.sum();
                        f.rho[i] = rho;
                        f.inv_rho[i] = Real(1) / rho;
                      }
                    });
  core.counters.density_pairs += lists.fluid.entries() + lists.walls.entries();
}

template <typename Real, bool kWalls>
void factor_pass(SolverCore<Real>& core, const NeighbourLists& lists,
                 const PairGradients<Real>& gradients) {
  FluidParticles<Real>& f = core.fluid;
  const Real m = Real(core.mass);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, f.n, kGrain),
      [&](const tbb::blocked_range<std::size_t>& r) {
        const DfsphView<Real> d(core);
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Real xi = d.x[i], yi = d.y[i], zi = d.z[i];
          ChainSums3<Real> s, w;
          ChainSums<Real> squares;
          d.template lanes<kWalls>(
              lists, &gradients, i, xi, yi, zi,
              [&](int l, ListedLane<Real> p) {
                const Real g = p.weight;
                s.x.lane[l] += g * p.dx, s.y.lane[l] += g * p.dy, s.z.lane[l] += g * p.dz;
                squares.lane[l] += g * g * p.r2;
              },
              [&](int l, ListedLane<Real> p) {
                const Real g = p.weight;
                w.x.lane[l] += g * p.dx, w.y.lane[l] += g * p.dy, w.z.lane[l] += g * p.dz;
              });
          const Real gx = m * s.x.sum() + w.x.sum();
          const Real gy = m * s.y.sum() + w.y.sum();
          const Real gz = m * s.z.sum() + w.z.sum();
          const Real denominator = gx * gx + gy * gy + gz * gz + m * m * squares.sum();
          // A particle alone has no gradient to push with: no pressure for it.
          f.alpha[i] = denominator > Real(0) ? f.rho[i] / denominator : Real(0);
        }
      });
}

/// The sum (or, once divided, the mean) and the largest of a solve's per-particle errors.
struct SolveError {
  double mean = 0;
  double largest = 0;
};

/// For every fluid particle, rule(i, S_i, neighbours) with S_i the density's rate of change
/// (kg/m^3/s) and the number of fluid and boundary neighbours within the support radius; returns
/// the sum and the largest of the rule's results (a deterministic reduction: the same for any
/// thread count).
template <typename Real, bool kWalls, class Rule>
SolveError density_rate_pass(SolverCore<Real>& core, const NeighbourLists& lists,
                             const PairGradients<Real>& gradients, Rule&& rule) {
  FluidParticles<Real>& f = core.fluid;
  const Real m = Real(core.mass);
  const bool moving_walls = !core.bodies.empty();
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, f.n, kReduceGrain), SolveError{},
      [&](const tbb::blocked_range<std::size_t>& r, SolveError total) {
        const DfsphView<Real> d(core);
        const Real* __restrict VX = f.vx.data();
        const Real* __restrict VY = f.vy.data();
        const Real* __restrict VZ = f.vz.data();
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const Real xi = d.x[i], yi = d.y[i], zi = d.z[i];
          const Real vxi = VX[i], vyi = VY[i], vzi = VZ[i];
          ChainSums<Real> rate, wall;
          const auto fluid_lane = [&](int l, ListedLane<Real> p) {
            const Real g = p.weight;
            const Real dv =
                (vxi - VX[p.j]) * p.dx + (vyi - VY[p.j]) * p.dy + (vzi - VZ[p.j]) * p.dz;
            rate.lane[l] += g * dv;
          };
          if (moving_walls) // (v_i - v_b): the walls' own velocity (moving colliders)
            d.template lanes<kWalls>(
                lists, &gradients, i, xi, yi, zi, fluid_lane, [&](int l, ListedLane<Real> p) {
                  const Real dv = (vxi - d.walls.vx[p.j]) * p.dx + (vyi - d.walls.vy[p.j]) * p.dy +
                                  (vzi - d.walls.vz[p.j]) * p.dz;
                  wall.lane[l] += p.weight * dv;
                });
          else
            d.template lanes<kWalls>(lists, &gradients, i, xi, yi, zi, fluid_lane,
                                     [&](int l, ListedLane<Real> p) {
                                       const Real dv = vxi * p.dx + vyi * p.dy + vzi * p.dz;
                                       wall.lane[l] += p.weight * dv;
                                     });
          const double S = double(m * rate.sum() + wall.sum());
          // The particle itself, its fluid and its boundary neighbours.
          const std::uint32_t walls = kWalls ? lists.walls.of(i).count : 0u;
          const double e = rule(i, S, static_cast<int>(1 + lists.fluid.of(i).count + walls));
          total.mean += e;
          total.largest = std::max(total.largest, e);
        }
        return total;
      },
      [](SolveError a, const SolveError& b) {
        a.mean += b.mean;
        a.largest = std::max(a.largest, b.largest);
        return a;
      });
}

/// The velocity correction of pressures K = kappa / rho (FluidParticles::solve_scratch), applied
/// over dt; `accumulate(i)` is called after particle i's update (the solvers sum their kappa).
template <typename Real, bool kWalls, class Accumulate>
void pressure_kick_pass(SolverCore<Real>& core, const NeighbourLists& lists,
                        const PairGradients<Real>& gradients, Real dt, Accumulate&& accumulate) {
  FluidParticles<Real>& f = core.fluid;
  const Real m = Real(core.mass);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      const DfsphView<Real> d(core);
                      const Real* __restrict KAPPA = f.solve_scratch.data();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const Real xi = d.x[i], yi = d.y[i], zi = d.z[i], ki = KAPPA[i];
                        ChainSums3<Real> s, w;
                        d.template lanes<kWalls>(
                            lists, &gradients, i, xi, yi, zi,
                            [&](int l, ListedLane<Real> p) {
                              const Real t = (ki + KAPPA[p.j]) * p.weight;
                              s.x.lane[l] += t * p.dx, s.y.lane[l] += t * p.dy,
                                  s.z.lane[l] += t * p.dz;
                            },
                            [&](int l, ListedLane<Real> p) {
                              const Real t = p.weight;
                              w.x.lane[l] += t * p.dx, w.y.lane[l] += t * p.dy,
                                  w.z.lane[l] += t * p.dz;
                            });
                        f.vx[i] -= dt * (m * s.x.sum() + ki * w.x.sum());
                        f.vy[i] -= dt * (m * s.y.sum() + ki * w.y.sum());
                        f.vz[i] -= dt * (m * s.z.sum() + ki * w.z.sum());
                        accumulate(i);
                      }
                    });
}

} // namespace tait::sim
