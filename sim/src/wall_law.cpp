// Spalding's law of the wall and its inverse (tait/sim/wall_law.h).
#include "tait/sim/wall_law.h"

#include <algorithm>
#include <cmath>

namespace tait::sim {

namespace {

// e^x - 1 - x - x^2/2 - x^3/6 without the cancellation of the formula as written: the series
// from x^4/4! below x = 1 (its terms fall by at least 5x each, so 20 terms reach 1e-16).
double exp_tail4(double x) {
  if (x >= 1.0) return std::expm1(x) - x - x * x / 2 - x * x * x / 6;
  double term = x * x * x * x / 24, sum = 0;
  for (int n = 5; n < 25 && term != 0; ++n)
    sum += term, term *= x / n;
  return sum;
}
// d/du+ of spalding_y_plus: 1 + e^(-kappa B) kappa (e^(kappa u+) - 1 - kappa u+ - (kappa u+)^2/2).
double spalding_slope(double u_plus, const WallLawConstants& law) {
  const double x = law.kappa * u_plus;
  const double tail3 = exp_tail4(x) + x * x * x / 6;
  return 1 + std::exp(-law.kappa * law.intercept) * law.kappa * tail3;
}

} // namespace

double spalding_y_plus(double u_plus, const WallLawConstants& law) {
  return u_plus + std::exp(-law.kappa * law.intercept) * exp_tail4(law.kappa * u_plus);
}

double wall_friction_velocity(double speed, double distance, double kinematic_viscosity,
                              const WallLawConstants& law) {
  if (!(speed > 0)) return 0;
  const double reynolds = speed * distance / kinematic_viscosity; // u+ y+, the local Re
  const double target = std::log(reynolds);
  // y+ >= u+, so u+ y+ = Re puts u+ at or below sqrt(Re): the root lies in (0, sqrt(Re)].
  double lo = 0, hi = std::sqrt(reynolds);
  // Start from the log law's u+ (a few fixed-point steps of u+ = (ln(Re/u+) + kappa B)/kappa),
  // or the sublayer's sqrt(Re) where that is smaller.
  double u = 10;
  for (int k = 0; k < 4; ++k)
    u = std::max(1.0, (std::log(reynolds / u) + law.kappa * law.intercept) / law.kappa);
  u = std::min(u, hi);
  constexpr int kMaxIterations = 200; // bisection alone halves a bracket of 1e3 to 1e-12 in 50
  for (int it = 0; it < kMaxIterations; ++it) {
    const double y_plus = spalding_y_plus(u, law);
    const double residual = std::log(u * y_plus) - target; // increasing in u
    if (residual > 0)
      hi = u;
    else
      lo = u;
    const double slope = 1 / u + spalding_slope(u, law) / y_plus;
    double next = u - residual / slope;
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    const bool done = std::abs(next - u) <= 1e-13 * u;
    u = next;
    if (done) break;
  }
  return speed / u;
}

} // namespace tait::sim
