// The SPH solver (WCSPH after Becker & Teschner 2007, forces after Mueller, Charypar & Gross 2003,
// walls after Akinci et al. 2012): one object that owns the particles of a scene and advances
// them. The effects of the scene (tait/sim/effects.h) are composed at compile time: each step
// dispatches once to a pair loop instantiated for exactly the active effect set, so an absent
// effect costs nothing. docs/architecture.md describes the step's stages and where each lives.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "tait/cache/frame.h"
#include "tait/sim/probes.h"
#include "tait/sim/scene.h"

namespace tait::sim {

/// Cumulative counts of the work the solver did: the proof of what ran.
struct WorkCounters {
  std::uint64_t steps = 0;
  /// Per effect: candidate pairs whose term of that effect was evaluated in the fused pair loop
  /// (pairwise effects), or particle updates (gravity). Zero for an effect that is not composed.
  std::array<std::uint64_t, kEffectCount> evaluations{};
  /// Pairs of the density pass: the grid's candidates (WCSPH), the listed neighbours (DFSPH).
  std::uint64_t density_pairs = 0;
  std::uint64_t wall_clamps = 0;   ///< particles put back inside the container (last resort)
  std::uint64_t dt_floor_hits = 0; ///< steps whose dt was raised to time.dt_min
  /// Fluid particles removed after leaving through an open container face (container.open).
  std::uint64_t removed = 0;
  /// Pseudo-steps of the start-up relaxation of overlapping particles (0 unless some particle
  /// was handed over above 1.3 rest density; Solver::set_particles, docs/scene-format.md).
  std::uint64_t relaxation_steps = 0;
  /// Fluid particles added by the scene's emitters (their ids follow the sampled ones).
  std::uint64_t emitted = 0;
};

/// Steps taken by advance_to.
struct AdvanceReport {
  std::uint64_t steps = 0;
  double dt_min = 0;                                   ///< smallest step, s
  double dt_max = 0;                                   ///< largest step, s
  std::array<std::uint64_t, kStepLimitCount> limits{}; ///< steps per StepLimit
  std::uint64_t dt_floor_hits = 0;
  /// DFSPH's solves over these steps (0 with WCSPH): velocity corrections summed and the most in
  /// one step, for the constant-density and the divergence-free solve.
  std::uint64_t density_iterations = 0, density_iterations_max = 0;
  std::uint64_t divergence_iterations = 0, divergence_iterations_max = 0;
  /// The largest mean predicted compression a constant-density solve ended with (a fraction).
  double solver_density_error_max = 0;
  std::uint64_t iteration_cap_hits = 0; ///< solves that stopped at their cap above tolerance
  /// The largest speed (m/s) and max(rho/rho0 - 1) of any fluid particle after any of these
  /// steps: an impact's peaks fall between frames.
  double peak_speed = 0, peak_density_error = 0;
  /// The probe samples taken on the way (scene "probes"; empty without probes), in time order.
  std::vector<ProbeSample> probe_samples;
};

/// Diagnostics of the current state (all sums in double).
struct StateStats {
  double time = 0; ///< s
  /// Mean over fluid particles of max(rho/rho0 - 1, 0): the compression a WCSPH solver is
  /// judged by (free-surface particles have a kernel deficit, rho < rho0, that is no error).
  double density_error_mean = 0;
  double density_error_max = 0;     ///< max over fluid of rho/rho0 - 1
  double density_ratio_min = 0;     ///< min over fluid of rho/rho0
  double max_speed = 0;             ///< m/s
  double kinetic_energy = 0;        ///< J
  double potential_energy = 0;      ///< J, -m g.(x - container min)
  std::array<double, 3> momentum{}; ///< kg m/s
  /// Fluid particles outside the container box, not counting those leaving through an open
  /// face (container.open), which are removed a support radius beyond it.
  std::size_t escaped = 0;
  std::size_t particles = 0; ///< fluid particles present
};

/// The surface tension sigma, N/m, that the scene's surface tension model and coefficient give
/// (0 when the effect is off), for the capillary time-step limit and run.json. It is the
/// continuum surface energy of the model's pair cohesion f(r) between particles of number
/// density n = rho0/m, sigma = (pi n^2 / 8) int_0^H f(r) r^4 dr (Kirkwood & Buff 1949 with a
/// uniform pair distribution; the energy to part two half-spaces), times the model's
/// calibration factor measured with an oscillating droplet against Rayleigh's frequency
/// (tests/sim/test_surface_tension.cpp, docs/scene-format.md).
double surface_tension_sigma(const Scene& scene, double particle_mass);

/// Empty when the scene's surface tension (if any) is in the setup its sigma was calibrated in;
/// otherwise a warning naming what differs (the Solver adds it to setup_warnings()).
std::string surface_tension_calibration_warning(const Scene& scene);

/// The model coefficient the solver uses: the scene's, or, when the scene gives a target sigma,
/// the coefficient that surface_tension_sigma() says gives it (sigma is linear in it).
double surface_tension_coefficient(const Scene& scene, double particle_mass);

/// The checkpoint format this build writes and reads: "tait-checkpoint-" and a digest of the
/// checkpoint's layout (every field's name and type, in order), so that any change to what a
/// checkpoint holds changes the format name and an older checkpoint is refused by name.
const std::string& checkpoint_format();

/// The solver. Not copyable; movable.
class Solver {
public:
  /// Samples the scene's fluid blocks and walls, chooses the particle mass so an interior
  /// particle starts exactly at rest density, and evaluates the first forces.
  explicit Solver(const Scene& scene);
  ~Solver();
  Solver(Solver&&) noexcept;
  Solver& operator=(Solver&&) noexcept;

  /// Advances exactly to `time` (s) with adaptive steps; the last step lands on it.
  /// Throws RunError naming the step, the particle id and the quantity if a value turns
  /// NaN or infinite (the state is then not to be written).
  AdvanceReport advance_to(double time);
  /// One adaptive step of at most max_dt (s); returns the step taken.
  double step(double max_dt);

  double time() const;
  std::uint64_t steps() const;
  const WorkCounters& counters() const;
  StateStats stats() const;

  /// Fluid particles present now (fewer than sampled once some left through an open face).
  std::size_t fluid_count() const;
  std::size_t boundary_count() const;
  double particle_mass() const;  ///< kg
  double support_radius() const; ///< m
  double speed_of_sound() const; ///< m/s (0 without pressure, and with DFSPH)
  /// The pressure solver's name ("wcsph", "dfsph").
  std::string pressure_solver() const;
  /// surface_tension_sigma() of this scene, N/m (0 without surface tension).
  double surface_tension_sigma() const;
  /// surface_tension_coefficient() of this scene (0 without surface tension).
  double surface_tension_coefficient() const;
  const Scene& scene() const;
  /// Heap bytes held by particle arrays, grids and scratch.
  std::size_t memory_bytes() const;
  /// "cubic_spline" or "muller" (poly6/spiky/viscosity).
  std::string kernel_name() const;

  /// The probes' first sample (time 0, the initial state) when none was taken yet; empty
  /// otherwise, and without probes. advance_to takes the later ones.
  std::vector<ProbeSample> start_probes();
  /// The probes' values of the current state (scene order) without taking a sample: a pressure
  /// probe's mean over the steps since its last sample.
  std::vector<double> probe_values() const;

  /// Fills a cache frame (ordered by id, world positions) with metadata for frame `index`;
  /// particles removed at an open face are absent, so ids may have gaps.
  void fill_frame(cache::ParticleFrame& frame, int index) const;

  /// State ordered by particle id, world coordinates, in double (for tests and reports). The
  /// ids present are ids(), ascending (0..n-1 until a particle is removed).
  std::vector<Vec3> positions() const;
  std::vector<std::int32_t> ids() const;
  std::vector<Vec3> velocities() const;
  std::vector<Vec3> accelerations() const; ///< of the last force evaluation, m/s^2
  std::vector<double> densities() const;
  std::vector<double> pressures() const;
  /// Boundary particle positions (world) and Akinci volumes V_b = 1/sum W (m^3).
  std::vector<Vec3> boundary_positions() const;
  std::vector<double> boundary_volumes() const;

  /// Replaces the fluid particles (world positions, velocities; ids 0..n-1) and re-evaluates the
  /// forces. For tests and hand-built cases. Particles beyond an open face stay until a step
  /// removes them.
  void set_particles(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities);

  /// The complete dynamic state (time, step count, counters, the particle arrays in their
  /// sorted order and native precision), as bytes written field by field in the layout named by
  /// checkpoint_format(): restore() of these bytes into a solver of the same scene continues
  /// bit-identically to the solver that wrote them.
  std::vector<char> checkpoint() const;
  /// Loads checkpoint() bytes. Throws InputError if they are of another format (naming it), do
  /// not belong to this scene (hash, precision, particle count) or are damaged; the solver is
  /// unchanged then.
  void restore(const std::vector<char>& bytes);

  /// Warnings from sampling the scene (a collider mesh that had to be reoriented, ...).
  const std::vector<std::string>& setup_warnings() const;
  /// Receives warnings (dt floor hits); default prints nothing.
  void set_warning_handler(std::function<void(const std::string&)> handler);

  /// Implementation interface (one per precision, defined in the sources).
  class Impl;

private:
  std::unique_ptr<Impl> impl_;
};

} // namespace tait::sim
