// Surface tension against Rayleigh (1879): a droplet's mode-2 oscillation has
// omega^2 = 8 sigma / (rho R^3). At R = 10 spacings the measured sigma calibrates the model
// (surface_tension_sigma() must agree with it within 15%: its calibration constants in
// sim/src/solver.cpp were measured by this test), and at R = 8 and 12.5 spacings the period
// must follow R^(3/2) from the calibration radius within 15%. Minutes long: label slow.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "surface_tension_support.h"

using tait::sim::testing::DropletFigures;
using tait::sim::testing::mode2_droplet;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSpacing = 0.001;         // m
constexpr double kCalibrationCells = 10.0; // R / dx of the calibration droplet
constexpr double kPeriods = 2.5;           // expected periods simulated per droplet
constexpr double kTolerance = 0.15;        // the band

DropletFigures run(const std::string& model, double coefficient, double cells) {
  const DropletFigures d = mode2_droplet(model, coefficient, cells, kSpacing, kPeriods);
  std::printf("%s %g, R = %g dx (%zu particles, R = %.4g m): period %.4g s (Rayleigh with the "
              "model's sigma %.4g s), damping %.3g 1/s, sigma measured %.4g N/m, model %.4g N/m, "
              "fit residual %.2g of amplitude %.2g, max density error %.4f, %llu steps\n",
              model.c_str(), coefficient, cells, d.particles, d.radius, 2 * kPi / d.fit.omega,
              2 * kPi / d.omega_rayleigh, d.fit.beta, d.sigma_measured, d.sigma_model,
              d.fit.rms_residual, d.fit.amplitude, d.density_error_max,
              static_cast<unsigned long long>(d.steps));
  return d;
}

void check_model(const std::string& model, double coefficient) {
  const DropletFigures calibration = run(model, coefficient, kCalibrationCells);
  // A clean oscillation: the fit explains the signal, and the mode lives for the whole run.
  EXPECT_LT(calibration.fit.rms_residual, 0.25 * calibration.fit.amplitude);
  EXPECT_LT(calibration.fit.beta, 0.25 * calibration.fit.omega);
  // The cohesion compresses the drop (c_s = 2 m/s); its acoustic modes (~c_s / R = 200 rad/s)
  // stay far above the capillary one (~14 rad/s).
  EXPECT_LT(calibration.density_error_max, 0.1);
  EXPECT_LT(calibration.momentum, 1e-9);
  EXPECT_NEAR(calibration.sigma_model / calibration.sigma_measured, 1.0, kTolerance);
  const double period0 = 2 * kPi / calibration.omega_undamped;
  for (const double cells : {8.0, 12.5}) {
    const DropletFigures d = run(model, coefficient, cells);
    const double expected = period0 * std::pow(d.radius / calibration.radius, 1.5);
    const double period = 2 * kPi / d.omega_undamped;
    std::printf("  R = %g dx: period %.4g s, R^(3/2) from the calibration predicts %.4g s "
                "(%+.1f%%)\n",
                cells, period, expected, 100 * (period / expected - 1));
    EXPECT_NEAR(period / expected, 1.0, kTolerance) << "R = " << cells << " dx";
    EXPECT_LT(d.fit.rms_residual, 0.25 * d.fit.amplitude);
  }
}

} // namespace

// gamma = 1 at 1 mm spacing: sigma ~ 0.024 N/m, period ~0.45 s at R = 1 cm.
TEST(SurfaceTensionSlow, AkinciDropletMode2MatchesRayleigh) {
  check_model("akinci", 1.0);
}

// Becker & Teschner 2007 has no such test: its purely attractive cohesion does not hold a
// droplet together long enough to oscillate (measured with kappa = 2.4e-3 m^3/s^2 at R = 8 dx:
// the quadrupole moment grows without bound from the first period, at mu = 1e-4 and at
// 1e-3 Pa s), so surface_tension_sigma() uses its continuum estimate uncalibrated.
