// Surface tension against Rayleigh (1879): a droplet's mode-2 oscillation has
// omega^2 = 8 sigma / (rho R^3). At R = 10 spacings the measured sigma (the mean period of three
// jittered droplets) calibrates the model
// (surface_tension_sigma() must agree with it within 15%: its calibration constants in
// sim/src/surface_tension_sigma.cpp were measured by this test), and at R = 8 and 12.5 spacings the
// period must follow R^(3/2) from the calibration radius within 15%. Minutes long: label slow.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "tait/numbers.h"

#include "surface_tension_support.h"

using tait::sim::testing::DropletFigures;
using tait::sim::testing::mode2_droplet;

namespace {

using tait::kPi;
constexpr double kSpacing = 0.001;         // m
constexpr double kCalibrationCells = 10.0; // R / dx of the calibration droplet
constexpr double kPeriods = 2.5;           // expected periods simulated per droplet
constexpr double kTolerance = 0.15;        // the band
constexpr unsigned kRealisations = 3;      // jittered droplets averaged per radius
constexpr double kRho0 = 1000.0;           // kg/m^3

DropletFigures run(const std::string& model, double coefficient, double cells, unsigned seed) {
  const DropletFigures d = mode2_droplet(model, coefficient, cells, kSpacing, kPeriods, seed);
  std::printf("%s %g, R = %g dx, seed %u (%zu particles, R = %.4g m): period %.4g s (Rayleigh "
              "with the model's sigma %.4g s), damping %.3g 1/s, sigma measured %.4g N/m, model "
              "%.4g N/m, fit residual %.2g of amplitude %.2g, max density error %.4f, %llu steps\n",
              model.c_str(), coefficient, cells, seed, d.particles, d.radius,
              2 * kPi / d.omega_undamped, 2 * kPi / d.omega_rayleigh, d.fit.beta, d.sigma_measured,
              d.sigma_model, d.fit.rms_residual, d.fit.amplitude, d.density_error_max,
              static_cast<unsigned long long>(d.steps));
  // A clean oscillation: the fit explains the signal, and the mode lives for the whole run.
  EXPECT_LT(d.fit.rms_residual, 0.25 * d.fit.amplitude);
  EXPECT_LT(d.fit.beta, 0.25 * d.fit.omega);
  // The cohesion compresses the drop (c_s = 2 m/s); its acoustic modes (~c_s / R = 200 rad/s)
  // stay far above the capillary one (~14 rad/s).
  EXPECT_LT(d.density_error_max, 0.1);
  // Pair forces are antisymmetric: what momentum appears is float round-off over ~6000 steps.
  EXPECT_LT(d.momentum, 1e-4 * d.gross_momentum);
  return d;
}

// The mean period of kRealisations jittered droplets of one radius, and its volume-equivalent
// radius. One realisation is not enough: a change in the last bits of the forces moved one
// droplet's period by 8% (the surface particles' rearrangement is chaotic), so each figure is
// an average and the scatter is printed.
struct MeanPeriod {
  double period = 0, radius = 0, sigma_model = 0;
};

MeanPeriod mean_period(const std::string& model, double coefficient, double cells) {
  MeanPeriod m;
  double lo = 1e300, hi = 0;
  for (unsigned seed = 1; seed <= kRealisations; ++seed) {
    const DropletFigures d = run(model, coefficient, cells, seed);
    const double period = 2 * kPi / d.omega_undamped;
    m.period += period / kRealisations;
    lo = std::min(lo, period), hi = std::max(hi, period);
    m.radius = d.radius, m.sigma_model = d.sigma_model;
  }
  std::printf("  R = %g dx: mean period %.4g s, scatter %.1f%% (max - min over the mean)\n", cells,
              m.period, 100 * (hi - lo) / m.period);
  return m;
}

void check_model(const std::string& model, double coefficient) {
  const MeanPeriod calibration = mean_period(model, coefficient, kCalibrationCells);
  const double omega = 2 * kPi / calibration.period;
  const double sigma = omega * omega * kRho0 * std::pow(calibration.radius, 3) / 8;
  std::printf("  calibration: sigma measured %.4g N/m, model %.4g N/m (%+.1f%%)\n", sigma,
              calibration.sigma_model, 100 * (calibration.sigma_model / sigma - 1));
  EXPECT_NEAR(calibration.sigma_model / sigma, 1.0, kTolerance);
  for (const double cells : {8.0, 12.5}) {
    const MeanPeriod d = mean_period(model, coefficient, cells);
    const double expected = calibration.period * std::pow(d.radius / calibration.radius, 1.5);
    std::printf("  R = %g dx: R^(3/2) from the calibration predicts %.4g s (%+.1f%%)\n", cells,
                expected, 100 * (d.period / expected - 1));
    EXPECT_NEAR(d.period / expected, 1.0, kTolerance) << "R = " << cells << " dx";
  }
}

} // namespace

// gamma = 1 at 1 mm spacing: sigma ~ 0.024 N/m, period ~0.45 s at R = 1 cm.
TEST(SurfaceTensionSlow, AkinciDropletMode2MatchesRayleigh) {
  check_model("akinci", 1.0);
}

// Becker & Teschner 2007 has no such test: its purely attractive cohesion does not hold a
// droplet together long enough to oscillate reliably. Measured with kappa = 2.4e-3 m^3/s^2: at
// R = 10 dx a droplet rang through a 0.6 s run at 0.22 times the continuum sigma, but at R = 8 dx
// the quadrupole moment grew without bound from the first period, at mu = 1e-4 and at
// 1e-3 Pa s. So surface_tension_sigma() uses its continuum estimate uncalibrated, and "sigma"
// is refused for that model.
