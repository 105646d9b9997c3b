// One time step, made of named stages (docs/architecture.md, "The solver step"):
//   integrate     kick and drift, the container's clamps               (integrate.h, boundaries.h)
//   boundaries    the mesh colliders' guard                            (boundaries.h)
//   sources       emitters add fluid, open faces remove what left      (sources.h)
//   neighbours    stable counting sort by cell                         (neighbours.h)
//   density       rho by summation, walls included                     (density.h)
//   pressure      the pressure solve                                   (pressure_solver.h)
//   forces        every active pair term fused in one pass             (forces.h)
// in the order the pressure solver's method takes them (PressureSolver::advance: wcsph.h,
// dfsph.h); then the extremes for the next dt and the finite check (stats.h). And the loop that
// advances to a time with adaptive steps (time_step.h) landing exactly on it.
#pragma once

#include <algorithm>
#include <limits>
#include <sstream>

#include "boundaries.h"
#include "core.h"
#include "density.h"
#include "forces.h"
#include "integrate.h"
#include "moving_colliders.h"
#include "neighbours.h"
#include "pressure_solver.h"
#include "probe_sampling.h"
#include "sources.h"
#include "stats.h"
#include "time_step.h"

namespace tait::sim {

/// The step the criteria allow now (time_step.h), and what limited it. Emitters and moving
/// colliders count with their speed from the start: the particles a step emits are not in v2max
/// yet when it is chosen, nor is the fluid a solid is about to push.
template <typename Real> double choose_dt(const SolverCore<Real>& core, StepLimit& limit) {
  StepInputs in{core.scene.time, core.scene};
  in.h = core.h;
  in.rho0 = core.rho0;
  in.signal_speed = core.signal_speed;
  in.viscosity_sound_speed = core.viscosity_sound_speed;
  in.max_speed = std::max({std::sqrt(core.v2max), core.emitter_speed, core.collider_speed});
  in.sigma = core.sigma;
  in.wall_shear_scale = core.wall_shear_scale;
  in.solver_limit = core.pressure->step_limit();
  return choose_dt(in, std::sqrt(core.a2max), limit);
}

/// Density, pressure and forces of the current (sorted) state: the accelerations.
template <typename Real> void evaluate_forces(SolverCore<Real>& core) {
  core.pressure->density(core);
  core.pressure->solve(core);
  force_stage(core);
}

/// The stages between the drift and the density pass: the colliders' guard, the emitters and the
/// open faces, and the sort by cell.
template <typename Real> void after_drift(SolverCore<Real>& core, double dt) {
  if (!core.bodies.empty() && !core.relaxing) move_colliders(core, core.time + dt);
  if (!core.solids.empty()) core.counters.wall_clamps += guard_solids(core);
  if (!core.nozzles.empty() && !core.relaxing) emit(core, dt);
  if (core.any_open()) remove_departed(core);
  sort_by_cell(core);
}

/// One step of dt seconds (the time is advanced by the caller).
template <typename Real> void do_step(SolverCore<Real>& core, double dt) {
  core.pressure->advance(core, dt);
  ++core.steps;
  ++core.counters.steps;
  const Extremes e = reduce_extremes(core);
  if (e.bad) report_non_finite(core);
  take_extremes(core, e);
}

/// Adds the last step's solves to the report, and warns (once per report) when one stopped at
/// its iteration cap above its tolerance.
template <typename Real> void count_solves(const SolverCore<Real>& core, AdvanceReport& report) {
  const SolveReport& s = core.pressure->last_solve();
  report.density_iterations += s.density_iterations;
  report.density_iterations_max = std::max(report.density_iterations_max, s.density_iterations);
  report.divergence_iterations += s.divergence_iterations;
  report.divergence_iterations_max =
      std::max(report.divergence_iterations_max, s.divergence_iterations);
  report.solver_density_error_max = std::max(report.solver_density_error_max, s.density_error);
  const int capped = int(s.density_capped) + int(s.divergence_capped);
  if (capped == 0) return;
  if (report.iteration_cap_hits == 0 && core.warning) {
    const SolverSettings& ss = core.scene.solver;
    std::ostringstream msg;
    msg << "step " << core.steps << " (t = " << core.time << " s): the "
        << (s.density_capped ? "constant-density" : "divergence-free") << " solve stopped at its "
        << (s.density_capped ? ss.max_density_iterations : ss.max_divergence_iterations)
        << " iterations with a mean error of "
        << 100 * (s.density_capped ? s.density_error : s.divergence_error) << "% (tolerance "
        << 100 * (s.density_capped ? ss.density_tolerance : ss.divergence_tolerance)
        << "%); further stops in this frame are counted in run.json";
    core.warning(msg.str());
  }
  report.iteration_cap_hits += std::uint64_t(capped);
}

// A WCSPH fluid compressed this many times beyond the compression its speed of sound was chosen
// for, (max_speed / c_s)^2, is warned about: the flow has outrun material.max_speed (the sheets
// an impact spreads along a wall run at 2.5-3x the impact speed), and the stored compression
// comes back as particles shot out (measured: a block thrown into a wall at 20 m/s compressed
// to 31% with eta = 1%, its fastest particle at 123 m/s). 20, not less: an ordinary dam break's
// splash into a wall peaks at 12-14% for a step with eta = 1% (measured: the 2-D column, and
// corner_dam_break_preview over its 4 s), and a warning there would be noise.
inline constexpr double kCompressionWarningFactor = 20.0;

/// Warns once per process when WCSPH compressed a particle by more than kCompressionWarningFactor
/// times its design compression.
template <typename Real> void warn_compression(SolverCore<Real>& core) {
  const double c = core.signal_speed, v = core.scene.material.max_speed;
  if (core.compression_warned || !core.warning || c <= 0 || v <= 0) return;
  const double design = (v / c) * (v / c), compression = core.rho_max / core.rho0 - 1;
  if (compression <= kCompressionWarningFactor * design) return;
  core.compression_warned = true;
  std::ostringstream msg;
  msg << "step " << core.steps << " (t = " << core.time << " s): a particle was compressed by "
      << 100 * compression << "%, " << compression / design
      << " times the compression the speed of sound (" << c
      << " m/s) was chosen for at material.max_speed = " << v << " m/s; the flow reached "
      << std::sqrt(core.v2max)
      << " m/s. Raise material.max_speed or use solver.pressure_solver \"dfsph\" (not warned "
         "again in this run)";
  core.warning(msg.str());
}

/// Adaptive steps from the current time to `target` (s), the last one landing on it, added to
/// `report`; the pressure probes accumulate after every step.
template <typename Real>
void step_until(SolverCore<Real>& core, double target, AdvanceReport& report, bool& warned) {
  const bool probes = !core.scene.probes.empty();
  while (core.time < target) {
    const double remaining = target - core.time;
    StepLimit limit;
    double dt = choose_dt(core, limit);
    if (limit == StepLimit::floor) {
      ++report.dt_floor_hits;
      if (!warned && core.warning) {
        std::ostringstream msg;
        msg << "time step at its floor time.dt_min = " << core.scene.time.dt_min
            << " s at t = " << core.time << " s (step " << core.steps
            << "); the scene is too stiff or the fluid is blowing up";
        core.warning(msg.str());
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
    do_step(core, dt);
    core.time = land ? target : core.time + dt;
    warn_compression(core);
    if (probes) accumulate_probes(core, dt);
    ++report.steps;
    count_solves(core, report);
    ++report.limits[static_cast<std::size_t>(limit)];
    report.dt_min = std::min(report.dt_min, dt);
    report.dt_max = std::max(report.dt_max, dt);
    report.peak_speed = std::max(report.peak_speed, std::sqrt(core.v2max));
    report.peak_density_error = std::max(report.peak_density_error, core.rho_max / core.rho0 - 1);
  }
}

// A probe sample this close to the target (relative to the target, s) is taken at the target:
// k / probe_rate and f / fps of the same instant can differ in their last bits.
inline constexpr double kSampleTimeTolerance = 1e-12;

/// Advances exactly to `target` (s): adaptive steps, the last one landing on it, and one landing
/// on every probe sample time on the way (each sample into report.probe_samples).
template <typename Real> AdvanceReport advance_to(SolverCore<Real>& core, double target) {
  AdvanceReport report;
  report.dt_min = std::numeric_limits<double>::infinity();
  bool warned = false;
  core.pressure->begin_interval(core);
  if (!core.scene.probes.empty()) {
    const double slack = kSampleTimeTolerance * std::max(1.0, std::abs(target));
    for (;;) {
      const double sample = double(core.next_probe_sample) / core.scene.probe_rate;
      if (sample > target + slack) break;
      step_until(core, std::min(sample, target), report, warned);
      report.probe_samples.push_back(take_probe_sample(core));
    }
  }
  step_until(core, target, report, warned);
  if (report.steps == 0) report.dt_min = 0;
  return report;
}

/// One adaptive step of at most max_dt (s); returns the step taken.
template <typename Real> double single_step(SolverCore<Real>& core, double max_dt) {
  StepLimit limit;
  const double dt = std::min(choose_dt(core, limit), max_dt);
  core.pressure->begin_interval(core);
  do_step(core, dt);
  core.time += dt;
  return dt;
}

} // namespace tait::sim
