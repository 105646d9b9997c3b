#include "surface_tension_support.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "tait/numbers.h"

#include "test_helpers.h"

namespace tait::sim::testing {

namespace {

using tait::kPi;
constexpr double kRho0 = 1000.0; // kg/m^3, water
constexpr double kStrain = 0.1;  // amplitude of the mode-2 strain the droplet is started with

std::string surface_tension_material(const std::string& model, double coefficient, double viscosity,
                                     double speed_of_sound) {
  char text[400];
  std::snprintf(text, sizeof text,
                R"({"rest_density": %g, "viscosity": %g, "speed_of_sound": %g,
                    "surface_tension": {"model": "%s", "coefficient": %.17g}})",
                kRho0, viscosity, speed_of_sound, model.c_str(), coefficient);
  return text;
}

// Solves the 3x3 system m x = v (symmetric positive definite normal equations) by Cramer's rule.
bool solve3(const double m[3][3], const double v[3], double x[3]) {
  auto det = [](const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  };
  const double d = det(m);
  if (!(std::abs(d) > 0)) return false;
  for (int k = 0; k < 3; ++k) {
    double b[3][3];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        b[r][c] = c == k ? v[r] : m[r][c];
    x[k] = det(b) / d;
  }
  return true;
}

// Residual sum of squares of the best (a, b, c) for fixed omega and beta.
double residual(const std::vector<double>& t, const std::vector<double>& q, double omega,
                double beta, double* coefficients) {
  double m[3][3] = {}, v[3] = {}, qq = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double e = std::exp(-beta * t[k]);
    const double f[3] = {1.0, e * std::cos(omega * t[k]), e * std::sin(omega * t[k])};
    for (int a = 0; a < 3; ++a) {
      v[a] += f[a] * q[k];
      for (int b = 0; b < 3; ++b)
        m[a][b] += f[a] * f[b];
    }
    qq += q[k] * q[k];
  }
  double x[3];
  if (!solve3(m, v, x)) return std::numeric_limits<double>::infinity();
  if (coefficients)
    for (int a = 0; a < 3; ++a)
      coefficients[a] = x[a];
  return qq - (x[0] * v[0] + x[1] * v[1] + x[2] * v[2]);
}

} // namespace

Scene zero_g_cube_with(const std::string& surface_tension) {
  // Viscosity 0.5 Pa s damps the cube's oscillation about its spherical shape within the run
  // (viscous time rho L^2 / mu ~ 1 s at the cube's 5 cm half-edge); c_s = 5 m/s is 50 times the
  // largest speed the rounding reaches.
  const bool on = !surface_tension.empty();
  return make_scene(on ? R"(["pressure", "viscosity", "surface_tension"])"
                       : R"(["pressure", "viscosity"])",
                    R"([{"box": {"min": [0.15, 0.15, 0.15], "max": [0.25, 0.25, 0.25]}}])",
                    R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                    R"({"rest_density": 1000, "viscosity": 0.5, "speed_of_sound": 5)" +
                        (on ? ", \"surface_tension\": " + surface_tension : std::string()) + "}",
                    R"(, "particle_spacing": 0.01, "gravity": [0, 0, 0])");
}

Scene zero_g_cube(const std::string& model, double coefficient) {
  char surface[200];
  std::snprintf(surface, sizeof surface, R"({"model": "%s", "coefficient": %.17g})", model.c_str(),
                coefficient);
  return zero_g_cube_with(surface);
}

OscillationFit fit_damped_oscillation(const std::vector<double>& t, const std::vector<double>& q,
                                      double omega_lo, double omega_hi) {
  // Coarse grid, then two refinements around the best point.
  double best = std::numeric_limits<double>::infinity(), best_omega = omega_lo, best_beta = 0;
  double w_lo = omega_lo, w_hi = omega_hi, b_lo = 0, b_hi = 0.5 * omega_hi;
  for (int pass = 0; pass < 3; ++pass) {
    constexpr int kOmegaPoints = 200, kBetaPoints = 40;
    for (int i = 0; i <= kOmegaPoints; ++i) {
      const double w = w_lo + (w_hi - w_lo) * i / kOmegaPoints;
      for (int j = 0; j <= kBetaPoints; ++j) {
        const double b = b_lo + (b_hi - b_lo) * j / kBetaPoints;
        const double r = residual(t, q, w, b, nullptr);
        if (r < best) best = r, best_omega = w, best_beta = b;
      }
    }
    const double dw = 2 * (w_hi - w_lo) / kOmegaPoints, db = 2 * (b_hi - b_lo) / kBetaPoints;
    w_lo = std::max(best_omega - dw, 1e-9), w_hi = best_omega + dw;
    b_lo = std::max(best_beta - db, 0.0), b_hi = best_beta + db;
  }
  OscillationFit fit;
  double c[3] = {};
  residual(t, q, best_omega, best_beta, c);
  fit.omega = best_omega;
  fit.beta = best_beta;
  fit.amplitude = std::hypot(c[1], c[2]);
  fit.rms_residual = std::sqrt(std::max(best, 0.0) / double(t.size()));
  return fit;
}

DropletFigures mode2_droplet(const std::string& model, double coefficient, double cells, double dx,
                             double periods, unsigned seed) {
  const double R = cells * dx, L = 4 * R, lo = L / 2 - R - dx, hi = L / 2 + R + dx;
  char geometry[300], extra[200];
  std::snprintf(geometry, sizeof geometry, R"([{"box": {"min": [%.17g, %.17g, %.17g],
                "max": [%.17g, %.17g, %.17g]}}])",
                lo, lo, lo, hi, hi, hi);
  std::snprintf(extra, sizeof extra, R"(, "particle_spacing": %.17g, "gravity": [0, 0, 0])", dx);
  char container[200];
  std::snprintf(container, sizeof container, R"({"min": [0, 0, 0], "max": [%.17g, %.17g, %.17g]})",
                L, L, L);
  // Water-like: mu = 1e-4 Pa s keeps the particle noise down while its damping of the mode,
  // 5 nu / R^2 (Lamb 1932, the decay of a drop's oscillations), stays below 0.5% of omega; c_s = 2
  // m/s holds the Laplace pressure 2 sigma / R (~14 Pa at R = 1 cm, sigma = 0.07 N/m) to under 1%
  // compression.
  const Scene scene =
      make_scene(R"(["pressure", "viscosity", "surface_tension"])", geometry, container,
                 surface_tension_material(model, coefficient, 1e-4, 2.0), extra);
  Solver solver(scene);
  // The lattice's ball around its centre.
  const std::vector<Vec3> lattice = solver.positions();
  Vec3 centre{0, 0, 0};
  for (const Vec3& p : lattice)
    for (int a = 0; a < 3; ++a)
      centre[a] += p[a] / double(lattice.size());
  std::vector<Vec3> ball;
  for (const Vec3& p : lattice) {
    const double d2 = (p[0] - centre[0]) * (p[0] - centre[0]) +
                      (p[1] - centre[1]) * (p[1] - centre[1]) +
                      (p[2] - centre[2]) * (p[2] - centre[2]);
    if (d2 < R * R) ball.push_back(p);
  }
  if (seed != 0) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.01 * dx, 0.01 * dx);
    for (Vec3& p : ball)
      for (double& c : p)
        c += jitter(rng);
  }
  DropletFigures out;
  out.particles = ball.size();
  out.radius = std::cbrt(3.0 * solver.particle_mass() * double(ball.size()) / (4 * kPi * kRho0));
  out.sigma_model = solver.surface_tension_sigma();
  // Rayleigh 1879: omega_l^2 = l (l - 1) (l + 2) sigma / (rho R^3), l = 2.
  out.omega_rayleigh = std::sqrt(8 * out.sigma_model / (kRho0 * std::pow(out.radius, 3)));
  // The mode is started at once from the lattice's ball, with a 10% strain: at 5% and below the
  // signal is lost in the ringing of the stepped lattice surface (2.5% gave no clean period at
  // all), and a ball settled at rest first turns solid-like (it keeps part of its deformation
  // and rings faster, damped within a period); Rayleigh's frequency falls only by O(strain^2)
  // at this amplitude.
  const double period = 2 * kPi / out.omega_rayleigh;
  const double strain_rate = kStrain * out.omega_rayleigh;
  std::vector<Vec3> velocity(ball.size());
  for (std::size_t i = 0; i < ball.size(); ++i)
    velocity[i] = {strain_rate * (ball[i][0] - centre[0]), strain_rate * (ball[i][1] - centre[1]),
                   -2 * strain_rate * (ball[i][2] - centre[2])};
  solver.set_particles(ball, velocity);
  for (const Vec3& v : velocity)
    out.gross_momentum += solver.particle_mass() * std::hypot(v[0], v[1], v[2]);

  const double start = solver.time(), duration = periods * period;
  const int samples = static_cast<int>(std::ceil(periods * 60));
  std::vector<double> t, q;
  for (int k = 0; k <= samples; ++k) {
    const double time = duration * k / samples;
    if (k > 0) {
      const AdvanceReport report = solver.advance_to(start + time);
      out.capillary_steps += report.limits[static_cast<std::size_t>(StepLimit::capillary)];
    }
    const std::vector<Vec3> x = solver.positions();
    Vec3 c{0, 0, 0};
    for (const Vec3& p : x)
      for (int a = 0; a < 3; ++a)
        c[a] += p[a] / double(x.size());
    double moment = 0;
    for (const Vec3& p : x) {
      const double X = p[0] - c[0], Y = p[1] - c[1], Z = p[2] - c[2];
      moment += Z * Z - 0.5 * (X * X + Y * Y);
    }
    t.push_back(time);
    q.push_back(moment / double(x.size()) / (out.radius * out.radius));
  }
  out.fit = fit_damped_oscillation(t, q, 0.3 * out.omega_rayleigh, 3.0 * out.omega_rayleigh);
  out.omega_undamped = std::hypot(out.fit.omega, out.fit.beta);
  out.sigma_measured =
      out.omega_undamped * out.omega_undamped * kRho0 * std::pow(out.radius, 3) / 8.0;
  const StateStats stats = solver.stats();
  out.density_error_max = stats.density_error_max;
  out.momentum = std::hypot(stats.momentum[0], stats.momentum[1], stats.momentum[2]);
  out.steps = solver.steps();
  return out;
}

} // namespace tait::sim::testing
