// Moving colliders (scene colliders[i].motion, docs/scene-format.md): their boundary particles
// follow the solid's pose and carry its velocity, the step's guard looks a particle up in the
// solid's frame at time 0, and the boundary arrays are re-placed and re-sorted by cell whenever
// the solids move (after every drift, and on a restore: the pose is a function of time alone, so
// a checkpoint needs nothing more than the time).
#pragma once

#include <algorithm>
#include <vector>

#include "boundaries.h"
#include "collider_motion.h"
#include "core.h"

namespace tait::sim {

/// The Akinci volumes of a set of boundary points among themselves (akinci_volumes), in the
/// points' order.
template <typename Real>
std::vector<double> own_boundary_psi(const SolverCore<Real>& core,
                                     const std::vector<Vec3>& points) {
  NeighbourGrid<Real> grid(core.grid_lower(), core.grid_upper(), Real(core.H),
                           std::max(kMinCells, kCellsPerParticle * points.size()));
  const std::vector<std::uint32_t> order = cell_order(grid, points);
  const std::size_t n = points.size();
  std::vector<Real> x(n), y(n), z(n);
  for (std::size_t k = 0; k < n; ++k) {
    x[k] = Real(points[order[k]][0]), y[k] = Real(points[order[k]][1]);
    z[k] = Real(points[order[k]][2]);
  }
  grid.attach(x.data(), y.data(), z.data(), Real(core.H));
  std::vector<double> psi(n);
  akinci_volumes(core, grid, n, [&](std::size_t k, double v) { psi[order[k]] = v; });
  return psi;
}

/// Places the boundary particles and the guards of the moving colliders at `time` (s) and
/// rebuilds the boundary arrays: the static ones (in their sorted order) then every body's, sorted
/// by cell together.
template <typename Real> void move_colliders(SolverCore<Real>& core, double time) {
  BoundaryParticles<Real>& b = core.boundary;
  const Vec3 o = core.origin;
  std::vector<Vec3> points = b.fixed_points;
  std::vector<Real> psi = b.fixed_psi;
  std::vector<Vec3> velocity(points.size(), Vec3{0, 0, 0});
  for (const MovingBody& body : core.bodies) {
    const ColliderSpec& spec = core.scene.colliders[body.collider];
    const RigidPose pose = pose_at(spec.motion, spec.translation, time);
    // R(t) R(0)^T turns an offset of time 0 into one of now.
    const Matrix3 turn = multiply(pose.rotation, transpose(body.rest_rotation));
    for (std::size_t k = 0; k < body.offsets.size(); ++k) {
      const Vec3 r = rotate(turn, body.offsets[k]);
      const Vec3 v = cross(pose.angular_velocity, r);
      points.push_back({pose.centre[0] + r[0] - o[0], pose.centre[1] + r[1] - o[1],
                        pose.centre[2] + r[2] - o[2]});
      psi.push_back(Real(body.psi[k]));
      velocity.push_back(
          {pose.velocity[0] + v[0], pose.velocity[1] + v[1], pose.velocity[2] + v[2]});
    }
    SolidGuard& g = core.solids[body.guard];
    g.centre = pose.centre;
    g.to_rest = transpose(turn);
    g.velocity = pose.velocity;
    g.angular_velocity = pose.angular_velocity;
    // The box now: around the time-0 box's corners, turned and moved.
    for (int a = 0; a < 3; ++a)
      g.lower[a] = std::numeric_limits<double>::infinity(),
      g.upper[a] = -std::numeric_limits<double>::infinity();
    for (int corner = 0; corner < 8; ++corner) {
      Vec3 c{};
      for (int a = 0; a < 3; ++a)
        c[a] = ((corner >> a) & 1 ? g.rest_upper[a] : g.rest_lower[a]) + o[a] - g.rest_centre[a];
      const Vec3 r = rotate(turn, c);
      for (int a = 0; a < 3; ++a) {
        g.lower[a] = std::min(g.lower[a], pose.centre[a] + r[a] - o[a]);
        g.upper[a] = std::max(g.upper[a], pose.centre[a] + r[a] - o[a]);
      }
    }
  }
  const std::vector<std::uint32_t> order = cell_order(b.grid, points);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const std::size_t from = order[k];
    b.x[k] = Real(points[from][0]), b.y[k] = Real(points[from][1]), b.z[k] = Real(points[from][2]);
    b.psi[k] = psi[from];
    b.vx[k] = Real(velocity[from][0]), b.vy[k] = Real(velocity[from][1]);
    b.vz[k] = Real(velocity[from][2]);
  }
  b.grid.attach(b.x.data(), b.y.data(), b.z.data(), Real(core.H));
}

/// Sets the moving colliders up from their samples: each body's offsets and own volumes, the
/// boundary arrays grown to hold them, and everything placed at time 0.
template <typename Real>
void setup_moving_colliders(SolverCore<Real>& core, const std::vector<MovingSamples>& moving) {
  if (moving.empty()) return;
  BoundaryParticles<Real>& b = core.boundary;
  const Vec3 o = core.origin;
  b.fixed_points.resize(b.n);
  b.fixed_psi.resize(b.n);
  for (std::size_t k = 0; k < b.n; ++k) {
    b.fixed_points[k] = {double(b.x[k]), double(b.y[k]), double(b.z[k])};
    b.fixed_psi[k] = b.psi[k];
  }
  std::size_t total = b.n;
  for (const MovingSamples& m : moving) {
    const ColliderSpec& spec = core.scene.colliders[m.collider];
    const RigidPose rest = pose_at(spec.motion, spec.translation, 0.0);
    MovingBody body;
    body.collider = m.collider;
    body.rest_rotation = rest.rotation;
    body.guard = m.guard;
    body.psi = own_boundary_psi(core, m.points);
    double reach = 0;
    for (const Vec3& p : m.points) {
      const Vec3 r{p[0] + o[0] - rest.centre[0], p[1] + o[1] - rest.centre[1],
                   p[2] + o[2] - rest.centre[2]};
      body.offsets.push_back(r);
      reach = std::max(reach, std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]));
    }
    core.collider_speed =
        std::max(core.collider_speed, fastest_motion(spec.motion, spec.translation, reach));
    SolidGuard& g = core.solids[m.guard];
    g.rest_centre = rest.centre;
    total += m.points.size();
    core.bodies.push_back(std::move(body));
  }
  b.n = total;
  for (auto [c, stagger] : {std::pair{&b.x, 20u},
                            {&b.y, 21u},
                            {&b.z, 22u},
                            {&b.psi, 23u},
                            {&b.vx, 24u},
                            {&b.vy, 25u},
                            {&b.vz, 26u}})
    c->allocate(total, stagger);
  b.grid = NeighbourGrid<Real>(core.grid_lower(), core.grid_upper(), Real(core.H),
                               std::max(kMinCells, kCellsPerParticle * total));
  move_colliders(core, 0.0);
}

} // namespace tait::sim
