// The time-step criteria (time_step.h). This file is compiled with -ffp-contract=off: a
// contracted c_s (1 + 0.6 alpha) + v_max rounds differently from the uncontracted sum, and
// whether GCC contracts it depended on what it inlined (measured: the double build's steps
// differed in the last bit from the float build's for the same state).
#include "time_step.h"

#include <algorithm>
#include <cmath>

#include "effects/terms.h"

namespace tait::sim {

double choose_dt(const StepInputs& in, double max_acceleration, StepLimit& limit) {
  const TimeSettings& t = in.time;
  double dt = t.dt_max;
  limit = StepLimit::dt_max;
  auto consider = [&](double candidate, StepLimit why) {
    if (candidate < dt) dt = candidate, limit = why;
  };
  const double c = in.signal_speed, vmax = in.max_speed;
  // CFL: dt <= lambda h / (c_s + v_max).
  if (c + vmax > 0) consider(t.cfl * in.h / (c + vmax), StepLimit::cfl);
  // Force criterion: dt <= 0.25 sqrt(h / a_max).
  if (max_acceleration > 0)
    consider(t.force_factor * std::sqrt(in.h / max_acceleration), StepLimit::force);
  consider(in.solver_limit, StepLimit::density);
  using Terms = PairTerms<double, CubicSplineSet<double>, PressureForm::density_weighted>;
  for (const EffectInfo& row : kEffectTable)
    if (row.step_limit != StepLimit::none && in.scene.effects.has(row.effect))
      consider(effect_step_limit(row.effect, in, Terms{}), row.step_limit);
  if (dt < t.dt_min) dt = t.dt_min, limit = StepLimit::floor;
  return dt;
}

} // namespace tait::sim
