// Diagnostics of the state: the per-frame statistics of run.json, the extremes the time step
// needs, and the finite check that stops a run before a bad frame is written. All sums are
// deterministic reductions (a fixed split tree), so they are the same for any thread count.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "tait/errors.h"

#include "boundaries.h"
#include "core.h"

namespace tait::sim {

template <typename Real> StateStats state_stats(const SolverCore<Real>& core) {
  struct Acc {
    double compression = 0, max_error = -std::numeric_limits<double>::infinity();
    double min_ratio = std::numeric_limits<double>::infinity();
    double v2max = 0, ke = 0, pe = 0, px = 0, py = 0, pz = 0;
    std::size_t escaped = 0;
  };
  const FluidParticles<Real>& f = core.fluid;
  const double inv_rho0 = 1.0 / core.rho0;
  const Vec3 g = core.scene.gravity;
  const bool gravity = core.scene.effects.has(Effect::gravity);
  const Acc total = tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, f.n, kReduceGrain), Acc{},
      [&](const tbb::blocked_range<std::size_t>& r, Acc a) {
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double ratio = double(f.rho[i]) * inv_rho0;
          a.compression += std::max(ratio - 1.0, 0.0);
          a.max_error = std::max(a.max_error, ratio - 1.0);
          a.min_ratio = std::min(a.min_ratio, ratio);
          const double vx = f.vx[i], vy = f.vy[i], vz = f.vz[i];
          const double v2 = vx * vx + vy * vy + vz * vz;
          a.v2max = std::max(a.v2max, v2);
          a.ke += v2;
          a.px += vx, a.py += vy, a.pz += vz;
          if (gravity)
            a.pe -= g[0] * double(f.x[i]) + g[1] * double(f.y[i]) + g[2] * double(f.z[i]);
          if (outside(core, i)) ++a.escaped;
        }
        return a;
      },
      [](Acc a, const Acc& b) {
        a.compression += b.compression;
        a.max_error = std::max(a.max_error, b.max_error);
        a.min_ratio = std::min(a.min_ratio, b.min_ratio);
        a.v2max = std::max(a.v2max, b.v2max);
        a.ke += b.ke, a.pe += b.pe;
        a.px += b.px, a.py += b.py, a.pz += b.pz;
        a.escaped += b.escaped;
        return a;
      });
  StateStats s;
  s.time = core.time;
  if (f.n > 0) {
    s.density_error_mean = total.compression / double(f.n);
    s.density_error_max = total.max_error;
    s.density_ratio_min = total.min_ratio;
  }
  const double m = core.mass;
  s.max_speed = std::sqrt(total.v2max);
  s.kinetic_energy = 0.5 * m * total.ke;
  s.potential_energy = m * total.pe;
  s.momentum = {m * total.px, m * total.py, m * total.pz};
  s.escaped = total.escaped;
  s.particles = f.n;
  return s;
}

/// Largest |v|^2 and |a|^2, and whether any value is not finite.
struct Extremes {
  double v2max = 0, a2max = 0, rho_max = 0;
  bool bad = false;
};

template <typename Real> Extremes reduce_extremes(const SolverCore<Real>& core) {
  const FluidParticles<Real>& f = core.fluid;
  return tbb::parallel_deterministic_reduce(
      tbb::blocked_range<std::size_t>(0, f.n, kReduceGrain), Extremes{},
      [&](const tbb::blocked_range<std::size_t>& r, Extremes e) {
        Real v2 = 0, a2 = 0, rho = 0, sum = 0;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          v2 = std::max(v2, f.vx[i] * f.vx[i] + f.vy[i] * f.vy[i] + f.vz[i] * f.vz[i]);
          a2 = std::max(a2, f.ax[i] * f.ax[i] + f.ay[i] * f.ay[i] + f.az[i] * f.az[i]);
          rho = std::max(rho, f.rho[i]);
          // Any NaN or infinity makes the sum non-finite.
          sum += (f.x[i] + f.y[i] + f.z[i]) * Real(0) + f.rho[i] * Real(0) + f.pterm[i] * Real(0) +
                 (f.ax[i] + f.ay[i] + f.az[i] + f.vx[i] + f.vy[i] + f.vz[i]) * Real(0);
        }
        e.v2max = std::max(e.v2max, double(v2));
        e.a2max = std::max(e.a2max, double(a2));
        e.rho_max = std::max(e.rho_max, double(rho));
        e.bad = e.bad || !std::isfinite(sum);
        return e;
      },
      [](Extremes a, const Extremes& b) {
        a.v2max = std::max(a.v2max, b.v2max);
        a.a2max = std::max(a.a2max, b.a2max);
        a.rho_max = std::max(a.rho_max, b.rho_max);
        a.bad = a.bad || b.bad;
        return a;
      });
}

/// Stores the extremes the next time step needs.
template <typename Real> void take_extremes(SolverCore<Real>& core, const Extremes& e) {
  core.v2max = e.v2max;
  core.a2max = e.a2max;
  core.rho_max = e.rho_max;
}

/// Throws RunError naming the step, the particle with the smallest id that has a non-finite
/// value, and the first quantity at fault.
template <typename Real> [[noreturn]] void report_non_finite(const SolverCore<Real>& core) {
  const FluidParticles<Real>& f = core.fluid;
  std::size_t worst = f.n;
  const char* quantity = "";
  auto check = [](Real v) { return !std::isfinite(v); };
  for (std::size_t i = 0; i < f.n; ++i) {
    const char* q = nullptr;
    if (check(f.x[i]) || check(f.y[i]) || check(f.z[i]))
      q = "position";
    else if (check(f.vx[i]) || check(f.vy[i]) || check(f.vz[i]))
      q = "velocity";
    else if (check(f.rho[i]))
      q = "density";
    else if (check(f.pterm[i]))
      q = "pressure";
    else if (check(f.ax[i]) || check(f.ay[i]) || check(f.az[i]))
      q = "acceleration";
    if (q && (worst == f.n || f.id[i] < f.id[worst])) worst = i, quantity = q;
  }
  std::ostringstream msg;
  msg << "scene " << core.scene.name << ": step " << core.steps << " (t = " << core.time
      << " s): particle " << (worst < f.n ? f.id[worst] : -1) << ": " << quantity
      << " is not finite (NaN or infinity); the simulation stopped, no frame after the last "
         "good one was written";
  throw RunError(msg.str());
}

} // namespace tait::sim
