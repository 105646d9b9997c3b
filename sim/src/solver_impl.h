// The solver core, templated on the floating-point type of the hot arrays (instantiated for
// float in solver_float.cpp and double in solver_double.cpp).
//
// One step (kick-drift-kick leapfrog, e.g. Monaghan 2005 sec. 9 / Verlet):
//   v += a dt/2; x += v dt;      (kick, drift; walls clamp as a last resort)
//   sort by cell;                 (stable counting sort, every step)
//   density pass;                 (rho, Tait pressure)
//   force pass;                   (all active pairwise effects fused, one neighbour pass)
//   v += a dt/2                   (kick; max speed, max acceleration, finite check)
// Positions are stored relative to the container's min corner (the local origin, kept in
// double), so float positions keep ~1e-7 of the container size wherever the scene sits.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "tait/colliders/collider.h"
#include "tait/errors.h"
#include "tait/sim/column.h"
#include "tait/sim/grid.h"
#include "tait/sim/kernels.h"
#include "tait/sim/solver.h"

namespace tait::sim {

/// Particles handed to the core: local coordinates (world - origin), in double.
/// A mesh collider as the time step sees it: its signed distance field (world coordinates) and
/// the box, in local coordinates, outside which no particle can be inside it.
struct SolidGuard {
  std::shared_ptr<const colliders::SignedDistanceField> field;
  Vec3 lower{}, upper{}; ///< local, m: the mesh's bounding box
};

struct InitialState {
  std::vector<Vec3> positions;
  std::vector<Vec3> velocities;
  std::vector<Vec3> boundary;
  std::vector<SolidGuard> solids;    ///< one per mesh collider
  std::vector<std::string> warnings; ///< from loading the colliders (e.g. a mesh reoriented)
  /// Extent of the walled box (m, from the container's min corner): the container's, with the
  /// max faces snapped inward (by less than one spacing) onto the fluid lattice.
  Vec3 extent{};
};

/// Local origin of a scene: the container's min corner.
inline Vec3 local_origin(const Scene& s) {
  return s.container_min;
}

/// Fluid lattice (spacing s, first point s/2 inside the container's min corner) clipped to the
/// fluid blocks, and the container walls sampled evenly (spacing <= s, corners included).
InitialState sample_scene(const Scene& scene);
/// Distance (m) between a flat wall's boundary layer and the first fluid layer at which that
/// layer starts at rest density (see sample_scene).
double wall_gap(const Scene& scene);

/// Solver interface the facade forwards to.
class Solver::Impl {
public:
  virtual ~Impl() = default;
  virtual AdvanceReport advance_to(double time) = 0;
  virtual double step(double max_dt) = 0;
  virtual double time() const = 0;
  virtual std::uint64_t steps() const = 0;
  virtual const WorkCounters& counters() const = 0;
  virtual StateStats stats() const = 0;
  virtual std::size_t fluid_count() const = 0;
  virtual std::size_t boundary_count() const = 0;
  virtual double particle_mass() const = 0;
  virtual double support_radius() const = 0;
  virtual double speed_of_sound() const = 0;
  virtual double surface_tension_sigma() const = 0;
  virtual double surface_tension_coefficient() const = 0;
  virtual const Scene& scene() const = 0;
  virtual std::size_t memory_bytes() const = 0;
  virtual std::string kernel_name() const = 0;
  virtual void fill_frame(cache::ParticleFrame& frame, int index) const = 0;
  virtual std::vector<Vec3> positions() const = 0;
  virtual std::vector<std::int32_t> ids() const = 0;
  virtual const std::vector<std::string>& setup_warnings() const = 0;
  virtual std::vector<Vec3> velocities() const = 0;
  virtual std::vector<Vec3> accelerations() const = 0;
  virtual std::vector<double> densities() const = 0;
  virtual std::vector<double> pressures() const = 0;
  virtual std::vector<Vec3> boundary_positions() const = 0;
  virtual std::vector<double> boundary_volumes() const = 0;
  virtual void set_particles(const std::vector<Vec3>& positions,
                             const std::vector<Vec3>& velocities) = 0;
  virtual void set_warning_handler(std::function<void(const std::string&)> handler) = 0;
  virtual std::vector<char> checkpoint() const = 0;
  virtual void restore(const std::vector<char>& bytes) = 0;
};

std::unique_ptr<Solver::Impl> make_solver_float(const Scene& scene, InitialState state);
std::unique_ptr<Solver::Impl> make_solver_double(const Scene& scene, InitialState state);

// Bits of the pairwise effect set a force pass is instantiated for.
inline constexpr unsigned kPressureBit = 1u;
inline constexpr unsigned kViscosityBit = 2u;
inline constexpr unsigned kArtificialBit = 4u;
inline constexpr unsigned kWallsBit = 8u;
inline constexpr unsigned kFrictionBit = 16u;
inline constexpr unsigned kSurfaceBit = 32u;
inline constexpr unsigned kPairMasks = 64u;

// Particles per TBB task in the particle loops: large enough to amortise scheduling, small
// enough (~40 tasks at 16k particles) to balance two to a few dozen threads.
inline constexpr std::size_t kGrain = 256;
// Candidates per block of the lane-blocked pair loops: 32 bytes of lanes (8 floats, 4
// doubles), one AVX register or two SSE registers; rows hold ~20 candidates, so wider blocks
// would waste most lanes of a row's last block.
template <typename Real> inline constexpr int kPairLanes = static_cast<int>(32 / sizeof(Real));
// Where a wall clamp puts a particle, in spacings inside the wall plane: near the distance at
// which a flat boundary layer pushes hardest (sum_b -g(r) dy over the layer, per unit pressure
// term, for the cubic spline at support 2 spacings: 0.15 at 0.05 s, 0.66 at 0.25 s, 1.01 at
// 0.5 s, 1.05 at 0.6 s, 0.58 at the 1.1 s wall gap), and short of the gap at which fluid rests.
inline constexpr double kClampInset = 0.5;
// Start-up relaxation (relax_overlaps): triggered when a particle starts above this density
// ratio, the hard-case band's upper end (a sampled scene starts within 1.005).
inline constexpr double kRelaxTrigger = 1.3;
// ... and run until every particle is within this ratio: the 1% compression of a typical
// density_error (the pressure there is 7% of the stiffness, no blast).
inline constexpr double kRelaxTarget = 1.01;
// Most pseudo-steps it may take: at the force limit a step moves the most compressed particle
// by 0.03 h, so 2000 steps can carry it some 30 spacings, far more than any overlap needs.
inline constexpr std::uint64_t kMaxRelaxSteps = 2000;
// Emitters: a nozzle point is skipped while a particle is closer than this, in spacings (a
// lattice neighbour is 1 spacing away; half of that would start a pair at ~1.5x rest density).
inline constexpr double kEmitClearance = 0.5;
// Fixed block size of the deterministic reductions (the split tree depends only on n).
inline constexpr std::size_t kReduceGrain = 2048;
// Grid cells allowed per particle before cells grow beyond the support radius: the cell tables
// then stay within 2 * 4 bytes * kCellsPerParticle per particle however large the container.
inline constexpr std::size_t kCellsPerParticle = 4;
inline constexpr std::size_t kMinCells = 1u << 16;

template <typename Real> class SolverCore final : public Solver::Impl {
public:
  SolverCore(const Scene& scene, InitialState state)
      : scene_(scene), origin_(local_origin(scene)), cubic_(Real(scene.support_radius())),
        muller_(Real(scene.support_radius())) {
    const Material& m = scene_.material;
    H_ = scene_.support_radius();
    h_ = 0.5 * H_;
    rho0_ = m.rest_density;
    k_ = m.stiffness;
    gamma_ = m.exponent;
    gamma_int_ = std::abs(gamma_ - std::round(gamma_)) < 1e-12;
    mu_ = m.viscosity;
    mu_wall_ = m.wall_friction;
    akinci_ = m.surface_tension_model == SurfaceTensionModel::akinci;
    alpha_ = m.artificial_viscosity;
    c_ = scene_.effects.has(Effect::pressure) ? m.speed_of_sound : 0.0;
    for (int a = 0; a < 3; ++a)
      extent_[a] = state.extent[a];
    pair_mask_ = (scene_.effects.has(Effect::pressure) ? kPressureBit : 0u) |
                 (scene_.effects.has(Effect::viscosity) ? kViscosityBit : 0u) |
                 (scene_.effects.has(Effect::artificial_viscosity) ? kArtificialBit : 0u) |
                 (scene_.effects.has(Effect::walls) ? kWallsBit : 0u) |
                 (scene_.effects.has(Effect::wall_friction) ? kFrictionBit : 0u) |
                 (scene_.effects.has(Effect::surface_tension) ? kSurfaceBit : 0u);
    gravity_on_ = scene_.effects.has(Effect::gravity);
    for (int f = 0; f < kFaceCount; ++f)
      if (scene_.open_faces[f]) open_mask_ |= 1u << f;
    any_open_ = open_mask_ != 0;
    for (int a = 0; a < 3; ++a)
      g_[a] = gravity_on_ ? Real(scene_.gravity[a]) : Real(0);

    // Initial mass: an interior particle of the lattice has density exactly rho0 (Akinci et al.
    // 2012 and Ihmsen et al. 2014 choose m = rho0 V; here V = 1 / sum_lattice W, the lattice
    // sum of the density kernel, so the summation density of the initial lattice is rho0).
    const double s = scene_.particle_spacing;
    const int reach = static_cast<int>(std::ceil(H_ / s));
    double sum = 0;
    for (int i = -reach; i <= reach; ++i)
      for (int j = -reach; j <= reach; ++j)
        for (int k = -reach; k <= reach; ++k) {
          const double r2 = s * s * (i * i + j * j + k * k);
          sum += density_kernel_value(r2);
        }
    mass_ = rho0_ / sum;
    sigma_ = tait::sim::surface_tension_sigma(scene_, mass_);
    surface_tension_ = tait::sim::surface_tension_coefficient(scene_, mass_);

    if (scene_.effects.has(Effect::walls)) setup_boundary(state.boundary);
    solids_ = std::move(state.solids);
    setup_warnings_ = std::move(state.warnings);
    if (const std::string w = surface_tension_calibration_warning(scene_); !w.empty())
      setup_warnings_.push_back(w);
    load_fluid(state.positions, state.velocities);
  }

  // ---------------------------------------------------------------------------------------
  AdvanceReport advance_to(double target) override {
    AdvanceReport report;
    report.dt_min = std::numeric_limits<double>::infinity();
    bool warned = false;
    while (time_ < target) {
      const double remaining = target - time_;
      StepLimit limit;
      double dt = choose_dt(limit);
      if (limit == StepLimit::floor) {
        ++report.dt_floor_hits;
        if (!warned && warning_) {
          std::ostringstream msg;
          msg << "time step at its floor time.dt_min = " << scene_.time.dt_min
              << " s at t = " << time_ << " s (step " << steps_
              << "); the scene is too stiff or the fluid is blowing up";
          warning_(msg.str());
        }
        warned = true;
      }
      bool land = false;
      if (dt >= remaining) {
        dt = remaining;
        land = true;
        limit = StepLimit::frame;
      } else if (dt > 0.5 * remaining) {
        // Two near-equal steps instead of a full one and a sliver.
        dt = 0.5 * remaining;
        limit = StepLimit::frame;
      }
      do_step(dt);
      time_ = land ? target : time_ + dt;
      ++report.steps;
      ++report.limits[static_cast<std::size_t>(limit)];
      report.dt_min = std::min(report.dt_min, dt);
      report.dt_max = std::max(report.dt_max, dt);
    }
    if (report.steps == 0) report.dt_min = 0;
    return report;
  }

  double step(double max_dt) override {
    StepLimit limit;
    const double dt = std::min(choose_dt(limit), max_dt);
    do_step(dt);
    time_ += dt;
    return dt;
  }

  double time() const override { return time_; }
  std::uint64_t steps() const override { return steps_; }
  const WorkCounters& counters() const override { return counters_; }
  std::size_t fluid_count() const override { return n_; }
  std::size_t boundary_count() const override { return nb_; }
  double particle_mass() const override { return mass_; }
  double support_radius() const override { return H_; }
  double speed_of_sound() const override { return c_; }
  double surface_tension_sigma() const override { return sigma_; }
  double surface_tension_coefficient() const override { return surface_tension_; }
  const Scene& scene() const override { return scene_; }
  std::string kernel_name() const override {
    return scene_.solver.kernel == KernelFamily::muller ? "muller" : "cubic_spline";
  }
  void set_warning_handler(std::function<void(const std::string&)> handler) override {
    warning_ = std::move(handler);
  }

  std::size_t memory_bytes() const override {
    std::size_t bytes = 0;
    for (const Column<Real>* c :
         {&x_,     &y_,       &z_,       &vx_, &vy_, &vz_, &ax_,   &ay_, &az_, &rho_,
          &pterm_, &inv_rho_, &scratch_, &bx_, &by_, &bz_, &bpsi_, &nx_, &ny_, &nz_})
      bytes += c->bytes();
    bytes += id_.bytes() + iscratch_.bytes() + keys_.bytes() + order_.bytes();
    bytes += grid_.bytes() + bgrid_.bytes();
    return bytes;
  }

  StateStats stats() const override {
    struct Acc {
      double compression = 0, max_error = -std::numeric_limits<double>::infinity();
      double min_ratio = std::numeric_limits<double>::infinity();
      double v2max = 0, ke = 0, pe = 0, px = 0, py = 0, pz = 0;
      std::size_t escaped = 0;
    };
    const double inv_rho0 = 1.0 / rho0_;
    const Vec3 g = scene_.gravity;
    const bool gravity = gravity_on_;
    const Acc total = tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, n_, kReduceGrain), Acc{},
        [&](const tbb::blocked_range<std::size_t>& r, Acc a) {
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const double ratio = double(rho_[i]) * inv_rho0;
            a.compression += std::max(ratio - 1.0, 0.0);
            a.max_error = std::max(a.max_error, ratio - 1.0);
            a.min_ratio = std::min(a.min_ratio, ratio);
            const double vx = vx_[i], vy = vy_[i], vz = vz_[i];
            const double v2 = vx * vx + vy * vy + vz * vz;
            a.v2max = std::max(a.v2max, v2);
            a.ke += v2;
            a.px += vx, a.py += vy, a.pz += vz;
            if (gravity) a.pe -= g[0] * double(x_[i]) + g[1] * double(y_[i]) + g[2] * double(z_[i]);
            if (outside(i)) ++a.escaped;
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
    s.time = time_;
    if (n_ > 0) {
      s.density_error_mean = total.compression / double(n_);
      s.density_error_max = total.max_error;
      s.density_ratio_min = total.min_ratio;
    }
    s.max_speed = std::sqrt(total.v2max);
    s.kinetic_energy = 0.5 * mass_ * total.ke;
    s.potential_energy = mass_ * total.pe;
    s.momentum = {mass_ * total.px, mass_ * total.py, mass_ * total.pz};
    s.escaped = total.escaped;
    s.particles = n_;
    return s;
  }

  void fill_frame(cache::ParticleFrame& frame, int index) const override {
    frame.resize(n_);
    const std::vector<std::uint32_t> slot = id_order_slots();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const std::size_t k = slot[i];
                          frame.position[k] = {origin_[0] + double(x_[i]),
                                               origin_[1] + double(y_[i]),
                                               origin_[2] + double(z_[i])};
                          frame.velocity[k] = {float(vx_[i]), float(vy_[i]), float(vz_[i])};
                          frame.density[k] = float(rho_[i]);
                          frame.pressure[k] = float(pressure_of(i));
                          frame.id[k] = id_[i];
                        }
                      });
    cache::FrameMetadata& m = frame.meta;
    m.frame = index;
    m.time = time_;
    m.particle_mass = mass_;
    m.rest_density = rho0_;
    m.particle_spacing = scene_.particle_spacing;
    m.support_radius = H_;
    m.kernel = kernel_name();
    m.scene_name = scene_.name;
    m.scene_hash = scene_.hash;
  }

  std::vector<Vec3> positions() const override {
    return by_id3([&](std::size_t i) {
      return Vec3{origin_[0] + double(x_[i]), origin_[1] + double(y_[i]),
                  origin_[2] + double(z_[i])};
    });
  }
  std::vector<Vec3> velocities() const override {
    return by_id3([&](std::size_t i) {
      return Vec3{double(vx_[i]), double(vy_[i]), double(vz_[i])};
    });
  }
  std::vector<Vec3> accelerations() const override {
    return by_id3([&](std::size_t i) {
      return Vec3{double(ax_[i]), double(ay_[i]), double(az_[i])};
    });
  }
  const std::vector<std::string>& setup_warnings() const override { return setup_warnings_; }
  std::vector<std::int32_t> ids() const override {
    std::vector<std::int32_t> out(n_);
    const std::vector<std::uint32_t> slot = id_order_slots();
    for (std::size_t i = 0; i < n_; ++i)
      out[slot[i]] = id_[i];
    return out;
  }
  std::vector<double> densities() const override {
    std::vector<double> out(n_);
    const std::vector<std::uint32_t> slot = id_order_slots();
    for (std::size_t i = 0; i < n_; ++i)
      out[slot[i]] = rho_[i];
    return out;
  }
  std::vector<double> pressures() const override {
    std::vector<double> out(n_);
    const std::vector<std::uint32_t> slot = id_order_slots();
    for (std::size_t i = 0; i < n_; ++i)
      out[slot[i]] = pressure_of(i);
    return out;
  }
  std::vector<Vec3> boundary_positions() const override {
    std::vector<Vec3> out(nb_);
    for (std::size_t b = 0; b < nb_; ++b)
      out[b] = {origin_[0] + double(bx_[b]), origin_[1] + double(by_[b]),
                origin_[2] + double(bz_[b])};
    return out;
  }
  std::vector<double> boundary_volumes() const override {
    std::vector<double> out(nb_);
    for (std::size_t b = 0; b < nb_; ++b)
      out[b] = double(bpsi_[b]) / rho0_;
    return out;
  }

  void set_particles(const std::vector<Vec3>& positions,
                     const std::vector<Vec3>& velocities) override {
    std::vector<Vec3> local(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i)
      for (int a = 0; a < 3; ++a)
        local[i][a] = positions[i][a] - origin_[a];
    load_fluid(local, velocities);
  }

  // ---------------------------------------------------------------------------------------
  // Checkpoint: a fixed header, then the particle columns in sorted order. The derived arrays
  // (density, pressure term, 1/rho) and the grid are not stored: the next step sorts and
  // evaluates them from positions alone before using them, and stats()/fill_frame() of the
  // restored state recompute them below.
  struct CheckpointHeader {
    char magic[8] = {'T', 'A', 'I', 'T', 'C', 'K', 'P', '2'};
    std::uint32_t real_bytes = sizeof(Real);
    std::uint32_t reserved = 0;
    std::uint64_t particles = 0; ///< present now (fewer than id_limit after removals)
    std::uint64_t id_limit = 0;  ///< ids run below this
    std::uint64_t scene_hash_length = 0;
    double time = 0, v2max = 0, a2max = 0;
    std::uint64_t steps = 0;
    WorkCounters counters;
  };

  std::vector<char> checkpoint() const override {
    CheckpointHeader h;
    h.particles = n_;
    h.id_limit = id_limit_;
    h.scene_hash_length = scene_.hash.size();
    h.time = time_, h.v2max = v2max_, h.a2max = a2max_;
    h.steps = steps_;
    h.counters = counters_;
    const std::size_t total = sizeof h + scene_.hash.size() +
                              n_ * (9 * sizeof(Real) + sizeof(std::int32_t)) +
                              nozzle_state_.size() * sizeof(NozzleState);
    std::vector<char> out(total);
    char* p = out.data();
    std::memcpy(p, &h, sizeof h);
    p += sizeof h;
    if (!scene_.hash.empty()) std::memcpy(p, scene_.hash.data(), scene_.hash.size());
    p += scene_.hash.size();
    for (const Column<Real>* c : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_}) {
      std::memcpy(p, c->data(), n_ * sizeof(Real));
      p += n_ * sizeof(Real);
    }
    std::memcpy(p, id_.data(), n_ * sizeof(std::int32_t));
    p += n_ * sizeof(std::int32_t);
    if (!nozzle_state_.empty())
      std::memcpy(p, nozzle_state_.data(), nozzle_state_.size() * sizeof(NozzleState));
    return out;
  }

  void restore(const std::vector<char>& bytes) override {
    CheckpointHeader h;
    if (bytes.size() < sizeof h) throw InputError("checkpoint: truncated header");
    std::memcpy(&h, bytes.data(), sizeof h);
    const CheckpointHeader expected;
    if (std::memcmp(h.magic, expected.magic, sizeof h.magic) != 0)
      throw InputError("checkpoint: not a tait checkpoint (magic)");
    if (h.real_bytes != sizeof(Real))
      throw InputError("checkpoint: written in another precision than solver.precision");
    // The ids of a checkpoint run below the count the scene samples plus what its emitters
    // added (at most their caps); fewer particles than that are present after some left
    // through an open face.
    if (h.id_limit < sampled_ || h.id_limit > x_.size() || h.particles > h.id_limit)
      throw InputError("checkpoint: holds " + std::to_string(h.particles) + " of " +
                       std::to_string(h.id_limit) + " particles, the scene samples " +
                       std::to_string(sampled_) + " and may emit up to " +
                       std::to_string(x_.size() - sampled_));
    const std::size_t count = static_cast<std::size_t>(h.particles);
    const std::size_t limit = static_cast<std::size_t>(h.id_limit);
    const std::size_t need = sizeof h + h.scene_hash_length +
                             count * (9 * sizeof(Real) + sizeof(std::int32_t)) +
                             nozzle_state_.size() * sizeof(NozzleState);
    if (bytes.size() != need) throw InputError("checkpoint: wrong size (damaged)");
    const std::string hash(bytes.data() + sizeof h, h.scene_hash_length);
    if (hash != scene_.hash) throw InputError("checkpoint: written for another scene (scene hash)");
    const char* p = bytes.data() + sizeof h + h.scene_hash_length;
    // Ids first, checked before anything is changed: each below id_limit and present once.
    const char* ids = p + 9 * count * sizeof(Real);
    std::vector<char> seen(limit, 0);
    for (std::size_t i = 0; i < count; ++i) {
      std::int32_t id;
      std::memcpy(&id, ids + i * sizeof id, sizeof id);
      if (id < 0 || static_cast<std::size_t>(id) >= limit || seen[id])
        throw InputError("checkpoint: particle id out of range or repeated (damaged)");
      seen[id] = 1;
    }
    n_ = count;
    for (Column<Real>* c : {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_}) {
      std::memcpy(c->data(), p, n_ * sizeof(Real));
      p += n_ * sizeof(Real);
    }
    std::memcpy(id_.data(), p, n_ * sizeof(std::int32_t));
    p += n_ * sizeof(std::int32_t);
    if (!nozzle_state_.empty())
      std::memcpy(nozzle_state_.data(), p, nozzle_state_.size() * sizeof(NozzleState));
    id_limit_ = limit;
    time_ = h.time, v2max_ = h.v2max, a2max_ = h.a2max;
    steps_ = h.steps;
    counters_ = h.counters;
    // Densities and pressures of the restored positions, for stats() and fill_frame(): the
    // arrays were sorted when the checkpoint was taken, so a fresh grid over the same order
    // gives the same sums as the run that wrote it; the accelerations stay as restored.
    refresh_densities();
  }

private:
  // Recomputes rho, the pressure term and 1/rho for the current (already cell-sorted) arrays
  // without reordering them and without touching the accelerations or counters.
  void refresh_densities() {
    const WorkCounters saved = counters_;
    std::vector<std::uint32_t> keys(n_), order(n_);
    for (std::size_t i = 0; i < n_; ++i)
      keys[i] = grid_.key_of(x_[i], y_[i], z_[i]);
    grid_.sort(keys.data(), n_, order.data());
    for (std::size_t i = 0; i < n_; ++i)
      if (order[i] != i) throw InputError("checkpoint: particles not in cell order (damaged)");
    grid_.attach(x_.data(), y_.data(), z_.data(), Real(H_));
    if (scene_.solver.kernel == KernelFamily::muller) {
      if (pair_mask_ & kWallsBit)
        density_pass<MullerSet<Real>, true>(muller_);
      else
        density_pass<MullerSet<Real>, false>(muller_);
    } else {
      if (pair_mask_ & kWallsBit)
        density_pass<CubicSplineSet<Real>, true>(cubic_);
      else
        density_pass<CubicSplineSet<Real>, false>(cubic_);
    }
    counters_ = saved;
  }

  // ---------------------------------------------------------------------------------------
  // Setup
  double density_kernel_value(double r2) const {
    return scene_.solver.kernel == KernelFamily::muller
               ? double(muller_.density(Real(r2), std::sqrt(Real(r2))))
               : double(cubic_.density(Real(r2), std::sqrt(Real(r2))));
  }

  std::array<Real, 3> grid_lower() const { return {Real(-2 * H_), Real(-2 * H_), Real(-2 * H_)}; }
  std::array<Real, 3> grid_upper() const {
    return {Real(extent_[0] + 2 * H_), Real(extent_[1] + 2 * H_), Real(extent_[2] + 2 * H_)};
  }

  void setup_boundary(const std::vector<Vec3>& boundary) {
    nb_ = boundary.size();
    bx_.allocate(nb_, 20);
    by_.allocate(nb_, 21);
    bz_.allocate(nb_, 22);
    bpsi_.allocate(nb_, 23);
    bgrid_ = NeighbourGrid<Real>(grid_lower(), grid_upper(), Real(H_),
                                 std::max(kMinCells, kCellsPerParticle * nb_));
    std::vector<std::uint32_t> keys(nb_), order(nb_);
    for (std::size_t b = 0; b < nb_; ++b)
      keys[b] = bgrid_.key_of(Real(boundary[b][0]), Real(boundary[b][1]), Real(boundary[b][2]));
    bgrid_.sort(keys.data(), nb_, order.data());
    for (std::size_t b = 0; b < nb_; ++b) {
      bx_[b] = Real(boundary[order[b]][0]);
      by_[b] = Real(boundary[order[b]][1]);
      bz_[b] = Real(boundary[order[b]][2]);
    }
    bgrid_.attach(bx_.data(), by_.data(), bz_.data(), Real(H_));
    // Akinci et al. 2012, eq. 4 and 5: V_b = 1 / sum_k W_bk over boundary neighbours,
    // psi_b = rho0 V_b (the boundary particle's contribution to a fluid density).
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nb_, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t b = r.begin(); b != r.end(); ++b) {
                          double sum = 0;
                          bgrid_.for_each_neighbour(b, [&](std::size_t, Real r2) {
                            sum += density_kernel_value(double(r2));
                          });
                          bpsi_[b] = Real(rho0_ / sum);
                        }
                      });
  }

  void load_fluid(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities) {
    n_ = positions.size();
    // Room for every particle the emitters may add (their caps), allocated once up front.
    std::size_t capacity = n_;
    for (const Emitter& e : scene_.emitters)
      capacity += e.max_particles;
    unsigned stagger = 0;
    for (Column<Real>* c :
         {&x_, &y_, &z_, &vx_, &vy_, &vz_, &ax_, &ay_, &az_, &rho_, &pterm_, &inv_rho_, &scratch_})
      c->allocate(capacity, stagger++);
    id_.allocate(capacity, stagger++);
    iscratch_.allocate(capacity, stagger++);
    keys_.allocate(capacity, stagger++);
    order_.allocate(capacity, stagger++);
    // The Akinci surface tension reads normals in its pair term.
    if ((pair_mask_ & kSurfaceBit) && akinci_)
      for (Column<Real>* c : {&nx_, &ny_, &nz_})
        c->allocate(capacity, stagger++);
    setup_emitters();
    for (std::size_t i = 0; i < n_; ++i) {
      x_[i] = Real(positions[i][0]);
      y_[i] = Real(positions[i][1]);
      z_[i] = Real(positions[i][2]);
      const Vec3 v = i < velocities.size() ? velocities[i] : Vec3{0, 0, 0};
      vx_[i] = Real(v[0]);
      vy_[i] = Real(v[1]);
      vz_[i] = Real(v[2]);
      id_[i] = static_cast<std::int32_t>(i);
    }
    id_limit_ = n_;
    sampled_ = n_;
    grid_ = NeighbourGrid<Real>(grid_lower(), grid_upper(), Real(H_),
                                std::max(kMinCells, kCellsPerParticle * capacity));
    sort_particles();
    if (separate_coincident()) sort_particles();
    evaluate_forces();
    const Extremes e = reduce_extremes();
    v2max_ = e.v2max;
    a2max_ = e.a2max;
    relax_overlaps();
  }

  double largest_density_ratio() const {
    return tbb::parallel_deterministic_reduce(
               tbb::blocked_range<std::size_t>(0, n_, kReduceGrain), 0.0,
               [&](const tbb::blocked_range<std::size_t>& r, double m) {
                 for (std::size_t i = r.begin(); i != r.end(); ++i)
                   m = std::max(m, double(rho_[i]));
                 return m;
               },
               [](double a, double b) { return std::max(a, b); }) /
           rho0_;
  }

  // Start-up relaxation of overlapping particles. Fluid handed to the solver overlapping
  // (particles placed on a wall's boundary layer, piles spread by separate_coincident, user
  // point sets) starts at up to several times rest density; the Tait pressure k((rho/rho0)^7-1)
  // there is hundreds of times the stiffness and the blast throws the fluid about at many times
  // the speed the stiffness was chosen for (measured: 24 m/s and 36% compression for a scene
  // designed for 2.8 m/s). When any particle starts above kRelaxTrigger rho0, the solver first
  // takes pseudo-steps with pressure and walls only and the velocities zeroed after each (a
  // gradient descent on the pressure energy: each moves a particle by a dt^2 / 2), until every
  // particle is within kRelaxTarget rho0 or kMaxRelaxSteps were taken. Then time, step count
  // and velocities are as handed over, gravity is back, and counters().relaxation_steps tells
  // what was done. Sampled scenes start within 0.5% of rest density and never trigger it.
  void relax_overlaps() {
    if (!(pair_mask_ & kPressureBit) || n_ == 0) return;
    if (!(largest_density_ratio() > kRelaxTrigger)) return; // NaN: left to the first step
    std::vector<Real> v0(3 * id_limit_, Real(0));
    for (std::size_t i = 0; i < n_; ++i)
      for (int a = 0; a < 3; ++a)
        v0[3 * id_[i] + a] = (a == 0 ? vx_ : a == 1 ? vy_ : vz_)[i];
    const Real g[3] = {g_[0], g_[1], g_[2]};
    g_[0] = g_[1] = g_[2] = Real(0);
    const WorkCounters saved = counters_;
    const double time = time_;
    const std::uint64_t steps = steps_;
    auto zero_velocities = [&] {
      std::fill(vx_.data(), vx_.data() + n_, Real(0));
      std::fill(vy_.data(), vy_.data() + n_, Real(0));
      std::fill(vz_.data(), vz_.data() + n_, Real(0));
      v2max_ = 0;
    };
    std::uint64_t taken = 0;
    relaxing_ = true; // no emission in pseudo-steps
    // Nor surface tension: its cohesion depends on positions only and compresses the fluid by
    // a few percent, so the pseudo-steps might never reach kRelaxTarget with it.
    const unsigned mask = pair_mask_;
    pair_mask_ &= ~kSurfaceBit;
    for (; taken < kMaxRelaxSteps && largest_density_ratio() > kRelaxTarget; ++taken) {
      zero_velocities();
      StepLimit limit;
      do_step(choose_dt(limit));
    }
    relaxing_ = false;
    pair_mask_ = mask;
    // A particle the pseudo-steps pushed out through an open face stays removed and counted.
    const std::uint64_t removed = counters_.removed;
    steps_ = steps;
    time_ = time;
    for (std::size_t i = 0; i < n_; ++i) {
      vx_[i] = v0[3 * id_[i]];
      vy_[i] = v0[3 * id_[i] + 1];
      vz_[i] = v0[3 * id_[i] + 2];
    }
    g_[0] = g[0], g_[1] = g[1], g_[2] = g[2];
    evaluate_forces();
    counters_ = saved;
    counters_.relaxation_steps = taken;
    counters_.removed = removed;
    const Extremes e = reduce_extremes();
    v2max_ = e.v2max;
    a2max_ = e.a2max;
  }

  // Particles handed over at exactly the same position would never separate: every pair term
  // is along x_i - x_j = 0, and identical particles feel identical forces from the rest. The
  // k-th duplicate of a position (k >= 1, in sorted order) is moved to a point of a Fibonacci
  // spiral at radius s (3k / 4 pi)^(1/3), the radius of k particles' rest volume, so a pile of
  // duplicates starts spread over about the volume it would fill. Returns whether any moved.
  bool separate_coincident() {
    std::vector<std::uint32_t> rank(n_, 0);
    bool any = false;
    for (std::size_t i = 0; i < n_; ++i)
      grid_.for_each_neighbour(i, [&](std::size_t j, Real r2) {
        if (j < i && r2 == Real(0)) ++rank[i], any = true;
      });
    if (!any) return false;
    const double s = scene_.particle_spacing;
    const double golden = kPi<double> * (3.0 - std::sqrt(5.0));
    for (std::size_t i = 0; i < n_; ++i) {
      if (rank[i] == 0) continue;
      const double k = rank[i];
      const double radius = s * std::cbrt(3.0 * k / (4.0 * kPi<double>));
      const double cz = 1.0 - 2.0 * std::fmod(k * 0.6180339887498949, 1.0);
      const double sz = std::sqrt(std::max(0.0, 1.0 - cz * cz)), phi = golden * k;
      x_[i] = Real(double(x_[i]) + radius * sz * std::cos(phi));
      y_[i] = Real(double(y_[i]) + radius * sz * std::sin(phi));
      z_[i] = Real(double(z_[i]) + radius * cz);
    }
    return true;
  }

  // ---------------------------------------------------------------------------------------
  // Step
  double choose_dt(StepLimit& limit) const {
    const TimeSettings& t = scene_.time;
    double dt = t.dt_max;
    limit = StepLimit::dt_max;
    auto consider = [&](double candidate, StepLimit why) {
      if (candidate < dt) dt = candidate, limit = why;
    };
    // Emitters count with their speed from the start: the particles a step emits are not in
    // v2max_ yet when the step is chosen.
    const double vmax = std::max(std::sqrt(v2max_), emitter_speed_), amax = std::sqrt(a2max_);
    // CFL condition (Monaghan 1992 eq. 4.12 / Becker & Teschner 2007 eq. 8):
    // dt <= lambda h / (c_s + v_max); with artificial viscosity, Monaghan 1992's
    // dt <= lambda h / (c_s (1 + 0.6 alpha)) (beta = 0).
    const double c = c_ * (1.0 + ((pair_mask_ & kArtificialBit) ? 0.6 * alpha_ : 0.0));
    if (c + vmax > 0) consider(t.cfl * h_ / (c + vmax), StepLimit::cfl);
    // Force criterion (Monaghan 1992 eq. 4.11): dt <= 0.25 sqrt(h / a_max).
    if (amax > 0) consider(t.force_factor * std::sqrt(h_ / amax), StepLimit::force);
    // Viscous limit (Monaghan 1992, Morris et al. 1997 eq. 23): dt <= 0.125 h^2 / nu.
    if (pair_mask_ & kViscosityBit)
      consider(t.viscous_factor * h_ * h_ * rho0_ / mu_, StepLimit::viscous);
    // The wall coupling is the same diffusion with mu_wall: the same limit applies to it.
    if (pair_mask_ & kFrictionBit)
      consider(t.viscous_factor * h_ * h_ * rho0_ / mu_wall_, StepLimit::viscous);
    // Capillary waves (Brackbill, Kothe & Zemach 1992; Morris 2000):
    // dt <= 0.25 sqrt(rho0 h^3 / (2 pi sigma)), only with surface tension on.
    if (sigma_ > 0)
      consider(t.capillary_factor * std::sqrt(rho0_ * h_ * h_ * h_ / (2.0 * kPi<double> * sigma_)),
               StepLimit::capillary);
    if (dt < t.dt_min) dt = t.dt_min, limit = StepLimit::floor;
    return dt;
  }

  void do_step(double dt_double) {
    const Real dt = Real(dt_double), half = Real(0.5) * dt;
    const bool walls = (pair_mask_ & kWallsBit) != 0;
    const Real ex = Real(extent_[0]), ey = Real(extent_[1]), ez = Real(extent_[2]);
    const Real inset = Real(kClampInset * scene_.particle_spacing);
    const bool open = any_open_;
    std::atomic<std::uint64_t> clamps{0};
    // Kick and drift.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        std::uint64_t local = 0;
                        Real* __restrict X = x_.data();
                        Real* __restrict Y = y_.data();
                        Real* __restrict Z = z_.data();
                        Real* __restrict VX = vx_.data();
                        Real* __restrict VY = vy_.data();
                        Real* __restrict VZ = vz_.data();
                        const Real* __restrict AX = ax_.data();
                        const Real* __restrict AY = ay_.data();
                        const Real* __restrict AZ = az_.data();
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          VX[i] += half * AX[i];
                          VY[i] += half * AY[i];
                          VZ[i] += half * AZ[i];
                          X[i] += dt * VX[i];
                          Y[i] += dt * VY[i];
                          Z[i] += dt * VZ[i];
                        }
                        if (open) {
                          local += walls_and_openings(r.begin(), r.end(), walls, inset);
                        } else if (walls) {
                          for (std::size_t i = r.begin(); i != r.end(); ++i)
                            local += clamp_axis(X[i], VX[i], ex, inset) +
                                     clamp_axis(Y[i], VY[i], ey, inset) +
                                     clamp_axis(Z[i], VZ[i], ez, inset);
                        }
                        if (local) clamps += local;
                      });
    counters_.wall_clamps += clamps.load();
    if (!solids_.empty()) counters_.wall_clamps += guard_solids();
    if (!nozzles_.empty() && !relaxing_) emit(dt_double);
    if (open) remove_departed();
    sort_particles();
    evaluate_forces();
    // Final kick.
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          vx_[i] += half * ax_[i];
                          vy_[i] += half * ay_[i];
                          vz_[i] += half * az_[i];
                        }
                      });
    ++steps_;
    ++counters_.steps;
    const Extremes e = reduce_extremes();
    if (e.bad) report_non_finite();
    v2max_ = e.v2max;
    a2max_ = e.a2max;
  }

  // Last line of defence for "no particle passes a wall": a particle the boundary forces did
  // not stop is put back kClampInset spacings inside the wall plane with its outward velocity
  // removed, and counted (run.json wall_clamps). Akinci boundaries make this rare; it is never
  // silent. Not onto the plane itself: there every boundary neighbour lies in the particle's
  // own plane, so the boundary force has no component back into the fluid and the particle
  // stays stuck on the wall (measured: 20 particles placed on a wall were clamped 1.26 million
  // times in 0.2 s).
  static unsigned clamp_axis(Real& x, Real& v, Real extent, Real inset) {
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

  // Bit 2 axis + side set for every container face whose plane the particle is beyond.
  unsigned faces_beyond(std::size_t i) const {
    const Real p[3] = {x_[i], y_[i], z_[i]};
    unsigned bits = 0;
    for (int a = 0; a < 3; ++a) {
      if (p[a] < Real(0)) bits |= 1u << (2 * a);
      if (p[a] > Real(extent_[a])) bits |= 1u << (2 * a + 1);
    }
    return bits;
  }

  // Escaped: outside the container box, and not on its way out through an open face.
  bool outside(std::size_t i) const {
    const unsigned beyond = faces_beyond(i);
    return beyond != 0 && (beyond & open_mask_) == 0;
  }

  // The drift's wall handling when some faces are open (container.open). A particle beyond the
  // plane of an open face is leaving: no wall clamps it (the walls end at the opening), and
  // once it is more than a support radius outside the box on any axis, it no longer touches
  // any particle inside and is marked for removal (iscratch_ = 1; remove_departed() drops it
  // after the drift). Otherwise the closed faces clamp as clamp_axis does. Returns the clamps.
  std::uint64_t walls_and_openings(std::size_t begin, std::size_t end, bool walls, Real inset) {
    const unsigned open = open_mask_;
    const Real H = Real(H_);
    Real* P[3] = {x_.data(), y_.data(), z_.data()};
    Real* V[3] = {vx_.data(), vy_.data(), vz_.data()};
    std::uint64_t clamps = 0;
    for (std::size_t i = begin; i != end; ++i) {
      iscratch_[i] = 0;
      const unsigned beyond = faces_beyond(i);
      if (beyond & open) {
        for (int a = 0; a < 3; ++a)
          if (P[a][i] < -H || P[a][i] > Real(extent_[a]) + H) iscratch_[i] = 1;
        continue;
      }
      if (!walls) continue;
      for (int a = 0; a < 3; ++a) {
        const Real extent = Real(extent_[a]);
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

  // Last line of defence for mesh colliders, as clamp_axis is for the container: a particle the
  // collider's boundary particles did not stop (signed distance < 0) is put back kClampInset
  // spacings outside the surface along the field's normal, with its inward normal velocity
  // removed, and counted as a wall clamp. Only particles inside a collider's bounding box are
  // looked at (one box test per particle and collider otherwise).
  std::uint64_t guard_solids() {
    const double inset = kClampInset * scene_.particle_spacing;
    std::atomic<std::uint64_t> clamps{0};
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n_, kGrain * 4),
        [&](const tbb::blocked_range<std::size_t>& r) {
          std::uint64_t local = 0;
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const double lx = x_[i], ly = y_[i], lz = z_[i];
            for (const SolidGuard& g : solids_) {
              if (lx < g.lower[0] || ly < g.lower[1] || lz < g.lower[2] || lx > g.upper[0] ||
                  ly > g.upper[1] || lz > g.upper[2])
                continue;
              const std::array<double, 3> world{origin_[0] + lx, origin_[1] + ly, origin_[2] + lz};
              const double d = g.field->signed_distance(world);
              if (!(d < 0)) continue;
              const std::array<double, 3> n = g.field->gradient(world);
              if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue; // beyond the band: no normal
              const double push = inset - d;
              x_[i] = Real(lx + push * n[0]);
              y_[i] = Real(ly + push * n[1]);
              z_[i] = Real(lz + push * n[2]);
              const double vn =
                  double(vx_[i]) * n[0] + double(vy_[i]) * n[1] + double(vz_[i]) * n[2];
              if (vn < 0) {
                vx_[i] = Real(double(vx_[i]) - vn * n[0]);
                vy_[i] = Real(double(vy_[i]) - vn * n[1]);
                vz_[i] = Real(double(vz_[i]) - vn * n[2]);
              }
              ++local;
              break;
            }
          }
          if (local) clamps += local;
        });
    return clamps.load();
  }

  // ---------------------------------------------------------------------------------------
  // Emitters: each nozzle's opening holds a lattice of points at the particle spacing in its
  // plane (circle: the points within the radius; rectangle: width x height, centred). A layer
  // is emitted at the nozzle each time the fluid leaving it has travelled one spacing
  // (speed x emitting time), so the jet is a lattice at the spacing too; a layer is placed
  // ahead of the opening by the part of a spacing it has already travelled. A point is
  // skipped while fluid closer than kEmitClearance spacings blocks it (a nozzle into a full
  // tank adds nothing instead of stacking particles), and nothing is emitted past the cap.
  struct Nozzle {
    std::vector<Vec3> points; // local coordinates of the opening's lattice
    Vec3 normal{};            // unit, along the velocity
    Vec3 velocity{};          // m/s
    double speed = 0, start = 0, end = 0;
    std::size_t cap = 0;
  };
  struct NozzleState {
    std::uint64_t emitted = 0;
    double travelled = 0; // m since the last layer (starts at one spacing: a layer at start)
  };

  void setup_emitters() {
    nozzles_.clear();
    nozzle_state_.clear();
    emitter_speed_ = 0;
    const double s = scene_.particle_spacing;
    for (const Emitter& e : scene_.emitters) {
      Nozzle z;
      z.velocity = e.velocity;
      z.speed = std::sqrt(e.velocity[0] * e.velocity[0] + e.velocity[1] * e.velocity[1] +
                          e.velocity[2] * e.velocity[2]);
      for (int a = 0; a < 3; ++a)
        z.normal[a] = e.velocity[a] / z.speed;
      // In-plane axes: u = normalize(ref x n) with ref = +y unless n is nearly vertical (then
      // +x), v = n x u. Documented in docs/scene-format.md (emitters).
      const Vec3 ref = std::abs(z.normal[1]) < 0.9 ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
      Vec3 u{ref[1] * z.normal[2] - ref[2] * z.normal[1],
             ref[2] * z.normal[0] - ref[0] * z.normal[2],
             ref[0] * z.normal[1] - ref[1] * z.normal[0]};
      const double lu = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
      for (double& c : u)
        c /= lu;
      const Vec3 v{z.normal[1] * u[2] - z.normal[2] * u[1], z.normal[2] * u[0] - z.normal[0] * u[2],
                   z.normal[0] * u[1] - z.normal[1] * u[0]};
      for (const auto& [a, b] : nozzle_lattice(e, s)) {
        Vec3 p;
        for (int c = 0; c < 3; ++c)
          p[c] = e.center[c] - origin_[c] + a * u[c] + b * v[c];
        z.points.push_back(p);
      }
      z.start = e.start;
      z.end = e.end;
      z.cap = e.max_particles;
      emitter_speed_ = std::max(emitter_speed_, z.speed);
      nozzles_.push_back(std::move(z));
      nozzle_state_.push_back({0, s});
    }
  }

  // True when no particle of the last sort lies within kEmitClearance spacings of p (the grid
  // is the one of the step's start; positions moved by less than a CFL fraction of h since).
  bool clear_at(const Vec3& p, std::size_t sorted) const {
    const Real radius = Real(H_);
    const double limit = kEmitClearance * scene_.particle_spacing;
    typename NeighbourGrid<Real>::CandidateRows rows;
    grid_.candidate_rows(Real(p[0]), Real(p[1]), Real(p[2]), radius, rows);
    for (int k = 0; k < rows.count; ++k)
      for (std::uint32_t j = rows.begin[k]; j < rows.end[k] && j < sorted; ++j) {
        const double dx = double(x_[j]) - p[0], dy = double(y_[j]) - p[1],
                     dz = double(z_[j]) - p[2];
        if (dx * dx + dy * dy + dz * dz < limit * limit) return false;
      }
    return true;
  }

  // Appends the particles the nozzles emit during the step [time_, time_ + dt] (serial and in a
  // fixed order: nozzle, layer, point; ids continue from id_limit_).
  void emit(double dt) {
    const double s = scene_.particle_spacing;
    const std::size_t sorted = n_; // particles the grid indexes
    for (std::size_t k = 0; k < nozzles_.size(); ++k) {
      const Nozzle& z = nozzles_[k];
      NozzleState& st = nozzle_state_[k];
      const double from = std::max(time_, z.start), to = std::min(time_ + dt, z.end);
      if (!(to > from) || st.emitted >= z.cap) continue;
      // A layer is due when a spacing has been travelled; the first at the start time.
      st.travelled += z.speed * (to - from);
      while (st.travelled >= s && st.emitted < z.cap) {
        st.travelled -= s;
        const double ahead = st.travelled; // the layer has moved this far out already
        for (const Vec3& q : z.points) {
          if (st.emitted >= z.cap || n_ >= x_.size()) break;
          const Vec3 p{q[0] + ahead * z.normal[0], q[1] + ahead * z.normal[1],
                       q[2] + ahead * z.normal[2]};
          if (!clear_at(p, sorted)) continue;
          x_[n_] = Real(p[0]), y_[n_] = Real(p[1]), z_[n_] = Real(p[2]);
          vx_[n_] = Real(z.velocity[0]), vy_[n_] = Real(z.velocity[1]),
          vz_[n_] = Real(z.velocity[2]);
          ax_[n_] = ay_[n_] = az_[n_] = Real(0);
          iscratch_[n_] = 0; // not marked for removal
          id_[n_] = static_cast<std::int32_t>(id_limit_++);
          ++n_;
          ++st.emitted;
          ++counters_.emitted;
        }
      }
    }
  }

  // Drops the particles walls_and_openings() marked, keeping the order of the rest (a serial
  // stable compaction: deterministic, and only run on the steps where something left). The
  // accelerations are not kept: the sort and force evaluation that follow recompute them.
  void remove_departed() {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      if (iscratch_[i]) continue;
      if (kept != i) {
        x_[kept] = x_[i], y_[kept] = y_[i], z_[kept] = z_[i];
        vx_[kept] = vx_[i], vy_[kept] = vy_[i], vz_[kept] = vz_[i];
        id_[kept] = id_[i];
      }
      ++kept;
    }
    counters_.removed += n_ - kept;
    n_ = kept;
  }

  // For each stored particle, its index in id order (the cache's order): its id while no
  // particle was removed, else the rank of its id among those present.
  std::vector<std::uint32_t> id_order_slots() const {
    std::vector<std::uint32_t> slot(n_);
    if (n_ == id_limit_) {
      for (std::size_t i = 0; i < n_; ++i)
        slot[i] = static_cast<std::uint32_t>(id_[i]);
      return slot;
    }
    std::vector<std::uint32_t> rank(id_limit_, 0);
    for (std::size_t i = 0; i < n_; ++i)
      rank[id_[i]] = 1;
    std::uint32_t sum = 0;
    for (std::uint32_t& r : rank) {
      const std::uint32_t present = r;
      r = sum;
      sum += present;
    }
    for (std::size_t i = 0; i < n_; ++i)
      slot[i] = rank[id_[i]];
    return slot;
  }

  struct Extremes {
    double v2max = 0, a2max = 0;
    bool bad = false;
  };
  Extremes reduce_extremes() const {
    return tbb::parallel_deterministic_reduce(
        tbb::blocked_range<std::size_t>(0, n_, kReduceGrain), Extremes{},
        [&](const tbb::blocked_range<std::size_t>& r, Extremes e) {
          Real v2 = 0, a2 = 0, sum = 0;
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            v2 = std::max(v2, vx_[i] * vx_[i] + vy_[i] * vy_[i] + vz_[i] * vz_[i]);
            a2 = std::max(a2, ax_[i] * ax_[i] + ay_[i] * ay_[i] + az_[i] * az_[i]);
            // Any NaN or infinity makes the sum non-finite.
            sum += (x_[i] + y_[i] + z_[i]) * Real(0) + rho_[i] * Real(0) + pterm_[i] * Real(0) +
                   (ax_[i] + ay_[i] + az_[i] + vx_[i] + vy_[i] + vz_[i]) * Real(0);
          }
          e.v2max = std::max(e.v2max, double(v2));
          e.a2max = std::max(e.a2max, double(a2));
          e.bad = e.bad || !std::isfinite(sum);
          return e;
        },
        [](Extremes a, const Extremes& b) {
          a.v2max = std::max(a.v2max, b.v2max);
          a.a2max = std::max(a.a2max, b.a2max);
          a.bad = a.bad || b.bad;
          return a;
        });
  }

  [[noreturn]] void report_non_finite() const {
    // The particle with the smallest id and the first quantity at fault.
    std::size_t worst = n_;
    const char* quantity = "";
    auto check = [](Real v) { return !std::isfinite(v); };
    for (std::size_t i = 0; i < n_; ++i) {
      const char* q = nullptr;
      if (check(x_[i]) || check(y_[i]) || check(z_[i]))
        q = "position";
      else if (check(vx_[i]) || check(vy_[i]) || check(vz_[i]))
        q = "velocity";
      else if (check(rho_[i]))
        q = "density";
      else if (check(pterm_[i]))
        q = "pressure";
      else if (check(ax_[i]) || check(ay_[i]) || check(az_[i]))
        q = "acceleration";
      if (q && (worst == n_ || id_[i] < id_[worst])) worst = i, quantity = q;
    }
    std::ostringstream msg;
    msg << "scene " << scene_.name << ": step " << steps_ << " (t = " << time_ << " s): particle "
        << (worst < n_ ? id_[worst] : -1) << ": " << quantity
        << " is not finite (NaN or infinity); the simulation stopped, no frame after the last "
           "good one was written";
    throw RunError(msg.str());
  }

  double pressure_of(std::size_t i) const {
    return scene_.solver.pressure_form == PressureForm::density_weighted
               ? double(pterm_[i]) * double(rho_[i]) * double(rho_[i])
               : double(pterm_[i]);
  }

  template <class F> std::vector<Vec3> by_id3(F&& f) const {
    std::vector<Vec3> out(n_);
    const std::vector<std::uint32_t> slot = id_order_slots();
    for (std::size_t i = 0; i < n_; ++i)
      out[slot[i]] = f(i);
    return out;
  }

  // ---------------------------------------------------------------------------------------
  // Sorting: stable counting sort by cell, then a gather of every particle array.
  void sort_particles() {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          keys_[i] = grid_.key_of(x_[i], y_[i], z_[i]);
                      });
    grid_.sort(keys_.data(), n_, order_.data());
    for (Column<Real>* c : {&x_, &y_, &z_, &vx_, &vy_, &vz_})
      gather(*c, scratch_);
    gather(id_, iscratch_);
    grid_.attach(x_.data(), y_.data(), z_.data(), Real(H_));
  }

  template <typename T> void gather(Column<T>& column, Column<T>& scratch) {
    const std::uint32_t* __restrict order = order_.data();
    const T* __restrict src = column.data();
    T* __restrict dst = scratch.data();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain * 8),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i)
                          dst[i] = src[order[i]];
                      });
    // The scratch becomes the column; the old column is the next scratch (same stagger kept
    // per role is not needed: both were allocated with distinct page offsets).
    column.swap(scratch);
  }

  // ---------------------------------------------------------------------------------------
  // Passes
  void evaluate_forces() {
    if (scene_.solver.kernel == KernelFamily::muller)
      evaluate(muller_);
    else
      evaluate(cubic_);
  }

  template <class K> void evaluate(const K& kernels) {
    if (pair_mask_ & kWallsBit)
      density_pass<K, true>(kernels);
    else
      density_pass<K, false>(kernels);
    if ((pair_mask_ & kSurfaceBit) && akinci_) normal_pass(kernels);
    // One dispatch per step to the pair loop compiled for exactly this effect set.
    if (scene_.solver.pressure_form == PressureForm::average)
      (this->*force_table<K, PressureForm::average>()[pair_mask_])(kernels);
    else
      (this->*force_table<K, PressureForm::density_weighted>()[pair_mask_])(kernels);
  }

  template <class K> using ForcePass = void (SolverCore::*)(const K&);

  template <class K, PressureForm F, std::size_t... M>
  static std::array<ForcePass<K>, kPairMasks> make_force_table(std::index_sequence<M...>) {
    // Friction without walls and surface tension without pressure are refused by the scene
    // parser; those entries reuse the passes without them (see effective_mask).
    return {{&SolverCore::template force_pass<K, effective_mask(static_cast<unsigned>(M)), F>...}};
  }
  static constexpr unsigned effective_mask(unsigned m) {
    // Friction needs walls and surface tension needs pressure (the scene parser refuses the
    // rest), so only the meaningful sets are compiled.
    if ((m & kFrictionBit) && !(m & kWallsBit)) m &= ~kFrictionBit;
    if ((m & kSurfaceBit) && !(m & kPressureBit)) m &= ~kSurfaceBit;
    return m;
  }
  template <class K, PressureForm F>
  static const std::array<ForcePass<K>, kPairMasks>& force_table() {
    static const std::array<ForcePass<K>, kPairMasks> table =
        make_force_table<K, F>(std::make_index_sequence<kPairMasks>{});
    return table;
  }

  // Tait equation (Becker & Teschner 2007, eq. 7): p = k ((rho/rho0)^gamma - 1).
  Real tait_pressure(Real rho) const {
    const double ratio = double(rho) / rho0_;
    double power;
    if (gamma_int_) {
      // Integer gamma (7 by default): exponentiation by squaring, exact and ~10x cheaper
      // than std::pow.
      int e = static_cast<int>(std::lround(gamma_));
      double base = ratio;
      power = 1.0;
      while (e > 0) {
        if (e & 1) power *= base;
        base *= base;
        e >>= 1;
      }
    } else {
      power = std::pow(ratio, gamma_);
    }
    double p = k_ * (power - 1.0);
    if (scene_.material.clamp_negative_pressure && p < 0) p = 0;
    return Real(p);
  }

  // Lane-blocked pair loops. Each candidate row (a contiguous range of sorted indices, see
  // NeighbourGrid) is walked in blocks of kL candidates; lane l of every block adds into its
  // own partial sum acc[l], which lives across all rows of the particle, and the kL partial
  // sums are added once per particle in a fixed order (lane_sum). The last block of a row
  // reads up to kL - 1 entries past the row (the columns carry zeroed padding) and masks
  // them with a select, so there is no scalar remainder loop and no horizontal reduction per
  // row: rows hold only ~20 candidates, and per-row `omp simd reduction` epilogues cost about
  // as much as the pair terms. The summation order depends only on the particle's candidate
  // rows, never on the thread, so results are bit-identical for any number of threads (they
  // may differ in the last bits between builds for different instruction sets). Only
  // -fopenmp-simd is used: no OpenMP runtime, no threads other than TBB's.
  static constexpr int kL = kPairLanes<Real>;
  static Real lane_sum(const Real (&acc)[kL]) {
    Real s = 0;
    for (int l = 0; l < kL; ++l)
      s += acc[l];
    return s;
  }

  // Akinci et al. 2013 eq. 3: the scaled colour-field normal n_i = H sum_j m_j/rho_j grad W_ij
  // (nonzero only near the surface), for the curvature term of the surface tension. Lane-blocked
  // over the candidate rows like the density pass, so it vectorises.
  template <class K> void normal_pass(const K& kernels) {
    const Real scale = Real(H_ * mass_), radius = Real(H_);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        const Real* __restrict X = x_.data();
                        const Real* __restrict Y = y_.data();
                        const Real* __restrict Z = z_.data();
                        const Real* __restrict IR = inv_rho_.data();
                        const K kern = kernels;
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const Real xi = X[i], yi = Y[i], zi = Z[i];
                          alignas(64) Real sx[kL] = {}, sy[kL] = {}, sz[kL] = {};
                          typename NeighbourGrid<Real>::CandidateRows rows;
                          grid_.candidate_rows(xi, yi, zi, radius, rows);
                          for (int k = 0; k < rows.count; ++k) {
                            const std::uint32_t b = rows.begin[k], e = rows.end[k];
                            for (std::uint32_t j0 = b; j0 < e; j0 += kL) {
                              const int live = static_cast<int>(e - j0);
#pragma omp simd
                              for (int l = 0; l < kL; ++l) {
                                const std::size_t j = std::size_t(j0) + std::size_t(l);
                                const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
                                const Real r2 = dx * dx + dy * dy + dz * dz;
                                const Real g = kern.gradient_factor(r2, std::sqrt(r2)) * IR[j];
                                const Real t = l < live ? g : Real(0);
                                sx[l] += t * dx, sy[l] += t * dy, sz[l] += t * dz;
                              }
                            }
                          }
                          nx_[i] = scale * lane_sum(sx), ny_[i] = scale * lane_sum(sy),
                          nz_[i] = scale * lane_sum(sz);
                        }
                      });
  }

  template <class K, bool kWalls> void density_pass(const K& kernels) {
    const Real m = Real(mass_);
    const bool weighted = scene_.solver.pressure_form == PressureForm::density_weighted;
    const Real radius = Real(H_);
    std::atomic<std::uint64_t> pairs{0};
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_, kGrain),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        const Real* __restrict X = x_.data();
                        const Real* __restrict Y = y_.data();
                        const Real* __restrict Z = z_.data();
                        const Real* __restrict BX = bx_.data();
                        const Real* __restrict BY = by_.data();
                        const Real* __restrict BZ = bz_.data();
                        const Real* __restrict BPSI = bpsi_.data();
                        std::uint64_t local_pairs = 0;
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const Real xi = X[i], yi = Y[i], zi = Z[i];
                          // Density by summation, self term included (Mueller et al. 2003 eq. 3).
                          alignas(64) Real fluid[kL] = {};
                          {
                            typename NeighbourGrid<Real>::CandidateRows rows;
                            grid_.candidate_rows(xi, yi, zi, radius, rows);
                            for (int k = 0; k < rows.count; ++k) {
                              const std::uint32_t b = rows.begin[k], e = rows.end[k];
                              local_pairs += e - b;
                              for (std::uint32_t j0 = b; j0 < e; j0 += kL) {
                                const int live = static_cast<int>(e - j0);
#pragma omp simd
                                for (int l = 0; l < kL; ++l) {
                                  const std::size_t j = std::size_t(j0) + std::size_t(l);
                                  const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
                                  const Real r2 = dx * dx + dy * dy + dz * dz;
                                  const Real w = kernels.density(r2, std::sqrt(r2));
                                  fluid[l] += l < live ? w : Real(0);
                                }
                              }
                            }
                          }
                          Real rho = m * lane_sum(fluid);
                          if constexpr (kWalls) {
                            // Boundary contribution, Akinci et al. 2012 eq. 6: sum_b psi_b W_ib.
                            alignas(64) Real boundary[kL] = {};
                            {
                              typename NeighbourGrid<Real>::CandidateRows rows;
                              bgrid_.candidate_rows(xi, yi, zi, radius, rows);
                              for (int k = 0; k < rows.count; ++k) {
                                const std::uint32_t b = rows.begin[k], e = rows.end[k];
                                local_pairs += e - b;
                                for (std::uint32_t j0 = b; j0 < e; j0 += kL) {
                                  const int live = static_cast<int>(e - j0);
#pragma omp simd
                                  for (int l = 0; l < kL; ++l) {
                                    const std::size_t j = std::size_t(j0) + std::size_t(l);
                                    const Real dx = xi - BX[j], dy = yi - BY[j], dz = zi - BZ[j];
                                    const Real r2 = dx * dx + dy * dy + dz * dz;
                                    const Real w = BPSI[j] * kernels.density(r2, std::sqrt(r2));
                                    boundary[l] += l < live ? w : Real(0);
                                  }
                                }
                              }
                            }
                            rho += lane_sum(boundary);
                          }
                          rho_[i] = rho;
                          inv_rho_[i] = Real(1) / rho;
                          const Real p = tait_pressure(rho);
                          pterm_[i] = weighted ? p / (rho * rho) : p;
                        }
                        pairs += local_pairs;
                      });
    counters_.density_pairs += pairs.load();
  }

  // The fused pair loop for the pairwise effect set M (kPressureBit | kViscosityBit |
  // kArtificialBit | kWallsBit): every term of an absent effect is compiled out.
  template <class K, unsigned M, PressureForm F> void force_pass(const K& kernels) {
    constexpr bool kPressure = (M & kPressureBit) != 0;
    constexpr bool kViscosity = (M & kViscosityBit) != 0;
    constexpr bool kArtificial = (M & kArtificialBit) != 0;
    constexpr bool kWalls = (M & kWallsBit) != 0;
    constexpr bool kFriction = kWalls && (M & kFrictionBit) != 0;
    constexpr bool kSurface = kPressure && (M & kSurfaceBit) != 0;
    const Real st_coef = Real(surface_tension_); // the surface tension model's coefficient
    (void)st_coef;
    constexpr bool kGradient = kPressure || kArtificial;
    const Real m = Real(mass_), mu = Real(mu_);
    const Real mu_wall = Real(mu_wall_), inv_rho0 = Real(1.0 / rho0_);
    (void)mu_wall, (void)inv_rho0;
    // Monaghan 1992's regulariser 0.01 h^2 keeps Pi_ij finite for close pairs.
    const Real eps2 = Real(0.01 * h_ * h_);
    const Real alpha_c_h = Real(alpha_ * c_ * h_);
    const Real gx = g_[0], gy = g_[1], gz = g_[2];
    const bool gravity = gravity_on_;
    const Real radius = Real(H_);
    std::atomic<std::uint64_t> pairs_fluid{0}, pairs_boundary{0};
    tbb::parallel_for(
        tbb::blocked_range<std::size_t>(0, n_, kGrain),
        [&](const tbb::blocked_range<std::size_t>& r) {
          const Real* __restrict X = x_.data();
          const Real* __restrict Y = y_.data();
          const Real* __restrict Z = z_.data();
          const Real* __restrict VX = vx_.data();
          const Real* __restrict VY = vy_.data();
          const Real* __restrict VZ = vz_.data();
          const Real* __restrict P = pterm_.data();
          const Real* __restrict IR = inv_rho_.data();
          const Real* __restrict RHO = rho_.data();
          const Real* __restrict BX = bx_.data();
          const Real* __restrict BY = by_.data();
          const Real* __restrict BZ = bz_.data();
          const Real* __restrict BPSI = bpsi_.data();
          const Real* __restrict NX = nx_.data();
          const Real* __restrict NY = ny_.data();
          const Real* __restrict NZ = nz_.data();
          // Surface tension constants, local to the lambda: read through the closure, the
          // compiler must reload them after every store and those loops stay scalar.
          // C(r) = 32/(pi H^3) c(u), u = r/H (Akinci et al. 2013 eq. 2 in units of H, so that
          // no power of H beyond the third meets float range: 1/H^9 overflows below H ~ 70 um).
          const K kern = kernels;
          const Real s_cH = Real(H_), s_inv_cH = Real(1.0 / H_), s_cH6_64 = Real(1.0 / 64.0);
          const Real s_c_norm = Real(32.0 / (kPi<double> * H_ * H_ * H_));
          const Real s_two_rho0 = Real(2 * rho0_);
          const Real s_spacing = Real(scene_.particle_spacing);
          const Real s_r_floor = Real(1e-6 * H_); // the smallest r the Akinci term divides by
          (void)NX, (void)NY, (void)NZ, (void)kern, (void)s_cH, (void)s_inv_cH, (void)s_cH6_64,
              (void)s_c_norm, (void)s_two_rho0, (void)s_spacing, (void)s_r_floor;
          std::uint64_t local_fluid = 0, local_boundary = 0;
          for (std::size_t i = r.begin(); i != r.end(); ++i) {
            const Real xi = X[i], yi = Y[i], zi = Z[i];
            const Real vxi = VX[i], vyi = VY[i], vzi = VZ[i];
            const Real pi = P[i], rhoi = RHO[i], inv_rhoi = IR[i];
            // Per-lane partial sums (pressure, viscosity, artificial viscosity, walls).
            alignas(64) Real spx[kL] = {}, spy[kL] = {}, spz[kL] = {};
            alignas(64) Real svx[kL] = {}, svy[kL] = {}, svz[kL] = {};
            alignas(64) Real sax[kL] = {}, say[kL] = {}, saz[kL] = {};
            alignas(64) Real ssx[kL] = {}, ssy[kL] = {}, ssz[kL] = {};
            const Real nxi = kSurface && akinci_ ? NX[i] : Real(0);
            const Real nyi = kSurface && akinci_ ? NY[i] : Real(0);
            const Real nzi = kSurface && akinci_ ? NZ[i] : Real(0);
            (void)nxi, (void)nyi, (void)nzi;
            {
              typename NeighbourGrid<Real>::CandidateRows rows;
              grid_.candidate_rows(xi, yi, zi, radius, rows);
              for (int k = 0; k < rows.count; ++k) {
                const std::uint32_t b = rows.begin[k], e = rows.end[k];
                local_fluid += e - b;
                for (std::uint32_t j0 = b; j0 < e; j0 += kL) {
                  const int live = static_cast<int>(e - j0);
#pragma omp simd
                  for (int l = 0; l < kL; ++l) {
                    const std::size_t j = std::size_t(j0) + std::size_t(l);
                    const bool in = l < live;
                    const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
                    const Real r2 = dx * dx + dy * dy + dz * dz;
                    const Real rr = std::sqrt(r2);
                    (void)in, (void)rr;
                    if constexpr (kGradient) {
                      const Real g = kernels.gradient_factor(r2, rr);
                      if constexpr (kPressure) {
                        // density_weighted: (p_i/rho_i^2 + p_j/rho_j^2) (Monaghan 1992 eq. 3.3);
                        // average: (p_i + p_j)/2 * 1/rho_j (lecture; Mueller et al. 2003 eq. 10).
                        Real t;
                        if constexpr (F == PressureForm::density_weighted)
                          t = (pi + P[j]) * g;
                        else
                          t = (pi + P[j]) * IR[j] * g;
                        t = in ? t : Real(0);
                        spx[l] += t * dx, spy[l] += t * dy, spz[l] += t * dz;
                      }
                      if constexpr (kArtificial) {
                        // Monaghan 1992 eq. 4.1 (beta = 0): Pi_ij = -alpha c h (v_ij.x_ij) /
                        // (rho_ij (r^2 + 0.01 h^2)) for approaching pairs, 0 otherwise.
                        const Real vr =
                            (vxi - VX[j]) * dx + (vyi - VY[j]) * dy + (vzi - VZ[j]) * dz;
                        const Real pij =
                            -alpha_c_h * vr * Real(2) / ((rhoi + RHO[j]) * (r2 + eps2));
                        const Real t = (in && vr < Real(0) ? pij : Real(0)) * g;
                        sax[l] += t * dx, say[l] += t * dy, saz[l] += t * dz;
                      }
                    }
                    if constexpr (kViscosity) {
                      // mu lap(v) in the (v_j - v_i) form (lecture; Mueller et al. 2003 eq. 14).
                      const Real lap = kernels.laplacian(r2, rr) * IR[j];
                      const Real t = in ? lap : Real(0);
                      svx[l] += (VX[j] - vxi) * t, svy[l] += (VY[j] - vyi) * t,
                          svz[l] += (VZ[j] - vzi) * t;
                    }
                  }
                  if constexpr (kSurface) {
                    // Surface tension in lane loops of its own (inside the main one, GCC no
                    // longer if-converts the body and the whole loop runs scalar, 7x slower),
                    // one per model: the branch is taken once per row block.
                    if (akinci_) {
                  // Akinci et al. 2013 eqs. 1, 2, 5, 6: a_i -= gamma sum_j K_ij (m C(r) x_ij/r
                  // + n_i - n_j), K_ij = 2 rho0/(rho_i + rho_j), C(r) = 32/(pi H^9)
                  // {(H-r)^3 r^3 for H/2 < r <= H; 2(H-r)^3 r^3 - H^6/64 for 0 < r <= H/2}.
#pragma omp simd
                      for (int l = 0; l < kL; ++l) {
                        const std::size_t j = std::size_t(j0) + std::size_t(l);
                        const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
                        const Real r2 = dx * dx + dy * dy + dz * dz;
                        const Real rr = std::sqrt(r2);
                        const Real u = rr * s_inv_cH, hu = std::max(Real(1) - u, Real(0));
                        const Real cubes = hu * hu * hu * u * u * u;
                        const Real C =
                            s_c_norm * (Real(2) * rr > s_cH ? cubes : Real(2) * cubes - s_cH6_64);
                        // At r = 0 (the particle itself, or a coincident one) x_ij = 0, and the
                        // floor keeps C/r finite, so the term is exactly 0.
                        const Real inv_r = Real(1) / std::max(rr, s_r_floor);
                        const bool pair = (l < live) & (rr < s_cH);
                        const Real k_raw = s_two_rho0 / (rhoi + RHO[j]);
                        const Real kij = pair ? k_raw : Real(0);
                        const Real t = kij * m * C * inv_r;
                        ssx[l] += t * dx + kij * (nxi - NX[j]);
                        ssy[l] += t * dy + kij * (nyi - NY[j]);
                        ssz[l] += t * dz + kij * (nzi - NZ[j]);
                      }
                    } else {
                  // Becker & Teschner 2007 eq. 13: a_i -= kappa sum_j x_ij W(r), with W taken
                  // at no less than the rest spacing: below it the pull would keep growing
                  // as a pair closes and draw the particles into clusters (measured: nearest
                  // neighbours 0.85 dx -> 0.0 in 0.4 s on a cube) that pressure does not
                  // resist (SPlisHSPlasH guards its Becker 2007 force the same way).
#pragma omp simd
                      for (int l = 0; l < kL; ++l) {
                        const std::size_t j = std::size_t(j0) + std::size_t(l);
                        const Real dx = xi - X[j], dy = yi - Y[j], dz = zi - Z[j];
                        const Real r2 = dx * dx + dy * dy + dz * dz;
                        const Real rw = std::max(std::sqrt(r2), s_spacing);
                        const Real w = kern.density(rw * rw, rw);
                        const Real t = l < live ? w : Real(0);
                        ssx[l] += t * dx, ssy[l] += t * dy, ssz[l] += t * dz;
                      }
                    }
                  }
                }
              }
            }
            const Real pax = lane_sum(spx), pay = lane_sum(spy), paz = lane_sum(spz);
            const Real vax = lane_sum(svx), vay = lane_sum(svy), vaz = lane_sum(svz);
            const Real aax = lane_sum(sax), aay = lane_sum(say), aaz = lane_sum(saz);
            (void)pax, (void)pay, (void)paz, (void)vax, (void)vay, (void)vaz;
            (void)aax, (void)aay, (void)aaz;
            Real bax = 0, bay = 0, baz = 0, blap = 0;
            if constexpr (kWalls && (kPressure || kFriction)) {
              // Akinci et al. 2012 eq. 10: a_i -= sum_b psi_b p_i/rho_i^2 grad W_ib (the fluid
              // particle's own pressure acts on the wall). Full mirroring of the density-
              // weighted pair term (twice this) was measured unstable at rest: the hydrostatic
              // tank test never settles (KE stays at 40% of its peak, densities -10%).
              // Wall friction: the fluid's viscous term against boundary particles at rest,
              // mu_wall / rho_i sum_b V_b (0 - v_i) L_ib with V_b = psi_b / rho0 (Akinci et al.
              // 2012 treat the boundary as fluid of volume V_b; the Laplacian as the fluid's).
              alignas(64) Real sx[kL] = {}, sy[kL] = {}, sz[kL] = {}, sl[kL] = {};
              {
                typename NeighbourGrid<Real>::CandidateRows rows;
                bgrid_.candidate_rows(xi, yi, zi, radius, rows);
                for (int k = 0; k < rows.count; ++k) {
                  const std::uint32_t b = rows.begin[k], e = rows.end[k];
                  local_boundary += e - b;
                  for (std::uint32_t j0 = b; j0 < e; j0 += kL) {
                    const int live = static_cast<int>(e - j0);
#pragma omp simd
                    for (int l = 0; l < kL; ++l) {
                      const std::size_t j = std::size_t(j0) + std::size_t(l);
                      const Real dx = xi - BX[j], dy = yi - BY[j], dz = zi - BZ[j];
                      const Real r2 = dx * dx + dy * dy + dz * dz;
                      const Real rr = std::sqrt(r2);
                      (void)rr;
                      if constexpr (kPressure) {
                        const Real w = BPSI[j] * kernels.gradient_factor(r2, rr);
                        const Real t = l < live ? w : Real(0);
                        sx[l] += t * dx, sy[l] += t * dy, sz[l] += t * dz;
                      }
                      if constexpr (kFriction) {
                        const Real w = BPSI[j] * kernels.laplacian(r2, rr);
                        sl[l] += l < live ? w : Real(0);
                      }
                    }
                  }
                }
              }
              bax = lane_sum(sx), bay = lane_sum(sy), baz = lane_sum(sz);
              blap = lane_sum(sl);
            }
            (void)blap;
            Real axi = 0, ayi = 0, azi = 0;
            if constexpr (kPressure) {
              // The wall term carries the same factor as the fluid pair term of the form. The
              // density-weighted pair term is what the summation density's change implies
              // (p_i/rho_i^2 drho_i/dt summed = the work of the forces), so energy is conserved.
              // The average form's pair term is about half of that (sum_j V_j (p_i + p_j)/2
              // grad W ~ grad p / 2 in the interior): with a full wall term, fluid compressed
              // by fluid and released by a wall gains half the difference each time (measured
              // in the 2-D dam break: kinetic energy above the potential energy released by 8x
              // the initial potential energy within 0.5 s). With the half wall term the energy
              // excess stays below 0.3% (deep slab) and 6% (4-layer slab) of it; tests/sim.
              const Real pb =
                  F == PressureForm::density_weighted ? pi : Real(0.5) * pi * inv_rhoi * inv_rhoi;
              const Real pf = F == PressureForm::density_weighted ? m : Real(0.5) * m * inv_rhoi;
              axi -= pf * pax + pb * bax;
              ayi -= pf * pay + pb * bay;
              azi -= pf * paz + pb * baz;
            }
            if constexpr (kArtificial) {
              axi -= m * aax, ayi -= m * aay, azi -= m * aaz;
            }
            if constexpr (kSurface) {
              axi -= st_coef * lane_sum(ssx), ayi -= st_coef * lane_sum(ssy),
                  azi -= st_coef * lane_sum(ssz);
            }
            if constexpr (kFriction) {
              const Real f = mu_wall * inv_rho0 * inv_rhoi * blap;
              axi -= f * vxi, ayi -= f * vyi, azi -= f * vzi;
            }
            if constexpr (kViscosity) {
              // a = f / rho_i, f = mu sum_j m_j/rho_j (v_j - v_i) L_ij.
              const Real f = mu * m * inv_rhoi;
              axi += f * vax, ayi += f * vay, azi += f * vaz;
            }
            if (gravity) axi += gx, ayi += gy, azi += gz;
            ax_[i] = axi, ay_[i] = ayi, az_[i] = azi;
          }
          pairs_fluid += local_fluid;
          pairs_boundary += local_boundary;
        });
    const std::uint64_t fluid = pairs_fluid.load(), boundary = pairs_boundary.load();
    if (kPressure) counters_.evaluations[effect_index(Effect::pressure)] += fluid;
    if (kViscosity) counters_.evaluations[effect_index(Effect::viscosity)] += fluid;
    if (kArtificial) counters_.evaluations[effect_index(Effect::artificial_viscosity)] += fluid;
    if (kWalls) counters_.evaluations[effect_index(Effect::walls)] += boundary;
    if (kFriction) counters_.evaluations[effect_index(Effect::wall_friction)] += boundary;
    if (kSurface) counters_.evaluations[effect_index(Effect::surface_tension)] += fluid;
    if (gravity_on_) counters_.evaluations[effect_index(Effect::gravity)] += n_;
  }

  // ---------------------------------------------------------------------------------------
  Scene scene_;
  Vec3 origin_;
  double extent_[3] = {0, 0, 0};
  CubicSplineSet<Real> cubic_;
  MullerSet<Real> muller_;
  double H_ = 0, h_ = 0, rho0_ = 0, k_ = 0, gamma_ = 7, mu_ = 0, alpha_ = 0, c_ = 0, mass_ = 0;
  double mu_wall_ = 0;         // wall friction coefficient, Pa s
  double surface_tension_ = 0; // the surface tension model's coefficient
  double sigma_ = 0;           // the surface tension it gives, N/m (surface_tension_sigma)
  bool akinci_ = true;         // model: Akinci 2013 (else Becker & Teschner 2007)
  Column<Real> nx_, ny_, nz_;  // Akinci normals (allocated when that model runs)
  bool gamma_int_ = true, gravity_on_ = false;
  unsigned pair_mask_ = 0;
  Real g_[3] = {0, 0, 0};

  std::size_t n_ = 0, nb_ = 0;
  // Ids run 0..id_limit_-1; after removals (open faces) only n_ of them are present.
  std::size_t id_limit_ = 0;
  std::vector<SolidGuard> solids_;          // mesh colliders' guards
  std::vector<std::string> setup_warnings_; // from sampling the scene
  std::size_t sampled_ = 0;                 // particles the scene sampled (ids below this)
  std::vector<Nozzle> nozzles_;             // emitters
  std::vector<NozzleState> nozzle_state_;   // what each has emitted (checkpointed)
  double emitter_speed_ = 0;                // fastest nozzle, m/s
  bool relaxing_ = false;                   // in relax_overlaps' pseudo-steps
  unsigned open_mask_ = 0;                  // bit 2 axis + side per open face (container.open)
  bool any_open_ = false;
  Column<Real> x_, y_, z_, vx_, vy_, vz_, ax_, ay_, az_, rho_, pterm_, inv_rho_, scratch_;
  Column<std::int32_t> id_, iscratch_;
  Column<std::uint32_t> keys_, order_;
  Column<Real> bx_, by_, bz_, bpsi_;
  NeighbourGrid<Real> grid_, bgrid_;

  double time_ = 0;
  std::uint64_t steps_ = 0;
  double v2max_ = 0, a2max_ = 0;
  WorkCounters counters_;
  std::function<void(const std::string&)> warning_;
};

} // namespace tait::sim
