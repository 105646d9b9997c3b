// Time-step control: the largest step every criterion allows. The CFL condition on the pressure
// solver's signal speed (Monaghan 1992 eq. 4.12, Becker & Teschner 2007 eq. 8) and the force
// criterion (Monaghan 1992 eq. 4.11) hold for every scene; each listed effect whose kEffectTable
// row names a step limit adds its own (its term's step_limit(): viscous, capillary, the
// artificial viscosity's CFL), in table order, and the scene's dt_min and dt_max bound it.
#pragma once

#include <cmath>
#include <limits>

#include "tait/sim/scene.h"

namespace tait::sim {

/// What the time step is chosen from.
struct StepInputs {
  const TimeSettings& time;
  const Scene& scene;
  double h = 0;                     ///< smoothing length H/2, m
  double rho0 = 0;                  ///< kg/m^3
  double signal_speed = 0;          ///< the pressure solver's CFL sound speed, m/s
  double viscosity_sound_speed = 0; ///< the artificial viscosity's sound speed, m/s
  double max_speed = 0;             ///< fastest particle or nozzle, m/s
  double sigma = 0;                 ///< surface tension, N/m
  double wall_shear_scale = 0;      ///< wall_law's w0 / C_wet, 1/m (effects/wall_law.h)
  /// the pressure solver's own bound (DFSPH's on its density prediction), s
  double solver_limit = std::numeric_limits<double>::infinity();
};

/// The step the criteria allow for a state whose largest acceleration is max_acceleration
/// (m/s^2), and what limited it. Compiled on its own without FMA contraction (time_step.cpp), so
/// the step is the same whatever the caller's precision and whatever the compiler inlines. The
/// limits are the scene's effects': the start-up relaxation's pseudo-steps take the same steps as
/// the run (it leaves out effects, not their limits).
double choose_dt(const StepInputs& in, double max_acceleration, StepLimit& limit);

} // namespace tait::sim
