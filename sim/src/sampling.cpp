// The initial sampling of a scene: the fluid lattice clipped to the fluid blocks, the wall gap
// that starts the first layer at rest density, the container walls and the mesh colliders as
// boundary particles, and the colliders' signed distance fields for the step's guard.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "tait/colliders/collider.h"

#include "collider_motion.h"
#include "tait/errors.h"

#include "solver_impl.h"

namespace tait::sim {

namespace {

// Mesh colliders' signed distance fields (the per-step guard): voxel edge in particle spacings,
// fine enough that the field's own error (0.05 voxel measured, tests/colliders) is a few
// percent of a spacing ...
constexpr double kSolidFieldVoxel = 0.5;
// ... and narrow-band half-width in support radii: a particle moves less than 0.4 h per step
// (CFL), so one that got in lies well within a support radius of the surface.
constexpr double kSolidFieldBand = 1.0;

struct LoadedCollider {
  colliders::ColliderMesh mesh;
  std::unique_ptr<colliders::SolidTest> solid;
};

// Moves a placed mesh's vertices by a pose about the collider's placed origin.
void pose_mesh(colliders::ColliderMesh& mesh, const RigidPose& pose, const ColliderSpec& spec) {
  for (int a = 0; a < 3; ++a)
    mesh.min[a] = std::numeric_limits<double>::infinity(),
    mesh.max[a] = -std::numeric_limits<double>::infinity();
  for (auto& v : mesh.vertices) {
    const Vec3 r = rotate(pose.rotation, {v[0] - spec.translation[0], v[1] - spec.translation[1],
                                          v[2] - spec.translation[2]});
    for (int a = 0; a < 3; ++a) {
      v[a] = pose.centre[a] + r[a];
      mesh.min[a] = std::min(mesh.min[a], v[a]);
      mesh.max[a] = std::max(mesh.max[a], v[a]);
    }
  }
}

std::vector<LoadedCollider> load_colliders(const Scene& scene) {
  std::vector<LoadedCollider> out;
  for (const ColliderSpec& spec : scene.colliders) {
    colliders::ColliderPlacement placement;
    placement.translation = spec.translation;
    placement.rotation_degrees = spec.rotation;
    placement.scale = spec.scale;
    LoadedCollider c;
    c.mesh = colliders::load_collider(spec.mesh, placement);
    // A moving collider starts in its pose at time 0 (its first key's, when that is later): the
    // mesh is moved there before the fluid is sampled around it and its field is built.
    if (spec.moving()) pose_mesh(c.mesh, pose_at(spec.motion, spec.translation, 0.0), spec);
    // Fluid sampling and the guard need an inside: a mesh that is not closed or not manifold
    // is refused here, naming the file (SolidTest throws InputError).
    c.solid = std::make_unique<colliders::SolidTest>(c.mesh);
    out.push_back(std::move(c));
  }
  return out;
}

// Bisection steps for the wall gap: 60 halvings of [s/2, H] reach double round-off.
constexpr int kGapBisections = 60;

template <class K> double wall_gap_for(const K& kernels, double s, double H) {
  const int reach = static_cast<int>(std::ceil(H / s)) + 1;
  auto w = [&](double r2) { return kernels.density(r2, std::sqrt(r2)); };
  double full = 0, half = 0, plane = 0;
  for (int i = -reach; i <= reach; ++i)
    for (int j = -reach; j <= reach; ++j) {
      plane += w(s * s * (i * i + j * j));
      for (int k = -reach; k <= reach; ++k) {
        const double v = w(s * s * (i * i + j * j + k * k));
        full += v;
        if (k >= 0) half += v;
      }
    }
  // rho/rho0 of a first-layer particle = half/full + V_b sum_plane W(x_i - x_b),
  // V_b = 1/plane (Akinci et al. 2012 eq. 4 for a flat layer); find the gap d where it is 1.
  auto excess = [&](double d) {
    double sum = 0;
    for (int i = -reach; i <= reach; ++i)
      for (int j = -reach; j <= reach; ++j)
        sum += w(s * s * ((i + 0.5) * (i + 0.5) + (j + 0.5) * (j + 0.5)) + d * d);
    return sum / plane - (1.0 - half / full);
  };
  double lo = 0.5 * s, hi = H;
  if (excess(hi) > 0) return hi;
  if (excess(lo) < 0) return lo;
  for (int it = 0; it < kGapBisections; ++it) {
    const double mid = 0.5 * (lo + hi);
    (excess(mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

} // namespace

double wall_gap(const Scene& scene) {
  const double s = scene.particle_spacing, H = scene.support_radius();
  if (scene.solver.kernel == KernelFamily::muller) return wall_gap_for(MullerSet<double>(H), s, H);
  return wall_gap_for(CubicSplineSet<double>(H), s, H);
}

namespace {

// The fluid lattice (spacing s, first point `gap` inside the container's min corner, last no
// closer than that to its max faces) clipped to the fluid blocks, without the points in or near
// a mesh collider: appended to state.positions and state.velocities. `count` receives the
// lattice's points per axis.
void sample_fluid(const Scene& scene, double gap, const std::vector<LoadedCollider>& solids,
                  InitialState& state, std::array<int, 3>& count) {
  const double s = scene.particle_spacing;
  const Vec3 origin = local_origin(scene);
  // Mesh colliders: fluid lattice points inside a solid, or closer than the wall gap to its
  // surface (where they would start compressed against its boundary layer), are not sampled.
  auto in_a_solid = [&](const Vec3& world) {
    for (const LoadedCollider& c : solids) {
      bool near_box = true;
      for (int a = 0; a < 3; ++a)
        near_box = near_box && world[a] >= c.mesh.min[a] - gap && world[a] <= c.mesh.max[a] + gap;
      if (near_box && (c.solid->inside(world) || c.solid->distance(world) < gap)) return true;
    }
    return false;
  };
  // Lattice points closer than this to a face are dropped (round-off margin on the far side).
  const double far_margin = gap - 1e-9 * s;
  std::array<double, 3> extent{};
  for (int a = 0; a < 3; ++a) {
    extent[a] = scene.container_max[a] - scene.container_min[a];
    count[a] = std::max(0, static_cast<int>(std::floor((extent[a] - 2 * far_margin) / s)) + 1);
  }
  // Index range of the lattice points that may lie in a block (union of block bounds).
  std::array<int, 3> lo{count}, hi{0, 0, 0};
  for (const FluidBlock& b : scene.fluid) {
    for (int a = 0; a < 3; ++a) {
      const double bmin = b.shape == FluidBlock::Shape::box ? b.min[a] : b.center[a] - b.radius;
      const double bmax = b.shape == FluidBlock::Shape::box ? b.max[a] : b.center[a] + b.radius;
      lo[a] = std::min(lo[a],
                       std::max(0, static_cast<int>(std::floor((bmin - origin[a] - gap) / s - 1))));
      hi[a] = std::max(
          hi[a], std::min(count[a], static_cast<int>(std::ceil((bmax - origin[a] - gap) / s + 1))));
    }
  }
  for (int k = lo[2]; k < hi[2]; ++k)
    for (int j = lo[1]; j < hi[1]; ++j)
      for (int i = lo[0]; i < hi[0]; ++i) {
        const Vec3 local{gap + i * s, gap + j * s, gap + k * s};
        bool inside = true;
        for (int a = 0; a < 3; ++a)
          inside = inside && local[a] <= extent[a] - far_margin;
        if (!inside) continue;
        const Vec3 world{origin[0] + local[0], origin[1] + local[1], origin[2] + local[2]};
        for (const FluidBlock& b : scene.fluid) {
          if (b.contains(world)) {
            if (!solids.empty() && in_a_solid(world)) break;
            state.positions.push_back(local);
            state.velocities.push_back(b.velocity);
            break;
          }
        }
      }
  if (state.positions.empty())
    throw InputError((scene.source.empty() ? std::string("scene") : scene.source) +
                     ": fluid: the blocks contain no point of the particle lattice (spacing " +
                     std::to_string(s) + " m, starting " + std::to_string(gap) +
                     " m inside the walls); make them larger or the spacing smaller");
}

// The container walls: the walled box (its max faces snapped onto the fluid lattice of `count`
// points per axis) and one layer of boundary particles on its closed faces.
void sample_walls(const Scene& scene, double gap, const std::array<int, 3>& count,
                  InitialState& state) {
  const double s = scene.particle_spacing;
  // The max faces snap inward onto the lattice: each lies `gap` beyond the last lattice layer
  // (moving by less than one spacing), so a fluid that fills the container up to a max face
  // also starts at rest density there (left at the container face, the remainder of
  // extent/s would open a gap of up to 2.1 s: -15% density at the face, -39% at corners).
  for (int a = 0; a < 3; ++a)
    state.extent[a] = std::min(state.extent[a], 2 * gap + (count[a] - 1) * s);
  // The walled box's lattice with spacing extent/round(extent/s) ~ s on each axis, keeping
  // the points on its surface (edges and corners once each).
  std::array<int, 3> n{};
  std::array<double, 3> step{};
  for (int a = 0; a < 3; ++a) {
    n[a] = std::max(1, static_cast<int>(std::lround(state.extent[a] / s)));
    step[a] = state.extent[a] / n[a];
  }
  // Rows of the box's interior hold only their two end points, so only those are visited
  // (a scan of the whole volume lattice grows with the container's volume); the order is the
  // same as a full scan's.
  // Open faces (container.open) get no wall: a point is kept when it lies on a closed face
  // (points on an edge shared with a closed face stay, so the closed walls stay whole).
  const bool any_open = scene.any_face_open();
  auto on_closed_face = [&](const std::array<int, 3>& index) {
    for (int a = 0; a < 3; ++a)
      for (int side = 0; side < 2; ++side)
        if (index[a] == (side ? n[a] : 0) && !scene.face_open(a, side)) return true;
    return false;
  };
  for (int k = 0; k <= n[2]; ++k)
    for (int j = 0; j <= n[1]; ++j) {
      const bool face_row = j == 0 || k == 0 || j == n[1] || k == n[2];
      const int stride = face_row ? 1 : std::max(1, n[0]);
      for (int i = 0; i <= n[0]; i += stride)
        if (!any_open || on_closed_face({i, j, k}))
          state.boundary.push_back({i * step[0], j * step[1], k * step[2]});
    }
}

// Collider surfaces: Akinci boundary particles at about the fluid spacing (their volumes
// psi come from the same sum as the walls'), kept where fluid can reach them (within a support
// radius of the container box), and a signed distance field for the time step's guard.
void sample_colliders(const Scene& scene, const std::vector<LoadedCollider>& solids,
                      InitialState& state) {
  const double s = scene.particle_spacing, H = scene.support_radius();
  const Vec3 origin = local_origin(scene);
  for (std::size_t index = 0; index < solids.size(); ++index) {
    const LoadedCollider& c = solids[index];
    for (const std::string& w : c.mesh.warnings)
      state.warnings.push_back(w);
    // A moving collider keeps all its samples (it may move into reach); a static one those
    // within reach of the fluid.
    const bool moving = scene.colliders[index].moving();
    if (moving) state.moving.push_back({index, {}, state.solids.size()});
    for (const auto& p : colliders::sample_surface(c.mesh, s)) {
      const Vec3 local{p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]};
      bool reachable = true;
      for (int a = 0; a < 3; ++a)
        reachable = reachable && local[a] >= -H && local[a] <= state.extent[a] + H;
      if (moving)
        state.moving.back().points.push_back(local);
      else if (reachable)
        state.boundary.push_back(local);
    }
    SolidGuard guard;
    guard.field = std::make_shared<colliders::SignedDistanceField>(c.mesh, kSolidFieldVoxel * s,
                                                                   kSolidFieldBand * H);
    for (int a = 0; a < 3; ++a) {
      guard.lower[a] = c.mesh.min[a] - origin[a];
      guard.upper[a] = c.mesh.max[a] - origin[a];
    }
    guard.moving = moving;
    guard.rest_lower = guard.lower, guard.rest_upper = guard.upper;
    state.solids.push_back(std::move(guard));
  }
}

} // namespace

InitialState sample_scene(const Scene& scene) {
  InitialState state;
  const bool walls = scene.effects.has(Effect::walls);
  // Walls: one layer of boundary particles (Akinci et al. 2012) exactly on the container faces,
  // and the fluid lattice starting `gap` inside them, where gap is chosen so that a particle of
  // the first fluid layer at a flat wall starts exactly at rest density: the layer's
  // contribution sum_b psi_b W equals the missing half-space of fluid (gap = 1.10 s for the
  // cubic spline with H = 2s). At gap s/2 that particle would start at 1.55 rho0, at gap s at
  // 1.064 rho0 -- a pressure of 0.5 k that blows surface particles off the walls. Without
  // walls the lattice starts s/2 inside the container.
  const double gap = walls ? wall_gap(scene) : 0.5 * scene.particle_spacing;
  state.gap = gap;
  const std::vector<LoadedCollider> solids = load_colliders(scene);
  std::array<int, 3> count{};
  sample_fluid(scene, gap, solids, state, count);
  for (int a = 0; a < 3; ++a)
    state.extent[a] = scene.container_max[a] - scene.container_min[a];
  if (walls) sample_walls(scene, gap, count, state);
  sample_colliders(scene, solids, state);
  return state;
}

} // namespace tait::sim
