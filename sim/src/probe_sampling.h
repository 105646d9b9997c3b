// The probes' measurements on the solver's state (scene "probes", docs/scene-format.md
// "Probes"): the pressure at a point, a height gauge and the fluid body's front. advance_to
// (step.h) accumulates the pressure probes after every step and takes a sample at every
// k / probe_rate; each sample is a ProbeSample (tait/sim/probes.h).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "tait/sim/probes.h"

#include "core.h"
#include "pressure_solver.h"

namespace tait::sim {

/// Resolution of the height gauge's scan along its line, in particle spacings: the colour field
/// is sampled every quarter spacing and the crossing of 1/2 interpolated linearly between two
/// samples (the surface's own fuzz, the kernel deficit over ~1 spacing, is larger).
inline constexpr double kGaugeStep = 0.25;
/// The colour-field level of the free surface (the reconstruction's c = 1/2 as well).
inline constexpr double kSurfaceLevel = 0.5;

/// Shepard-normalised kernel average of the fluid's step pressures (PressureSolver::
/// step_pressure) at a local point: sum_j p_j V_j W_j / sum_j V_j W_j with V_j = m / rho_j over
/// the fluid within a support radius (Shepard 1968; the normalisation keeps a point on a wall,
/// whose kernel is half empty, from reading half the pressure). 0 with no fluid there.
template <typename Real> double shepard_pressure(const SolverCore<Real>& core, const Vec3& local) {
  const FluidParticles<Real>& f = core.fluid;
  const double H2 = core.H * core.H;
  double weighted = 0, weights = 0;
  f.grid.for_each_candidate_range(
      Real(local[0]), Real(local[1]), Real(local[2]), [&](std::uint32_t begin, std::uint32_t end) {
        for (std::uint32_t j = begin; j < end; ++j) {
          const double dx = double(f.x[j]) - local[0], dy = double(f.y[j]) - local[1],
                       dz = double(f.z[j]) - local[2];
          const double r2 = dx * dx + dy * dy + dz * dz;
          if (r2 >= H2) continue;
          const double w = density_kernel_value(core, r2) * double(f.inv_rho[j]);
          weighted += w * core.pressure->step_pressure(core, j);
          weights += w;
        }
      });
  return weights > 0 ? weighted / weights : 0.0;
}

/// The height gauge at local (x, z): the highest point of the vertical line where the fluid's
/// colour field c = sum_j V_j W_j falls to 1/2 (linear between samples kGaugeStep spacings
/// apart), in m above the container floor; 0 when c never reaches 1/2 (a dry gauge, or a film
/// thinner than about a spacing, or spray: a lone particle's own c is 1/pi).
template <typename Real> double gauge_height(const SolverCore<Real>& core, double x, double z) {
  const FluidParticles<Real>& f = core.fluid;
  const double H = core.H, H2 = H * H, step = kGaugeStep * core.scene.particle_spacing;
  const double bottom = -H, top = core.extent[1] + H;
  const std::size_t samples = static_cast<std::size_t>(std::ceil((top - bottom) / step)) + 1;
  std::vector<double> colour(samples, 0.0);
  const std::array<Real, 3> lower{Real(x - H), Real(bottom), Real(z - H)};
  const std::array<Real, 3> upper{Real(x + H), Real(top), Real(z + H)};
  f.grid.for_each_range_in_box(lower, upper, [&](std::uint32_t begin, std::uint32_t end) {
    for (std::uint32_t j = begin; j < end; ++j) {
      const double dx = double(f.x[j]) - x, dz = double(f.z[j]) - z;
      const double d2 = dx * dx + dz * dz;
      if (d2 >= H2) continue;
      const double y = double(f.y[j]), volume = core.mass * double(f.inv_rho[j]);
      const double reach = std::sqrt(H2 - d2);
      const long first = std::max(0L, long(std::ceil((y - reach - bottom) / step)));
      const long last = std::min(long(samples) - 1, long(std::floor((y + reach - bottom) / step)));
      for (long k = first; k <= last; ++k) {
        const double dy = bottom + double(k) * step - y;
        const double r2 = d2 + dy * dy;
        if (r2 < H2) colour[std::size_t(k)] += volume * density_kernel_value(core, r2);
      }
    }
  });
  for (std::size_t k = samples; k-- > 0;) {
    if (colour[k] < kSurfaceLevel) continue;
    double y = bottom + double(k) * step;
    if (k + 1 < samples) y += step * (colour[k] - kSurfaceLevel) / (colour[k] - colour[k + 1]);
    return std::max(0.0, y);
  }
  return 0.0;
}

/// Union-find over particle indices (the front's clusters); the root of a set is its smallest
/// member, so the result does not depend on the order of the unions.
class ParticleClusters {
public:
  explicit ParticleClusters(std::size_t n) : parent_(n) {
    for (std::size_t i = 0; i < n; ++i)
      parent_[i] = std::uint32_t(i);
  }
  std::uint32_t find(std::uint32_t i) {
    while (parent_[i] != i)
      i = parent_[i] = parent_[parent_[i]];
    return i;
  }
  void unite(std::uint32_t a, std::uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

private:
  std::vector<std::uint32_t> parent_;
};

/// The fluid body's front along `axis`: the largest coordinate (m, world) of the largest cluster
/// of particles linked at one support radius (particles closer than that still interact; one
/// farther from all of the bulk is ballistic spray), plus half a spacing (a particle stands for
/// a cube of one spacing). NaN with no fluid. Serial: one pass over the fluid's neighbours.
template <typename Real> double fluid_front(const SolverCore<Real>& core, int axis) {
  const FluidParticles<Real>& f = core.fluid;
  if (f.n == 0) return std::numeric_limits<double>::quiet_NaN();
  ParticleClusters clusters(f.n);
  for (std::size_t i = 0; i < f.n; ++i)
    f.grid.for_each_neighbour(i, [&](std::size_t j, Real) {
      if (j > i) clusters.unite(std::uint32_t(i), std::uint32_t(j));
    });
  std::vector<std::uint32_t> size(f.n, 0);
  std::uint32_t largest = 0;
  for (std::uint32_t i = 0; i < f.n; ++i) {
    const std::uint32_t root = clusters.find(i);
    if (++size[root] > size[largest]) largest = root;
  }
  const Column<Real>& position = axis == 0 ? f.x : axis == 1 ? f.y : f.z;
  double front = -std::numeric_limits<double>::infinity();
  for (std::uint32_t i = 0; i < f.n; ++i)
    if (clusters.find(i) == largest) front = std::max(front, double(position[i]));
  return core.origin[axis] + front + 0.5 * core.scene.particle_spacing;
}

/// Adds a step of dt seconds to every pressure probe's running mean.
template <typename Real> void accumulate_probes(SolverCore<Real>& core, double dt) {
  for (std::size_t k = 0; k < core.scene.probes.size(); ++k) {
    const ProbeSpec& probe = core.scene.probes[k];
    if (probe.type != ProbeSpec::Type::pressure) continue;
    const Vec3 local{probe.at[0] - core.origin[0], probe.at[1] - core.origin[1],
                     probe.at[2] - core.origin[2]};
    ProbeState& s = core.probe_state[k];
    s.pressure_sum += dt * shepard_pressure(core, local);
    s.weight += dt;
  }
}

/// The probes' values now (scene order): a pressure probe's mean over the steps since the last
/// sample (the state's own pressure when there was none), the gauges and fronts of the state.
template <typename Real> std::vector<double> probe_values(const SolverCore<Real>& core) {
  std::vector<double> values;
  for (std::size_t k = 0; k < core.scene.probes.size(); ++k) {
    const ProbeSpec& probe = core.scene.probes[k];
    const Vec3 local{probe.at[0] - core.origin[0], probe.at[1] - core.origin[1],
                     probe.at[2] - core.origin[2]};
    const ProbeState& s = core.probe_state[k];
    switch (probe.type) {
    case ProbeSpec::Type::pressure:
      values.push_back(s.weight > 0 ? s.pressure_sum / s.weight : shepard_pressure(core, local));
      break;
    case ProbeSpec::Type::height:
      values.push_back(gauge_height(core, local[0], local[2]));
      break;
    case ProbeSpec::Type::front:
      values.push_back(fluid_front(core, probe.axis));
      break;
    }
  }
  return values;
}

/// Sample number `core.next_probe_sample`, taken now at its time (k / probe_rate): the values,
/// then the pressure means start again.
template <typename Real> ProbeSample take_probe_sample(SolverCore<Real>& core) {
  ProbeSample sample;
  sample.time = double(core.next_probe_sample) / core.scene.probe_rate;
  sample.values = probe_values(core);
  for (ProbeState& s : core.probe_state)
    s = ProbeState{};
  ++core.next_probe_sample;
  return sample;
}

} // namespace tait::sim
