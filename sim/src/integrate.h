// The integrate stage. WCSPH's kick-drift-kick leapfrog (e.g. Monaghan 2005 sec. 9 / Verlet),
//   v += a dt/2; x += v dt   (kick_and_drift: with the container's clamps, block by block)
//   ... neighbours, density, pressure solve, forces ...
//   v += a dt/2              (kick with dt/2)
// and DFSPH's semi-implicit Euler: v += a dt (kick), the solve, x += v dt (drift).
#pragma once

#include <atomic>
#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "boundaries.h"
#include "core.h"

namespace tait::sim {

/// v += a dt/2, x += v dt, then the container's clamps and open-face marks (boundaries.h) on the
/// same block while it is in cache. Adds the clamps to the counters.
template <typename Real> void kick_and_drift(SolverCore<Real>& core, Real dt) {
  FluidParticles<Real>& f = core.fluid;
  const Real half = Real(0.5) * dt;
  std::atomic<std::uint64_t> clamps{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      Real* __restrict X = f.x.data();
                      Real* __restrict Y = f.y.data();
                      Real* __restrict Z = f.z.data();
                      Real* __restrict VX = f.vx.data();
                      Real* __restrict VY = f.vy.data();
                      Real* __restrict VZ = f.vz.data();
                      const Real* __restrict AX = f.ax.data();
                      const Real* __restrict AY = f.ay.data();
                      const Real* __restrict AZ = f.az.data();
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        VX[i] += half * AX[i];
                        VY[i] += half * AY[i];
                        VZ[i] += half * AZ[i];
                        X[i] += dt * VX[i];
                        Y[i] += dt * VY[i];
                        Z[i] += dt * VZ[i];
                      }
                      const std::uint64_t local = clamp_to_container(core, r.begin(), r.end());
                      if (local) clamps += local;
                    });
  core.counters.wall_clamps += clamps.load();
}

/// v += a dt (DFSPH's prediction with the non-pressure accelerations).
template <typename Real> void kick(SolverCore<Real>& core, Real dt) {
  FluidParticles<Real>& f = core.fluid;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        f.vx[i] += dt * f.ax[i];
                        f.vy[i] += dt * f.ay[i];
                        f.vz[i] += dt * f.az[i];
                      }
                    });
}

/// x += v dt, then the container's clamps and open-face marks on the same block. Adds the clamps
/// to the counters.
template <typename Real> void drift(SolverCore<Real>& core, Real dt) {
  FluidParticles<Real>& f = core.fluid;
  std::atomic<std::uint64_t> clamps{0};
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        f.x[i] += dt * f.vx[i];
                        f.y[i] += dt * f.vy[i];
                        f.z[i] += dt * f.vz[i];
                      }
                      const std::uint64_t local = clamp_to_container(core, r.begin(), r.end());
                      if (local) clamps += local;
                    });
  core.counters.wall_clamps += clamps.load();
}

} // namespace tait::sim
