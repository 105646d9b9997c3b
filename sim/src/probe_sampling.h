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

#include "tait/errors.h"

#include "tait/sim/clusters.h"
#include "tait/sim/probes.h"

#include "boundaries.h"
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

/// A 2-D cubic spline of support H on a surface at in-plane distance r (m), normalised so that
/// its integral over the plane is 1: 40/(7 pi H^2) (6q^3 - 6q^2 + 1) for q = r/H <= 1/2,
/// 80/(7 pi H^2) (1 - q)^3 up to 1 (Monaghan 1992's spline in two dimensions).
inline double surface_weight(double r, double H) {
  const double q = r / H, sigma = 40.0 / (7.0 * kPi * H * H);
  if (q >= 1) return 0.0;
  if (q <= 0.5) return sigma * (6 * q * q * q - 6 * q * q + 1);
  const double t = 1 - q;
  return 2 * sigma * t * t * t;
}

/// The gradient factor W'(r)/r of the scene's kernel set at r^2 (m^2).
template <typename Real> double gradient_factor_value(const SolverCore<Real>& core, double r2) {
  const Real r = std::sqrt(Real(r2));
  return core.scene.solver.kernel == KernelFamily::muller
             ? double(core.muller.gradient_factor(Real(r2), r))
             : double(core.cubic.gradient_factor(Real(r2), r));
}

/// A wall at a point: its unit normal into the fluid, or {0, 0, 0} when the point is not within
/// half a spacing of a closed container face or of a collider's surface (the nearest one wins).
template <typename Real> Vec3 wall_normal(const SolverCore<Real>& core, const Vec3& local) {
  const double reach = 0.5 * core.scene.particle_spacing;
  double nearest = reach;
  Vec3 normal{0, 0, 0};
  if (core.has(Effect::walls))
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side) {
        if (core.scene.face_open(a, side)) continue;
        const double d = std::abs(side == 0 ? local[a] : core.extent[a] - local[a]);
        if (d > nearest) continue;
        nearest = d;
        normal = {0, 0, 0};
        normal[a] = side == 0 ? 1.0 : -1.0;
      }
  const std::array<double, 3> world{core.origin[0] + local[0], core.origin[1] + local[1],
                                    core.origin[2] + local[2]};
  for (const SolidGuard& g : core.solids) {
    const std::array<double, 3> at = field_point(g, world);
    const double d = std::abs(g.field->signed_distance(at));
    if (d > nearest) continue;
    const std::array<double, 3> n = g.field->gradient(at);
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;
    nearest = d;
    normal = world_direction(g, n);
  }
  return normal;
}

/// The area a boundary particle of volume V_b stands for on a flat single-layer wall, m^2:
/// V_b = 1 / sum_k W_bk and, for samples of area A_b each on a plane, sum_k W_bk = (1/A_b)
/// integral of W over the plane = (1/A_b) 2 pi int_0^H W(r) r dr, so A_b = V_b times that
/// integral (1.4/H for the cubic spline: a wall lattice of spacing s at H = 2s gives s^2).
/// Simpson's rule over kPlaneIntegralIntervals intervals.
inline constexpr int kPlaneIntegralIntervals = 200;
template <typename Real> double area_per_volume(const SolverCore<Real>& core) {
  const int n = kPlaneIntegralIntervals;
  const double step = core.H / n;
  double sum = 0;
  for (int k = 0; k <= n; ++k) {
    const double r = k * step, f = density_kernel_value(core, r * r) * r;
    sum += (k == 0 || k == n ? 1.0 : k % 2 ? 4.0 : 2.0) * f;
  }
  return 2 * kPi * sum * step / 3;
}

/// The pressure the fluid exerts on the wall at a local point, Pa: over the boundary particles b
/// in the wall's plane (within half a spacing of it) around the point, the normal component of
/// the fluid's force on each, F_b = sum_i m psi_b p_i / rho_i^2 grad_i W_ib (the reaction of the
/// boundary pressure term, Akinci et al. 2012 eq. 10; p_i the step pressure), per the area each
/// stands for, A_b (area_per_volume), weighted by the surface spline K_b = surface_weight(|d_b|)
/// and normalised on the surface: p = sum_b K_b (-F_b . n) / sum_b K_b A_b (so a point near the
/// wall's edge, where the spline runs off the wall, still reads a pressure, not a fraction of
/// one). It is the force that holds the fluid up (over a whole floor at rest, the fluid's
/// weight), which the first fluid layer's own pressure overstates. 0 with no fluid.
template <typename Real>
double wall_pressure(const SolverCore<Real>& core, const Vec3& local, const Vec3& n) {
  const BoundaryParticles<Real>& b = core.boundary;
  const FluidParticles<Real>& f = core.fluid;
  const double H = core.H, H2 = H * H, plane = 0.5 * core.scene.particle_spacing;
  const double area_per_volume_ = area_per_volume(core);
  double load = 0, area = 0;
  b.grid.for_each_candidate_range(
      Real(local[0]), Real(local[1]), Real(local[2]), [&](std::uint32_t begin, std::uint32_t end) {
        for (std::uint32_t k = begin; k < end; ++k) {
          const Vec3 xb{double(b.x[k]), double(b.y[k]), double(b.z[k])};
          const Vec3 d{xb[0] - local[0], xb[1] - local[1], xb[2] - local[2]};
          const double off = d[0] * n[0] + d[1] * n[1] + d[2] * n[2];
          const double in_plane2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - off * off;
          if (std::abs(off) > plane || in_plane2 >= H2) continue;
          const double weight = surface_weight(std::sqrt(std::max(in_plane2, 0.0)), H);
          double normal_force = 0; // -F_b . n
          f.grid.for_each_candidate_range(
              b.x[k], b.y[k], b.z[k], [&](std::uint32_t fb, std::uint32_t fe) {
                for (std::uint32_t i = fb; i < fe; ++i) {
                  const double rx = double(f.x[i]) - xb[0], ry = double(f.y[i]) - xb[1],
                               rz = double(f.z[i]) - xb[2];
                  const double r2 = rx * rx + ry * ry + rz * rz;
                  if (r2 >= H2 || r2 <= 0) continue;
                  const double inv_rho = double(f.inv_rho[i]);
                  const double c = core.mass * double(b.psi[k]) *
                                   core.pressure->step_pressure(core, i) * inv_rho * inv_rho *
                                   gradient_factor_value(core, r2);
                  normal_force -= c * (rx * n[0] + ry * n[1] + rz * n[2]);
                }
              });
          load += weight * normal_force;
          area += weight * area_per_volume_ * double(b.psi[k]) / core.rho0;
        }
      });
  return area > 0 ? load / area : 0.0;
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

/// A pressure probe's reading of the current state: the Shepard average or the wall's pressure.
template <typename Real>
double instant_pressure(const SolverCore<Real>& core, const ProbeSpec& probe) {
  const Vec3 local{probe.at[0] - core.origin[0], probe.at[1] - core.origin[1],
                   probe.at[2] - core.origin[2]};
  if (probe.type == ProbeSpec::Type::pressure) return shepard_pressure(core, local);
  return wall_pressure(core, local, wall_normal(core, local));
}

/// Refuses a wall_pressure probe that is on no wall (at setup, when the colliders are placed):
/// InputError "SCENE: probes[k].at: ...".
template <typename Real> void check_wall_probes(const SolverCore<Real>& core) {
  for (std::size_t k = 0; k < core.scene.probes.size(); ++k) {
    const ProbeSpec& probe = core.scene.probes[k];
    if (probe.type != ProbeSpec::Type::wall_pressure) continue;
    const Vec3 local{probe.at[0] - core.origin[0], probe.at[1] - core.origin[1],
                     probe.at[2] - core.origin[2]};
    const Vec3 n = wall_normal(core, local);
    if (n[0] == 0 && n[1] == 0 && n[2] == 0)
      throw InputError((core.scene.source.empty() ? core.scene.name : core.scene.source) +
                       ": probes[" + std::to_string(k) + "].at: \"" + probe.name +
                       "\" is not within half a spacing of a closed container face or a "
                       "collider's surface (a wall_pressure probe sits on a wall)");
  }
}

/// Adds a step of dt seconds to every pressure probe's running mean.
template <typename Real> void accumulate_probes(SolverCore<Real>& core, double dt) {
  for (std::size_t k = 0; k < core.scene.probes.size(); ++k) {
    const ProbeSpec& probe = core.scene.probes[k];
    if (probe.type != ProbeSpec::Type::pressure && probe.type != ProbeSpec::Type::wall_pressure)
      continue;
    ProbeState& s = core.probe_state[k];
    s.pressure_sum += dt * instant_pressure(core, probe);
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
    case ProbeSpec::Type::wall_pressure:
      values.push_back(s.weight > 0 ? s.pressure_sum / s.weight : instant_pressure(core, probe));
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
