// The Solver facade's implementation interface, and its implementation for one floating-point
// type (instantiated for float in solver_float.cpp and double in solver_double.cpp): it owns the
// SolverCore and forwards to the stages (step.h and the headers it lists), the setup (setup.h),
// the statistics (stats.h) and the checkpoint (checkpoint.h).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "tait/sim/solver.h"

#include "checkpoint.h"
#include "core.h"
#include "density.h"
#include "setup.h"
#include "stats.h"
#include "step.h"

namespace tait::sim {

/// Fluid lattice (spacing s, first point a wall gap inside the container's min corner) clipped
/// to the fluid blocks, the container walls and colliders sampled evenly (sampling.cpp).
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
  virtual double speed_of_sound() const = 0;
  virtual std::string pressure_solver() const = 0;
  virtual double surface_tension_sigma() const = 0;
  virtual double surface_tension_coefficient() const = 0;
  virtual const Scene& scene() const = 0;
  virtual std::size_t memory_bytes() const = 0;
  virtual void fill_frame(cache::ParticleFrame& frame, int index) const = 0;
  virtual std::vector<Vec3> positions() const = 0;
  virtual std::vector<std::int32_t> ids() const = 0;
  virtual const std::vector<std::string>& setup_warnings() const = 0;
  virtual std::vector<ProbeSample> start_probes() = 0;
  virtual std::vector<double> probe_values() const = 0;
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

/// For each stored particle, its index in id order (the cache's order): its id while no
/// particle was removed, else the rank of its id among those present.
template <typename Real> std::vector<std::uint32_t> id_order_slots(const FluidParticles<Real>& f) {
  std::vector<std::uint32_t> slot(f.n);
  if (f.n == f.id_limit) {
    for (std::size_t i = 0; i < f.n; ++i)
      slot[i] = static_cast<std::uint32_t>(f.id[i]);
    return slot;
  }
  std::vector<std::uint32_t> rank(f.id_limit, 0);
  for (std::size_t i = 0; i < f.n; ++i)
    rank[f.id[i]] = 1;
  std::uint32_t sum = 0;
  for (std::uint32_t& r : rank) {
    const std::uint32_t present = r;
    r = sum;
    sum += present;
  }
  for (std::size_t i = 0; i < f.n; ++i)
    slot[i] = rank[f.id[i]];
  return slot;
}

template <typename Real> class SolverImpl final : public Solver::Impl {
public:
  SolverImpl(const Scene& scene, InitialState state) : core_(scene) {
    setup_core(core_, std::move(state));
  }

  AdvanceReport advance_to(double target) override { return sim::advance_to(core_, target); }
  double step(double max_dt) override { return single_step(core_, max_dt); }
  double time() const override { return core_.time; }
  std::uint64_t steps() const override { return core_.steps; }
  const WorkCounters& counters() const override { return core_.counters; }
  StateStats stats() const override { return state_stats(core_); }
  std::size_t fluid_count() const override { return core_.fluid.n; }
  std::size_t boundary_count() const override { return core_.boundary.n; }
  double particle_mass() const override { return core_.mass; }
  double speed_of_sound() const override { return core_.signal_speed; }
  std::string pressure_solver() const override { return core_.pressure->name(); }
  double surface_tension_sigma() const override { return core_.sigma; }
  double surface_tension_coefficient() const override { return core_.surface_tension; }
  const Scene& scene() const override { return core_.scene; }
  std::size_t memory_bytes() const override {
    return core_.fluid.bytes() + core_.boundary.bytes() + core_.pressure->bytes();
  }
  const std::vector<std::string>& setup_warnings() const override { return core_.setup_warnings; }
  std::vector<ProbeSample> start_probes() override {
    if (core_.scene.probes.empty() || core_.next_probe_sample > 0) return {};
    return {take_probe_sample(core_)};
  }
  std::vector<double> probe_values() const override { return sim::probe_values(core_); }
  void set_warning_handler(std::function<void(const std::string&)> handler) override {
    core_.warning = std::move(handler);
  }

  void fill_frame(cache::ParticleFrame& frame, int index) const override {
    const FluidParticles<Real>& f = core_.fluid;
    frame.resize(f.n);
    const std::vector<std::uint32_t> slot = id_order_slots(f);
    const Vec3 o = core_.origin;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4), [&](const tbb::
                                                                                   blocked_range<
                                                                                       std::size_t>&
                                                                                       r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const std::size_t k = slot[i];
        frame.position[k] = {o[0] + double(f.x[i]), o[1] + double(f.y[i]), o[2] + double(f.z[i])};
        frame.velocity[k] = {float(f.vx[i]), float(f.vy[i]), float(f.vz[i])};
        frame.density[k] = float(f.rho[i]);
        frame.pressure[k] = float(core_.pressure_of(i));
        frame.id[k] = f.id[i];
      }
    });
    cache::FrameMetadata& m = frame.meta;
    m.frame = index;
    m.time = core_.time;
    m.particle_mass = core_.mass;
    m.rest_density = core_.rho0;
    m.particle_spacing = core_.scene.particle_spacing;
    m.support_radius = core_.H;
    m.kernel = core_.scene.solver.kernel == KernelFamily::muller ? "muller" : "cubic_spline";
    m.scene_name = core_.scene.name;
    m.scene_hash = core_.scene.hash;
  }

  std::vector<Vec3> positions() const override {
    const Vec3 o = core_.origin;
    return by_id([&](const FluidParticles<Real>& f, std::size_t i) {
      return Vec3{o[0] + double(f.x[i]), o[1] + double(f.y[i]), o[2] + double(f.z[i])};
    });
  }
  std::vector<Vec3> velocities() const override {
    return by_id([](const FluidParticles<Real>& f, std::size_t i) {
      return Vec3{double(f.vx[i]), double(f.vy[i]), double(f.vz[i])};
    });
  }
  std::vector<Vec3> accelerations() const override {
    return by_id([](const FluidParticles<Real>& f, std::size_t i) {
      return Vec3{double(f.ax[i]), double(f.ay[i]), double(f.az[i])};
    });
  }
  std::vector<std::int32_t> ids() const override {
    return by_id([](const FluidParticles<Real>& f, std::size_t i) { return f.id[i]; });
  }
  std::vector<double> densities() const override {
    return by_id([](const FluidParticles<Real>& f, std::size_t i) { return double(f.rho[i]); });
  }
  std::vector<double> pressures() const override {
    return by_id([&](const FluidParticles<Real>&, std::size_t i) { return core_.pressure_of(i); });
  }
  std::vector<Vec3> boundary_positions() const override {
    const BoundaryParticles<Real>& b = core_.boundary;
    const Vec3 o = core_.origin;
    std::vector<Vec3> out(b.n);
    for (std::size_t k = 0; k < b.n; ++k)
      out[k] = {o[0] + double(b.x[k]), o[1] + double(b.y[k]), o[2] + double(b.z[k])};
    return out;
  }
  std::vector<double> boundary_volumes() const override {
    const BoundaryParticles<Real>& b = core_.boundary;
    std::vector<double> out(b.n);
    for (std::size_t k = 0; k < b.n; ++k)
      out[k] = double(b.psi[k]) / core_.rho0;
    return out;
  }

  void set_particles(const std::vector<Vec3>& positions,
                     const std::vector<Vec3>& velocities) override {
    std::vector<Vec3> local(positions.size());
    for (std::size_t i = 0; i < positions.size(); ++i)
      for (int a = 0; a < 3; ++a)
        local[i][a] = positions[i][a] - core_.origin[a];
    load_fluid(core_, local, velocities);
  }

  std::vector<char> checkpoint() const override { return write_checkpoint(core_); }
  void restore(const std::vector<char>& bytes) override {
    read_checkpoint(core_, bytes);
    // Moving colliders: their pose is a function of the time alone.
    if (!core_.bodies.empty()) move_colliders(core_, core_.time);
    refresh_densities();
  }

private:
  // The value fn(particles, i) of every stored particle, in id order.
  template <class F> auto by_id(F&& fn) const {
    const FluidParticles<Real>& f = core_.fluid;
    std::vector<decltype(fn(f, std::size_t(0)))> out(f.n);
    const std::vector<std::uint32_t> slot = id_order_slots(f);
    for (std::size_t i = 0; i < f.n; ++i)
      out[slot[i]] = fn(f, i);
    return out;
  }

  // Densities and pressures of the restored positions, for stats() and fill_frame(): the
  // arrays were sorted when the checkpoint was taken, so a fresh grid over the same order gives
  // the same sums as the run that wrote it; the accelerations and counters stay as restored.
  void refresh_densities() {
    FluidParticles<Real>& f = core_.fluid;
    const WorkCounters saved = core_.counters;
    std::vector<std::uint32_t> keys(f.n), order(f.n);
    for (std::size_t i = 0; i < f.n; ++i)
      keys[i] = f.grid.key_of(f.x[i], f.y[i], f.z[i]);
    f.grid.sort(keys.data(), f.n, order.data());
    for (std::size_t i = 0; i < f.n; ++i)
      if (order[i] != i) throw InputError("checkpoint: particles not in cell order (damaged)");
    f.grid.attach(f.x.data(), f.y.data(), f.z.data(), Real(core_.H));
    core_.pressure->density(core_);
    core_.pressure->refresh(core_);
    core_.counters = saved;
  }

  SolverCore<Real> core_;
};

} // namespace tait::sim
