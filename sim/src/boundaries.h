// Boundaries: the boundary particles of walls and colliders (Akinci et al. 2012 volumes), and
// the last lines of defence that put back a particle the boundary forces did not stop (the
// container's clamps, with open faces, and the mesh colliders' signed-distance guard).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "collider_motion.h"
#include "core.h"

namespace tait::sim {

/// Sorts `points` (local) by `grid`'s cells (its cell ranges are set); returns order, with
/// order[sorted index] = index in `points`.
template <typename Real>
std::vector<std::uint32_t> cell_order(NeighbourGrid<Real>& grid, const std::vector<Vec3>& points) {
  const std::size_t n = points.size();
  std::vector<std::uint32_t> keys(n), order(n);
  for (std::size_t k = 0; k < n; ++k)
    keys[k] = grid.key_of(Real(points[k][0]), Real(points[k][1]), Real(points[k][2]));
  grid.sort(keys.data(), n, order.data());
  return order;
}

/// Akinci volumes of the n sorted points `grid` is attached to, among themselves:
/// V_b = 1 / sum_k W_bk over boundary neighbours, psi_b = rho0 V_b (Akinci et al. 2012, eqs. 4
/// and 5; the boundary particle's contribution to a fluid density); out(k, psi_k) for each.
template <typename Real, class Out>
void akinci_volumes(const SolverCore<Real>& core, const NeighbourGrid<Real>& grid, std::size_t n,
                    Out&& out) {
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kGrain),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t k = r.begin(); k != r.end(); ++k) {
                        double sum = 0;
                        grid.for_each_neighbour(k, [&](std::size_t, Real r2) {
                          sum += density_kernel_value(core, double(r2));
                        });
                        out(k, core.rho0 / sum);
                      }
                    });
}

/// Sorts the boundary particles by cell, binds their grid and gives each its Akinci volume
/// (akinci_volumes).
template <typename Real>
void setup_boundary(SolverCore<Real>& core, const std::vector<Vec3>& points) {
  BoundaryParticles<Real>& b = core.boundary;
  b.n = points.size();
  b.x.allocate(b.n, 20);
  b.y.allocate(b.n, 21);
  b.z.allocate(b.n, 22);
  b.psi.allocate(b.n, 23);
  b.vx.allocate(b.n, 24);
  b.vy.allocate(b.n, 25);
  b.vz.allocate(b.n, 26);
  for (std::size_t k = 0; k < b.n; ++k)
    b.vx[k] = b.vy[k] = b.vz[k] = Real(0);
  b.grid = NeighbourGrid<Real>(core.grid_lower(), core.grid_upper(), Real(core.H),
                               std::max(kMinCells, kCellsPerParticle * b.n));
  const std::vector<std::uint32_t> order = cell_order(b.grid, points);
  for (std::size_t k = 0; k < b.n; ++k) {
    b.x[k] = Real(points[order[k]][0]);
    b.y[k] = Real(points[order[k]][1]);
    b.z[k] = Real(points[order[k]][2]);
  }
  b.grid.attach(b.x.data(), b.y.data(), b.z.data(), Real(core.H));
  akinci_volumes(core, b.grid, b.n, [&](std::size_t k, double psi) { b.psi[k] = Real(psi); });
}

// Last line of defence for "no particle passes a wall": a particle the boundary forces did
// not stop is put back kClampInset spacings inside the wall plane with its outward velocity
// removed, and counted (run.json wall_clamps). Akinci boundaries make this rare; it is never
// silent. Not onto the plane itself: there every boundary neighbour lies in the particle's
// own plane, so the boundary force has no component back into the fluid and the particle
// stays stuck on the wall (measured: 20 particles placed on a wall were clamped 1.26 million
// times in 0.2 s).
template <typename Real> unsigned clamp_axis(Real& x, Real& v, Real extent, Real inset) {
  if (x < Real(0)) {
    x = inset;
    if (v < Real(0)) v = Real(0);
    return 1;
  }
  if (x > extent) {
    x = extent - inset;
    if (v > Real(0)) v = Real(0);
    return 1;
  }
  return 0;
}

/// Bit 2 axis + side set for every container face whose plane particle i is beyond.
template <typename Real> unsigned faces_beyond(const SolverCore<Real>& core, std::size_t i) {
  const FluidParticles<Real>& f = core.fluid;
  const Real p[3] = {f.x[i], f.y[i], f.z[i]};
  unsigned bits = 0;
  for (int a = 0; a < 3; ++a) {
    if (p[a] < Real(0)) bits |= 1u << (2 * a);
    if (p[a] > Real(core.extent[a])) bits |= 1u << (2 * a + 1);
  }
  return bits;
}

/// Escaped: outside the container box, and not on its way out through an open face.
template <typename Real> bool outside(const SolverCore<Real>& core, std::size_t i) {
  const unsigned beyond = faces_beyond(core, i);
  return beyond != 0 && (beyond & core.open_mask) == 0;
}

// The drift's wall handling when some faces are open (container.open). A particle beyond the
// plane of an open face is leaving: no wall clamps it (the walls end at the opening), and
// once it is more than a support radius outside the box on any axis, it no longer touches
// any particle inside and is marked for removal (iscratch = 1; remove_departed() in sources.h
// drops it after the drift). Otherwise the closed faces clamp as clamp_axis does.
template <typename Real>
std::uint64_t clamp_with_openings(SolverCore<Real>& core, std::size_t begin, std::size_t end,
                                  bool walls, Real inset) {
  FluidParticles<Real>& f = core.fluid;
  const unsigned open = core.open_mask;
  const Real H = Real(core.H);
  Real* P[3] = {f.x.data(), f.y.data(), f.z.data()};
  Real* V[3] = {f.vx.data(), f.vy.data(), f.vz.data()};
  std::uint64_t clamps = 0;
  for (std::size_t i = begin; i != end; ++i) {
    f.iscratch[i] = 0;
    const unsigned beyond = faces_beyond(core, i);
    if (beyond & open) {
      for (int a = 0; a < 3; ++a)
        if (P[a][i] < -H || P[a][i] > Real(core.extent[a]) + H) f.iscratch[i] = 1;
      continue;
    }
    if (!walls) continue;
    for (int a = 0; a < 3; ++a) {
      const Real extent = Real(core.extent[a]);
      if (P[a][i] < Real(0) && !(open & (1u << (2 * a)))) {
        P[a][i] = inset;
        if (V[a][i] < Real(0)) V[a][i] = Real(0);
        ++clamps;
      } else if (P[a][i] > extent && !(open & (1u << (2 * a + 1)))) {
        P[a][i] = extent - inset;
        if (V[a][i] > Real(0)) V[a][i] = Real(0);
        ++clamps;
      }
    }
  }
  return clamps;
}

/// The container's handling of particles [begin, end) after they drifted: clamps at closed
/// walls, removal marks beyond open faces. Returns the clamps.
template <typename Real>
std::uint64_t clamp_to_container(SolverCore<Real>& core, std::size_t begin, std::size_t end) {
  const bool walls = core.has(Effect::walls);
  const Real inset = Real(kClampInset * core.scene.particle_spacing);
  if (core.any_open()) return clamp_with_openings(core, begin, end, walls, inset);
  if (!walls) return 0;
  FluidParticles<Real>& f = core.fluid;
  const Real ex = Real(core.extent[0]), ey = Real(core.extent[1]), ez = Real(core.extent[2]);
  std::uint64_t clamps = 0;
  for (std::size_t i = begin; i != end; ++i)
    clamps += clamp_axis(f.x[i], f.vx[i], ex, inset) + clamp_axis(f.y[i], f.vy[i], ey, inset) +
              clamp_axis(f.z[i], f.vz[i], ez, inset);
  return clamps;
}

/// Where a world point is in a collider's field, which is of the solid's pose at time 0: the
/// point itself for a static collider, rest_centre + to_rest (p - centre) for a moving one.
inline std::array<double, 3> field_point(const SolidGuard& g, const std::array<double, 3>& world) {
  if (!g.moving) return world;
  const Vec3 rest =
      rotate(g.to_rest, {world[0] - g.centre[0], world[1] - g.centre[1], world[2] - g.centre[2]});
  return {g.rest_centre[0] + rest[0], g.rest_centre[1] + rest[1], g.rest_centre[2] + rest[2]};
}

/// A direction of a collider's field (a normal) as it points in the world now.
inline std::array<double, 3> world_direction(const SolidGuard& g, const std::array<double, 3>& n) {
  if (!g.moving) return n;
  return rotate(transpose(g.to_rest), {n[0], n[1], n[2]});
}

/// A collider's guard at a world point: the signed distance, and inside (distance < 0) the outward
/// normal (world; 0 beyond the band) and the solid's velocity there (0 for a static one).
struct GuardSample {
  double distance = 0;
  std::array<double, 3> normal{};
  Vec3 velocity{};
};
inline GuardSample sample_guard(const SolidGuard& g, const std::array<double, 3>& world) {
  GuardSample s;
  const std::array<double, 3> at = field_point(g, world);
  s.distance = g.field->signed_distance(at);
  if (!(s.distance < 0)) return s;
  s.normal = world_direction(g, g.field->gradient(at));
  if (g.moving) {
    const Vec3 w = cross(g.angular_velocity,
                         {world[0] - g.centre[0], world[1] - g.centre[1], world[2] - g.centre[2]});
    s.velocity = {g.velocity[0] + w[0], g.velocity[1] + w[1], g.velocity[2] + w[2]};
  }
  return s;
}

// Last line of defence for mesh colliders, as clamp_axis is for the container: a particle the
// collider's boundary particles did not stop (signed distance < 0) is put back kClampInset
// spacings outside the surface along the field's normal, with its inward normal velocity
// removed, and counted as a wall clamp. Only particles inside a collider's bounding box are
// looked at (one box test per particle and collider otherwise).
template <typename Real> std::uint64_t guard_solids(SolverCore<Real>& core) {
  FluidParticles<Real>& f = core.fluid;
  const double inset = kClampInset * core.scene.particle_spacing;
  const Vec3 origin = core.origin;
  std::atomic<std::uint64_t> clamps{0};
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
      [&](const tbb::blocked_range<std::size_t>& r) {
        std::uint64_t local = 0;
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const double lx = f.x[i], ly = f.y[i], lz = f.z[i];
          for (const SolidGuard& g : core.solids) {
            if (lx < g.lower[0] || ly < g.lower[1] || lz < g.lower[2] || lx > g.upper[0] ||
                ly > g.upper[1] || lz > g.upper[2])
              continue;
            const std::array<double, 3> world{origin[0] + lx, origin[1] + ly, origin[2] + lz};
            const GuardSample sample = sample_guard(g, world);
            const double d = sample.distance;
            if (!(d < 0)) continue;
            const std::array<double, 3>& n = sample.normal;
            if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue; // beyond the band: no normal
            const double push = inset - d;
            f.x[i] = Real(lx + push * n[0]);
            f.y[i] = Real(ly + push * n[1]);
            f.z[i] = Real(lz + push * n[2]);
            // The velocity into the solid, relative to the solid's own (0 when it is static).
            const Vec3& vs = sample.velocity;
            const double vn = (double(f.vx[i]) - vs[0]) * n[0] + (double(f.vy[i]) - vs[1]) * n[1] +
                              (double(f.vz[i]) - vs[2]) * n[2];
            if (vn < 0) {
              f.vx[i] = Real(double(f.vx[i]) - vn * n[0]);
              f.vy[i] = Real(double(f.vy[i]) - vn * n[1]);
              f.vz[i] = Real(double(f.vz[i]) - vn * n[2]);
            }
            ++local;
            break;
          }
        }
        if (local) clamps += local;
      });
  return clamps.load();
}

} // namespace tait::sim
