// The solver's state: what the stages of a step read and write (docs/architecture.md, "The
// solver step"). A plain struct, templated on the floating-point type of the hot arrays; the
// stages are free functions in their own headers (neighbours.h, density.h, pressure_solver.h,
// forces.h, integrate.h, boundaries.h, sources.h, time_step.h, relaxation.h, checkpoint.h).
//
// Positions are stored relative to the container's min corner (the local origin, kept in
// double), so float positions keep ~1e-7 of the container size wherever the scene sits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tait/colliders/collider.h"
#include "tait/sim/column.h"
#include "tait/sim/grid.h"
#include "tait/sim/kernels.h"
#include "tait/sim/scene.h"
#include "tait/sim/solver.h"

namespace tait::sim {

// Particles per TBB task in the particle loops: large enough to amortise scheduling, small
// enough (~40 tasks at 16k particles) to balance two to a few dozen threads.
inline constexpr std::size_t kGrain = 256;
// Fixed block size of the deterministic reductions (the split tree depends only on n).
inline constexpr std::size_t kReduceGrain = 2048;
// Grid cells allowed per particle before cells grow beyond the support radius: the cell tables
// then stay within 2 * 4 bytes * kCellsPerParticle per particle however large the container.
inline constexpr std::size_t kCellsPerParticle = 4;
inline constexpr std::size_t kMinCells = 1u << 16;
// Where a wall clamp puts a particle, in spacings inside the wall plane (or outside a collider's
// surface): near the distance at which a flat boundary layer pushes hardest (sum_b -g(r) dy
// over the layer, per unit pressure term, for the cubic spline at support 2 spacings: 0.15 at
// 0.05 s, 0.66 at 0.25 s, 1.01 at 0.5 s, 1.05 at 0.6 s, 0.58 at the 1.1 s wall gap), and short
// of the gap at which fluid rests.
inline constexpr double kClampInset = 0.5;

/// A mesh collider as the time step sees it: its signed distance field (world coordinates of its
/// pose at time 0) and the box, in local coordinates, outside which no particle can be inside it.
/// A moving collider's guard also holds its pose now (moving_colliders.h): a world point p is
/// looked up at rest_centre + to_rest (p - centre), and the solid moves at velocity +
/// angular_velocity x (p - centre).
struct SolidGuard {
  std::shared_ptr<const colliders::SignedDistanceField> field;
  Vec3 lower{}, upper{}; ///< local, m: the mesh's bounding box (now, for a moving one)
  bool moving = false;
  Vec3 rest_lower{}, rest_upper{}; ///< local, m: the box at time 0 (moving)
  Vec3 rest_centre{}, centre{};    ///< world, m: the placed origin at time 0 and now (moving)
  std::array<std::array<double, 3>, 3> to_rest{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};
  Vec3 velocity{}, angular_velocity{}; ///< m/s, rad/s (moving)
};

/// A moving collider's boundary particles (scene colliders[i].motion): their offsets from its
/// pivot at time 0 (its guard's rest_centre) and their own Akinci volumes (a rigid body's own
/// samples: its volumes do not change as it moves past other walls).
struct MovingBody {
  std::size_t collider = 0;                             ///< index into Scene::colliders
  std::array<std::array<double, 3>, 3> rest_rotation{}; ///< R at time 0
  std::vector<Vec3> offsets;                            ///< world, m: sample - the pivot at time 0
  std::vector<double> psi;                              ///< kg/m^3
  std::size_t guard = 0;                                ///< its SolidGuard
};

/// A moving collider as sampled (sampling.cpp): its boundary particles at time 0 (local).
struct MovingSamples {
  std::size_t collider = 0; ///< index into Scene::colliders
  std::vector<Vec3> points;
  std::size_t guard = 0; ///< index into InitialState::solids
};

/// Particles handed to the core: local coordinates (world - origin), in double.
struct InitialState {
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;
  std::vector<Vec3> boundary;
  std::vector<SolidGuard> solids;    ///< one per mesh collider
  std::vector<MovingSamples> moving; ///< moving colliders' samples (not in `boundary`)
  std::vector<std::string> warnings; ///< from loading the colliders (e.g. a mesh reoriented)
  /// Extent of the walled box (m, from the container's min corner): the container's, with the
  /// max faces snapped inward (by less than one spacing) onto the fluid lattice.
  Vec3 extent{};
  /// Distance from a flat wall's boundary layer to the first fluid layer, m (wall_gap()).
  double gap = 0;
};

/// Local origin of a scene: the container's min corner.
inline Vec3 local_origin(const Scene& s) {
  return s.container_min;
}

/// The fluid particles: a structure of arrays in cell-sorted order (re-sorted every step).
template <typename Real> struct FluidParticles {
  Column<Real> x, y, z;      ///< position, m (local coordinates)
  Column<Real> vx, vy, vz;   ///< velocity, m/s
  Column<Real> ax, ay, az;   ///< acceleration of the last force pass, m/s^2
  Column<Real> rho, inv_rho; ///< density, kg/m^3, and its inverse
  Column<Real> pterm;        ///< p/rho^2 (density-weighted form) or p (average form)
  Column<Real> nx, ny, nz;   ///< Akinci normals (allocated only for that surface tension)
  /// Per-particle state the pressure solver keeps from step to step (its warm start), the first
  /// solver_state_count of them allocated; sorted, emitted (as 0), removed and checkpointed with
  /// the particles.
  std::array<Column<Real>, 4> solver_state;
  std::size_t solver_state_count = 0;
  Column<Real> alpha;            ///< DFSPH's factor alpha_i (allocated only for DFSPH)
  Column<Real> solve_scratch;    ///< DFSPH's per-iteration kappa_i / rho_i
  Column<Real> scratch;          ///< gather target of the sort
  Column<std::int32_t> id;       ///< stable particle id
  Column<std::int32_t> iscratch; ///< gather target of the ids; removal marks in the drift
  Column<std::uint32_t> keys, order;
  std::size_t n = 0;        ///< particles present
  std::size_t id_limit = 0; ///< ids run below this (fewer are present after removals)
  std::size_t sampled = 0;  ///< particles the scene sampled (ids below this)
  NeighbourGrid<Real> grid;

  /// The columns sorted and checkpointed with the particles (the rest is derived per step).
  std::array<Column<Real>*, 9> state_columns() {
    return {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az};
  }
  std::array<const Column<Real>*, 9> state_columns() const {
    return {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az};
  }
  std::size_t bytes() const {
    std::size_t total = 0;
    for (const Column<Real>* c : {&x, &y, &z, &vx, &vy, &vz, &ax, &ay, &az, &rho, &pterm, &inv_rho,
                                  &scratch, &nx, &ny, &nz, &alpha, &solve_scratch})
      total += c->bytes();
    for (const Column<Real>& c : solver_state)
      total += c.bytes();
    return total + id.bytes() + iscratch.bytes() + keys.bytes() + order.bytes() + grid.bytes();
  }
};

/// The boundary particles (walls and colliders, Akinci et al. 2012), sorted by cell once; with
/// moving colliders re-placed and re-sorted every step (moving_colliders.h).
template <typename Real> struct BoundaryParticles {
  Column<Real> x, y, z;    ///< position, m (local coordinates)
  Column<Real> psi;        ///< psi_b = rho0 V_b, kg/m^3 (Akinci et al. 2012 eq. 5)
  Column<Real> vx, vy, vz; ///< velocity, m/s (0 but on a moving collider)
  std::size_t n = 0;
  NeighbourGrid<Real> grid;
  /// The static boundary (walls, static colliders) in its sorted order, kept to rebuild the
  /// arrays when colliders move (empty otherwise).
  std::vector<Vec3> fixed_points;
  std::vector<Real> fixed_psi;
  std::size_t bytes() const {
    return x.bytes() + y.bytes() + z.bytes() + psi.bytes() + vx.bytes() + vy.bytes() + vz.bytes() +
           grid.bytes() + fixed_points.size() * sizeof(Vec3) + fixed_psi.size() * sizeof(Real);
  }
};

/// An emitter's nozzle as the step sees it (sources.h).
struct Nozzle {
  std::vector<Vec3> points; ///< local coordinates of the opening's lattice
  Vec3 normal{};            ///< unit, along the velocity
  Vec3 velocity{};          ///< m/s
  double speed = 0, start = 0, end = 0;
  std::size_t cap = 0;
};
/// What a nozzle has done so far (checkpointed).
struct NozzleState {
  std::uint64_t emitted = 0;
  double travelled = 0; ///< m since the last layer (starts at one spacing: a layer at start)
};

/// A pressure probe's running mean since its last sample (checkpointed): sum dt p and sum dt.
struct ProbeState {
  double pressure_sum = 0; ///< Pa s
  double weight = 0;       ///< s
};

template <typename Real> class PressureSolver;

/// The solver's whole state.
template <typename Real> struct SolverCore {
  Scene scene;
  Vec3 origin{};                    ///< world position of the local origin, m
  double extent[3] = {0, 0, 0};     ///< walled box from the origin, m
  double H = 0;                     ///< support radius, m
  double h = 0;                     ///< smoothing length H/2, m (time-step criteria)
  double rho0 = 0;                  ///< rest density, kg/m^3
  double mass = 0;                  ///< particle mass, kg
  double signal_speed = 0;          ///< the pressure solver's CFL sound speed, m/s
  double viscosity_sound_speed = 0; ///< the artificial viscosity's c, m/s
  double surface_tension = 0;       ///< the surface tension model's coefficient
  double sigma = 0;                 ///< the surface tension it gives, N/m
  double wall_shear_scale = 0;      ///< wall_law: w0 / C_wet, 1/m (effects/wall_law.h)
  CubicSplineSet<Real> cubic;       ///< kernels, both built (one is used)
  MullerSet<Real> muller;
  FluidParticles<Real> fluid;
  BoundaryParticles<Real> boundary;
  std::vector<SolidGuard> solids; ///< mesh colliders' guards
  std::vector<MovingBody> bodies; ///< moving colliders
  double collider_speed = 0;      ///< fastest point of a moving collider over its motion, m/s
  std::vector<Nozzle> nozzles;    ///< emitters
  std::vector<NozzleState> nozzle_state;
  std::vector<ProbeState> probe_state; ///< one per scene probe (checkpointed)
  std::uint64_t next_probe_sample = 0; ///< index k of the next sample, at k / probe_rate
  double emitter_speed = 0;            ///< fastest nozzle, m/s
  unsigned open_mask = 0;              ///< bit 2 axis + side per open face (container.open)
  unsigned active = 0;                 ///< effect bits composed now (relaxation uses fewer)
  bool relaxing = false;               ///< in the start-up relaxation's pseudo-steps
  Real gravity[3] = {0, 0, 0};         ///< m/s^2, in Real
  std::unique_ptr<PressureSolver<Real>> pressure; ///< the pressure solve stage (never null)

  double time = 0; ///< s
  std::uint64_t steps = 0;
  double v2max = 0, a2max = 0;     ///< largest |v|^2 and |a|^2 after the last step
  double rho_max = 0;              ///< largest fluid density after the last step, kg/m^3
  bool compression_warned = false; ///< warn_compression has warned in this process
  double last_dt = 0;              ///< the last step's dt, s (0 before the first)
  double pressure_interval = 0;    ///< s the DFSPH frame pressure averages over (since advance_to)
  WorkCounters counters;
  std::vector<std::string> setup_warnings;
  std::function<void(const std::string&)> warning;

  explicit SolverCore(const Scene& s)
      : scene(s), origin(local_origin(s)), H(s.support_radius()), h(0.5 * H),
        rho0(s.material.rest_density), cubic(Real(H)), muller(Real(H)),
        probe_state(s.probes.size()) {}

  bool has(Effect e) const { return (active & effect_bit(e)) != 0; }
  bool any_open() const { return open_mask != 0; }
  bool density_weighted() const {
    return scene.solver.pressure_form == PressureForm::density_weighted;
  }
  /// Grid box (local coordinates): the walled box widened by two support radii.
  std::array<Real, 3> grid_lower() const { return {Real(-2 * H), Real(-2 * H), Real(-2 * H)}; }
  std::array<Real, 3> grid_upper() const {
    return {Real(extent[0] + 2 * H), Real(extent[1] + 2 * H), Real(extent[2] + 2 * H)};
  }
  /// Pressure of particle i, Pa, from the stored pressure term.
  double pressure_of(std::size_t i) const {
    return density_weighted() ? double(fluid.pterm[i]) * double(fluid.rho[i]) * double(fluid.rho[i])
                              : double(fluid.pterm[i]);
  }
};

/// Calls fn(kernels) with the scene's kernel set: the one place the kernel choice is dispatched
/// to compile-time code.
template <typename Real, class Fn> void with_kernels(const SolverCore<Real>& core, Fn&& fn) {
  if (core.scene.solver.kernel == KernelFamily::muller)
    fn(core.muller);
  else
    fn(core.cubic);
}

/// The density kernel W(r) of the scene's kernel set at r^2 (m^2), evaluated in Real.
template <typename Real> double density_kernel_value(const SolverCore<Real>& core, double r2) {
  return core.scene.solver.kernel == KernelFamily::muller
             ? double(core.muller.density(Real(r2), std::sqrt(Real(r2))))
             : double(core.cubic.density(Real(r2), std::sqrt(Real(r2))));
}

} // namespace tait::sim
