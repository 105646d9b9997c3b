// Shared by the surface tension suites: a cube of fluid in zero gravity, a droplet's mode-2
// oscillation and the fit that measures its frequency.
#pragma once

#include <string>
#include <vector>

#include "tait/sim/scene.h"
#include "tait/sim/solver.h"

namespace tait::sim::testing {

/// A 10 x 10 x 10 particle cube of water (1 cm spacing, 10 cm edge) in zero gravity, with the
/// given surface tension model ("akinci", "becker_teschner") and coefficient.
Scene zero_g_cube(const std::string& model, double coefficient);

/// The same cube with material.surface_tension set to the JSON object `surface_tension` (e.g.
/// {"model": "akinci", "sigma": 0.03}), or without the effect when it is empty.
Scene zero_g_cube_with(const std::string& surface_tension);

/// A fitted damped oscillation q(t) = a + exp(-beta t) (b cos(omega t) + c sin(omega t)).
struct OscillationFit {
  double omega = 0; ///< rad/s
  double beta = 0;  ///< 1/s
  double amplitude = 0;
  double rms_residual = 0;
};

/// Least-squares fit of the damped oscillation to samples (t, q): omega on a grid over
/// [omega_lo, omega_hi], beta over [0, omega_hi / 2], each refined, (a, b, c) solved exactly.
OscillationFit fit_damped_oscillation(const std::vector<double>& t, const std::vector<double>& q,
                                      double omega_lo, double omega_hi);

/// What a mode-2 droplet did.
struct DropletFigures {
  std::size_t particles = 0;
  double radius = 0;         ///< volume-equivalent radius, m
  double sigma_model = 0;    ///< surface_tension_sigma() of the scene, N/m
  double omega_rayleigh = 0; ///< sqrt(8 sigma_model / (rho0 R^3)), rad/s
  OscillationFit fit;        ///< of the quadrupole moment
  double omega_undamped = 0; ///< sqrt(omega^2 + beta^2), rad/s
  double sigma_measured = 0; ///< omega_undamped^2 rho0 R^3 / 8, N/m
  double density_error_max = 0;
  double momentum = 0;       ///< |total momentum| at the end, kg m/s
  double gross_momentum = 0; ///< sum of m |v_i| at the start, kg m/s (the scale of round-off)
  std::uint64_t capillary_steps = 0; ///< steps limited by the capillary condition
  std::uint64_t steps = 0;
};

/// A droplet of radius `cells` spacings (spacing dx, m) in zero gravity: the lattice's ball,
/// started with the l = 2 potential flow v = A (x, y, -2z) (A = 10% of the expected frequency,
/// a 10% strain) and run for `periods` expected periods; the quadrupole moment
/// <z^2 - (x^2 + y^2)/2> / R^2 is sampled 60 times a period and fitted. A nonzero `seed`
/// jitters the lattice positions by up to 1% of the spacing (std::mt19937): an independent
/// realisation of the same droplet.
DropletFigures mode2_droplet(const std::string& model, double coefficient, double cells, double dx,
                             double periods, unsigned seed = 0);

} // namespace tait::sim::testing
