// Start-up relaxation of overlapping particles, and the spreading of coincident ones.
//
// Fluid handed to the solver overlapping (particles placed on a wall's boundary layer, piles
// spread by separate_coincident, user point sets) starts at up to several times rest density;
// the Tait pressure k((rho/rho0)^7-1) there is hundreds of times the stiffness and the blast
// throws the fluid about at many times the speed the stiffness was chosen for (measured:
// 24 m/s and 36% compression for a scene designed for 2.8 m/s). When any particle starts above
// kRelaxTrigger rho0, the solver first takes pseudo-steps with only the effects whose
// kEffectTable row is in_relaxation (no gravity, no surface tension) and the velocities zeroed
// before each (a gradient descent on the pressure energy: each moves a particle by
// a dt^2 / 2), until every particle is within kRelaxTarget rho0 or kMaxRelaxSteps were taken.
// Then time, step count and velocities are as handed over, every effect is back, and
// counters().relaxation_steps tells what was done. Sampled scenes start within 0.5% of rest
// density and never trigger it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include "tait/numbers.h"

#include "core.h"
#include "step.h"

namespace tait::sim {

// Triggered when a particle starts above this density ratio, the hard-case band's upper end
// (a sampled scene starts within 1.005).
inline constexpr double kRelaxTrigger = 1.3;
// ... and run until every particle is within this ratio: the 1% compression of a typical
// density_error (the pressure there is 7% of the stiffness, no blast).
inline constexpr double kRelaxTarget = 1.01;
// Most pseudo-steps it may take: at the force limit a step moves the most compressed particle
// by 0.03 h, so 2000 steps can carry it some 30 spacings, far more than any overlap needs.
inline constexpr std::uint64_t kMaxRelaxSteps = 2000;

/// Effects the relaxation composes (kEffectTable's in_relaxation).
inline constexpr unsigned kRelaxationEffects =
    effects_where([](const EffectInfo& e) { return e.in_relaxation; });

template <typename Real> double largest_density_ratio(const SolverCore<Real>& core) {
  const FluidParticles<Real>& f = core.fluid;
  return tbb::parallel_deterministic_reduce(
             tbb::blocked_range<std::size_t>(0, f.n, kReduceGrain), 0.0,
             [&](const tbb::blocked_range<std::size_t>& r, double m) {
               for (std::size_t i = r.begin(); i != r.end(); ++i)
                 m = std::max(m, double(f.rho[i]));
               return m;
             },
             [](double a, double b) { return std::max(a, b); }) /
         core.rho0;
}

template <typename Real> void relax_overlaps(SolverCore<Real>& core) {
  FluidParticles<Real>& f = core.fluid;
  if (!core.has(Effect::pressure) || f.n == 0) return;
  if (!(largest_density_ratio(core) > kRelaxTrigger)) return; // NaN: left to the first step
  std::vector<Real> v0(3 * f.id_limit, Real(0));
  for (std::size_t i = 0; i < f.n; ++i) {
    v0[3 * f.id[i]] = f.vx[i];
    v0[3 * f.id[i] + 1] = f.vy[i];
    v0[3 * f.id[i] + 2] = f.vz[i];
  }
  const WorkCounters saved = core.counters;
  const double time = core.time;
  const std::uint64_t steps = core.steps;
  const unsigned effects = core.active;
  core.active &= kRelaxationEffects;
  core.relaxing = true; // no emission in pseudo-steps
  std::uint64_t taken = 0;
  for (; taken < kMaxRelaxSteps && largest_density_ratio(core) > kRelaxTarget; ++taken) {
    std::fill(f.vx.data(), f.vx.data() + f.n, Real(0));
    std::fill(f.vy.data(), f.vy.data() + f.n, Real(0));
    std::fill(f.vz.data(), f.vz.data() + f.n, Real(0));
    core.v2max = 0;
    StepLimit limit;
    do_step(core, choose_dt(core, limit));
  }
  core.relaxing = false;
  core.active = effects;
  // A particle the pseudo-steps pushed out through an open face stays removed and counted.
  const std::uint64_t removed = core.counters.removed;
  core.steps = steps;
  core.time = time;
  for (std::size_t i = 0; i < f.n; ++i) {
    f.vx[i] = v0[3 * f.id[i]];
    f.vy[i] = v0[3 * f.id[i] + 1];
    f.vz[i] = v0[3 * f.id[i] + 2];
  }
  // The pressure solver starts afresh (DFSPH: no warm start from the pseudo-steps' pressures).
  core.last_dt = 0;
  core.pressure_interval = 0;
  for (std::size_t k = 0; k < f.solver_state_count; ++k)
    std::fill(f.solver_state[k].data(), f.solver_state[k].data() + f.n, Real(0));
  evaluate_forces(core);
  core.counters = saved;
  core.counters.relaxation_steps = taken;
  core.counters.removed = removed;
  take_extremes(core, reduce_extremes(core));
}

// Particles handed over at exactly the same position would never separate: every pair term
// is along x_i - x_j = 0, and identical particles feel identical forces from the rest. The
// k-th duplicate of a position (k >= 1, in sorted order) is moved to a point of a Fibonacci
// spiral at radius s (3k / 4 pi)^(1/3), the radius of k particles' rest volume, so a pile of
// duplicates starts spread over about the volume it would fill. Returns whether any moved.
template <typename Real> bool separate_coincident(SolverCore<Real>& core) {
  FluidParticles<Real>& f = core.fluid;
  std::vector<std::uint32_t> rank(f.n, 0);
  bool any = false;
  for (std::size_t i = 0; i < f.n; ++i)
    f.grid.for_each_neighbour(i, [&](std::size_t j, Real r2) {
      if (j < i && r2 == Real(0)) ++rank[i], any = true;
    });
  if (!any) return false;
  const double s = core.scene.particle_spacing;
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  for (std::size_t i = 0; i < f.n; ++i) {
    if (rank[i] == 0) continue;
    const double k = rank[i];
    const double radius = s * std::cbrt(3.0 * k / (4.0 * kPi));
    const double cz = 1.0 - 2.0 * std::fmod(k * 0.6180339887498949, 1.0);
    const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz)), phi = golden * k;
    f.x[i] = Real(double(f.x[i]) + radius * sz * std::cos(phi));
    f.y[i] = Real(double(f.y[i]) + radius * sz * std::sin(phi));
    f.z[i] = Real(double(f.z[i]) + radius * cz);
  }
  return true;
}

} // namespace tait::sim
