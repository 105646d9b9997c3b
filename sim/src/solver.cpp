// The Solver facade, the initial sampling of a scene, and names.
#include <cmath>
#include <memory>
#include <string>

#include "tait/errors.h"

#include "solver_impl.h"

namespace tait::sim {

std::size_t effect_index(Effect e) {
  unsigned bits = static_cast<unsigned>(e);
  std::size_t index = 0;
  while (bits > 1)
    bits >>= 1, ++index;
  return index;
}

namespace {

// Calibration of surface_tension_sigma(): the sigma measured with a mode-2 droplet (Rayleigh
// 1879, omega^2 = 8 sigma / (rho R^3)) over the continuum estimate of the model's pair cohesion,
// at R = 10 dx, dx = 1 mm, rho0 = 1000 kg/m^3 (SurfaceTension.DropletMode2MatchesRayleigh
// re-measures them and fails if they drift by more than 15%).
// Akinci: the curvature term adds about as much again as the cohesion (measured 2.06 at
// R = 10 dx, 1.97 at 8 dx and 2.04 at 12.5 dx, each the mean period of three jittered droplets,
// with gamma = 1 and a 10% strain). Because the cohesion
// scales as rho0^2 and the curvature term as rho0, the factor holds for water-like densities.
constexpr double kAkinciSigmaCalibration = 2.0;
// Becker & Teschner: the cohesion is the whole model, and it is not calibrated: its droplet
// does not hold together long enough to oscillate (tests/sim/test_surface_tension_slow.cpp), so
// the continuum estimate stands. A droplet of R = 10 dx rang through a 0.6 s run at 0.22 times
// this sigma, so the estimate errs towards a shorter capillary time step.
constexpr double kBeckerTeschnerSigmaCalibration = 1.0;
// The setup the Akinci calibration was measured in, and how far the rest density may stray
// before surface_tension_calibration_warning() speaks (the curvature share scales as rho0, the
// cohesion's as rho0^2: 20% off moves their sum by about 10%).
constexpr double kAkinciCalibratedSupport = 2.0;    // spacings
constexpr double kAkinciCalibratedDensity = 1000.0; // kg/m^3
constexpr double kAkinciDensityBand = 0.2;
// Midpoint-rule intervals of the sigma integrals over [0, H]: the integrands are piecewise
// polynomials, so this is exact to ~1e-7.
constexpr int kSigmaQuadratureIntervals = 4096;

} // namespace

namespace {

// surface_tension_sigma() for a coefficient of 1 (sigma is linear in the coefficient).
double sigma_per_coefficient(const Scene& scene, double particle_mass) {
  const Material& mat = scene.material;
  const double H = scene.support_radius(), rho0 = mat.rest_density;
  const double n = rho0 / particle_mass; // particles per m^3
  const double dr = H / kSigmaQuadratureIntervals;
  // int_0^H f(r) r^4 dr for the pair force magnitude f (attraction positive).
  double integral = 0;
  if (mat.surface_tension_model == SurfaceTensionModel::akinci) {
    // Akinci et al. 2013 eqs. 1-2: f = gamma m^2 C(r).
    const double c_norm = 32.0 / (kPi<double> * std::pow(H, 9));
    for (int k = 0; k < kSigmaQuadratureIntervals; ++k) {
      const double r = (k + 0.5) * dr;
      const double cubes = std::pow(H - r, 3) * std::pow(r, 3);
      const double C = c_norm * (2 * r > H ? cubes : 2 * cubes - std::pow(H, 6) / 64);
      integral += particle_mass * particle_mass * C * std::pow(r, 4) * dr;
    }
    integral *= kAkinciSigmaCalibration;
  } else {
    // Becker & Teschner 2007 eq. 13 with W taken at no less than the spacing (solver_impl.h):
    // f = m kappa r W(max(r, dx)).
    const CubicSplineSet<double> cubic(H);
    const MullerSet<double> muller(H);
    for (int k = 0; k < kSigmaQuadratureIntervals; ++k) {
      const double r = (k + 0.5) * dr, rw = std::max(r, scene.particle_spacing);
      const double W = scene.solver.kernel == KernelFamily::muller ? muller.density(rw * rw, rw)
                                                                   : cubic.density(rw * rw, rw);
      integral += particle_mass * r * W * std::pow(r, 4) * dr;
    }
    integral *= kBeckerTeschnerSigmaCalibration;
  }
  return kPi<double> / 8.0 * n * n * integral;
}

} // namespace

double surface_tension_sigma(const Scene& scene, double particle_mass) {
  if (!scene.effects.has(Effect::surface_tension) || !(particle_mass > 0)) return 0.0;
  const Material& mat = scene.material;
  if (mat.surface_tension_target_sigma > 0) return mat.surface_tension_target_sigma;
  return mat.surface_tension * sigma_per_coefficient(scene, particle_mass);
}

std::string surface_tension_calibration_warning(const Scene& scene) {
  if (!scene.effects.has(Effect::surface_tension)) return "";
  const Material& mat = scene.material;
  if (mat.surface_tension_model != SurfaceTensionModel::akinci)
    return "surface tension: becker_teschner's sigma (surface_tension_sigma in run.json, used by "
           "the capillary step limit) is an uncalibrated estimate, see docs/scene-format.md";
  std::string differs;
  auto add = [&](const std::string& what) { differs += (differs.empty() ? "" : ", ") + what; };
  if (scene.solver.kernel != KernelFamily::cubic_spline) add("kernel muller");
  if (std::abs(scene.solver.support_radius - kAkinciCalibratedSupport) > 1e-9)
    add("support radius " + std::to_string(scene.solver.support_radius) + " spacings");
  if (std::abs(mat.rest_density / kAkinciCalibratedDensity - 1) > kAkinciDensityBand)
    add("rest density " + std::to_string(mat.rest_density) + " kg/m^3");
  if (differs.empty()) return "";
  return "surface tension: akinci's sigma was calibrated with the cubic spline, support radius "
         "2 spacings and water's density; with " +
         differs + " the sigma in run.json and the capillary step limit are estimates";
}

double surface_tension_coefficient(const Scene& scene, double particle_mass) {
  if (!scene.effects.has(Effect::surface_tension) || !(particle_mass > 0)) return 0.0;
  const Material& mat = scene.material;
  if (mat.surface_tension_target_sigma > 0)
    return mat.surface_tension_target_sigma / sigma_per_coefficient(scene, particle_mass);
  return mat.surface_tension;
}

const char* step_limit_name(StepLimit limit) {
  switch (limit) {
  case StepLimit::cfl:
    return "cfl";
  case StepLimit::force:
    return "force";
  case StepLimit::viscous:
    return "viscous";
  case StepLimit::dt_max:
    return "dt_max";
  case StepLimit::frame:
    return "frame";
  case StepLimit::floor:
    return "floor";
  case StepLimit::capillary:
    return "capillary";
  }
  return "?";
}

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

std::vector<LoadedCollider> load_colliders(const Scene& scene) {
  std::vector<LoadedCollider> out;
  for (const ColliderSpec& spec : scene.colliders) {
    colliders::ColliderPlacement placement;
    placement.translation = spec.translation;
    placement.rotation_degrees = spec.rotation;
    placement.scale = spec.scale;
    LoadedCollider c;
    c.mesh = colliders::load_collider(spec.mesh, placement);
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

InitialState sample_scene(const Scene& scene) {
  InitialState state;
  const double s = scene.particle_spacing;
  const Vec3 origin = local_origin(scene);
  const bool walls = scene.effects.has(Effect::walls);
  // Walls: one layer of boundary particles (Akinci et al. 2012) exactly on the container faces,
  // and the fluid lattice starting `gap` inside them, where gap is chosen so that a particle of
  // the first fluid layer at a flat wall starts exactly at rest density: the layer's
  // contribution sum_b psi_b W equals the missing half-space of fluid (gap = 1.10 s for the
  // cubic spline with H = 2s). At gap s/2 that particle would start at 1.55 rho0, at gap s at
  // 1.064 rho0 -- a pressure of 0.5 k that blows surface particles off the walls. Without
  // walls the lattice starts s/2 inside the container.
  const double gap = walls ? wall_gap(scene) : 0.5 * s;
  // Mesh colliders: fluid lattice points inside a solid, or closer than the wall gap to its
  // surface (where they would start compressed against its boundary layer), are not sampled.
  const std::vector<LoadedCollider> solids = load_colliders(scene);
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
  std::array<int, 3> count{};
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

  for (int a = 0; a < 3; ++a)
    state.extent[a] = extent[a];
  if (walls) {
    // The max faces snap inward onto the lattice: each lies `gap` beyond the last lattice layer
    // (moving by less than one spacing), so a fluid that fills the container up to a max face
    // also starts at rest density there (left at the container face, the remainder of
    // extent/s would open a gap of up to 2.1 s: -15% density at the face, -39% at corners).
    for (int a = 0; a < 3; ++a)
      state.extent[a] = std::min(extent[a], 2 * gap + (count[a] - 1) * s);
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
  const double H = scene.support_radius();
  for (const LoadedCollider& c : solids) {
    for (const std::string& w : c.mesh.warnings)
      state.warnings.push_back(w);
    for (const auto& p : colliders::sample_surface(c.mesh, s)) {
      const Vec3 local{p[0] - origin[0], p[1] - origin[1], p[2] - origin[2]};
      bool reachable = true;
      for (int a = 0; a < 3; ++a)
        reachable = reachable && local[a] >= -H && local[a] <= state.extent[a] + H;
      if (reachable) state.boundary.push_back(local);
    }
    SolidGuard guard;
    guard.field = std::make_shared<colliders::SignedDistanceField>(c.mesh, kSolidFieldVoxel * s,
                                                                   kSolidFieldBand * H);
    for (int a = 0; a < 3; ++a) {
      guard.lower[a] = c.mesh.min[a] - origin[a];
      guard.upper[a] = c.mesh.max[a] - origin[a];
    }
    state.solids.push_back(std::move(guard));
  }
  return state;
}

Solver::Solver(const Scene& scene) {
  InitialState state = sample_scene(scene);
  impl_ = scene.solver.precision == Precision::double_precision
              ? make_solver_double(scene, std::move(state))
              : make_solver_float(scene, std::move(state));
}
Solver::~Solver() = default;
Solver::Solver(Solver&&) noexcept = default;
Solver& Solver::operator=(Solver&&) noexcept = default;

AdvanceReport Solver::advance_to(double time) {
  return impl_->advance_to(time);
}
double Solver::step(double max_dt) {
  return impl_->step(max_dt);
}
double Solver::time() const {
  return impl_->time();
}
std::uint64_t Solver::steps() const {
  return impl_->steps();
}
const WorkCounters& Solver::counters() const {
  return impl_->counters();
}
StateStats Solver::stats() const {
  return impl_->stats();
}
std::size_t Solver::fluid_count() const {
  return impl_->fluid_count();
}
std::size_t Solver::boundary_count() const {
  return impl_->boundary_count();
}
double Solver::particle_mass() const {
  return impl_->particle_mass();
}
double Solver::support_radius() const {
  return impl_->support_radius();
}
double Solver::speed_of_sound() const {
  return impl_->speed_of_sound();
}

double Solver::surface_tension_sigma() const {
  return impl_->surface_tension_sigma();
}

double Solver::surface_tension_coefficient() const {
  return impl_->surface_tension_coefficient();
}
const Scene& Solver::scene() const {
  return impl_->scene();
}
std::size_t Solver::memory_bytes() const {
  return impl_->memory_bytes();
}
std::string Solver::kernel_name() const {
  return impl_->kernel_name();
}
void Solver::fill_frame(cache::ParticleFrame& frame, int index) const {
  impl_->fill_frame(frame, index);
}
std::vector<Vec3> Solver::positions() const {
  return impl_->positions();
}
const std::vector<std::string>& Solver::setup_warnings() const {
  return impl_->setup_warnings();
}
std::vector<std::int32_t> Solver::ids() const {
  return impl_->ids();
}
std::vector<Vec3> Solver::velocities() const {
  return impl_->velocities();
}
std::vector<Vec3> Solver::accelerations() const {
  return impl_->accelerations();
}
std::vector<double> Solver::densities() const {
  return impl_->densities();
}
std::vector<double> Solver::pressures() const {
  return impl_->pressures();
}
std::vector<Vec3> Solver::boundary_positions() const {
  return impl_->boundary_positions();
}
std::vector<double> Solver::boundary_volumes() const {
  return impl_->boundary_volumes();
}
void Solver::set_particles(const std::vector<Vec3>& positions,
                           const std::vector<Vec3>& velocities) {
  impl_->set_particles(positions, velocities);
}
void Solver::set_warning_handler(std::function<void(const std::string&)> handler) {
  impl_->set_warning_handler(std::move(handler));
}

std::vector<char> Solver::checkpoint() const {
  return impl_->checkpoint();
}

void Solver::restore(const std::vector<char>& bytes) {
  impl_->restore(bytes);
}

} // namespace tait::sim
