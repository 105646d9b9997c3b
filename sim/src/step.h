// One time step, made of named stages (docs/architecture.md, "The solver step"):
//   integrate     v += a dt/2; x += v dt, the container's clamps      (integrate.h, boundaries.h)
//   boundaries    the mesh colliders' guard                            (boundaries.h)
//   sources       emitters add fluid, open faces remove what left      (sources.h)
//   neighbours    stable counting sort by cell                         (neighbours.h)
//   density       rho by summation, walls included                     (density.h)
//   pressure      the pressure solve: density -> pressure term         (pressure_solver.h)
//   forces        every active pair term fused in one pass             (forces.h)
//   integrate     v += a dt/2; extremes for the next dt; finite check  (integrate.h, stats.h)
// and the loop that advances to a time with adaptive steps (time_step.h) landing exactly on it.
#pragma once

#include <algorithm>
#include <limits>
#include <sstream>

#include "boundaries.h"
#include "core.h"
#include "density.h"
#include "forces.h"
#include "integrate.h"
#include "neighbours.h"
#include "pressure_solver.h"
#include "sources.h"
#include "stats.h"
#include "time_step.h"

namespace tait::sim {

/// The step the criteria allow now (time_step.h), and what limited it. Emitters count with their
/// speed from the start: the particles a step emits are not in v2max yet when it is chosen.
template <typename Real> double choose_dt(const SolverCore<Real>& core, StepLimit& limit) {
  const StepInputs in{
      core.scene.time, core.scene,        core.h,
      core.rho0,       core.signal_speed, std::max(std::sqrt(core.v2max), core.emitter_speed),
      core.sigma};
  return choose_dt(in, std::sqrt(core.a2max), limit);
}

/// Density, pressure and forces of the current (sorted) state: the accelerations.
template <typename Real> void evaluate_forces(SolverCore<Real>& core) {
  density_stage(core);
  core.pressure->solve(core);
  force_stage(core);
}

/// One step of dt seconds (the time is advanced by the caller).
template <typename Real> void do_step(SolverCore<Real>& core, double dt_double) {
  const Real dt = Real(dt_double);
  kick_and_drift(core, dt);
  if (!core.solids.empty()) core.counters.wall_clamps += guard_solids(core);
  if (!core.nozzles.empty() && !core.relaxing) emit(core, dt_double);
  if (core.any_open()) remove_departed(core);
  sort_by_cell(core);
  evaluate_forces(core);
  final_kick(core, dt);
  ++core.steps;
  ++core.counters.steps;
  const Extremes e = reduce_extremes(core);
  if (e.bad) report_non_finite(core);
  take_extremes(core, e);
}

/// Advances exactly to `target` (s): adaptive steps, the last one landing on it.
template <typename Real> AdvanceReport advance_to(SolverCore<Real>& core, double target) {
  AdvanceReport report;
  report.dt_min = std::numeric_limits<double>::infinity();
  bool warned = false;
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
    ++report.steps;
    ++report.limits[static_cast<std::size_t>(limit)];
    report.dt_min = std::min(report.dt_min, dt);
    report.dt_max = std::max(report.dt_max, dt);
  }
  if (report.steps == 0) report.dt_min = 0;
  return report;
}

/// One adaptive step of at most max_dt (s); returns the step taken.
template <typename Real> double single_step(SolverCore<Real>& core, double max_dt) {
  StepLimit limit;
  const double dt = std::min(choose_dt(core, limit), max_dt);
  do_step(core, dt);
  core.time += dt;
  return dt;
}

} // namespace tait::sim
