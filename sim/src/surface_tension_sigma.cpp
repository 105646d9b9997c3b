// The surface tension sigma of a scene's model and coefficient (the capillary step limit and
// run.json), and the coefficient that gives a target sigma: declared in tait/sim/solver.h.
#include <cmath>
#include <string>

#include "tait/numbers.h"
#include "tait/sim/kernels.h"
#include "tait/sim/solver.h"

namespace tait::sim {

namespace {

// Calibration of surface_tension_sigma(): the sigma measured with a mode-2 droplet (Rayleigh
// 1879, omega^2 = 8 sigma / (rho R^3)) over the continuum estimate of the model's pair cohesion,
// at R = 10 dx, dx = 1 mm, rho0 = 1000 kg/m^3 (SurfaceTension.DropletMode2MatchesRayleigh
// re-measures them and fails if they drift by more than 15%).
// Akinci: the curvature term adds about as much again as the cohesion (measured 2.06 at
// R = 10 dx, 1.97 at 8 dx and 2.04 at 12.5 dx, each the mean period of three jittered droplets,
// with gamma = 1 and a 10% strain). Because the cohesion
// scales as rho0^2 and the curvature term as rho0, the factor holds for water-like densities.
constexpr double kAkinciSigmaCalibration = 2.0;
// Becker & Teschner: the cohesion is the whole model, and it is not calibrated: its droplet
// does not hold together long enough to oscillate (tests/sim/test_surface_tension_slow.cpp), so
// the continuum estimate stands. A droplet of R = 10 dx rang through a 0.6 s run at 0.22 times
// this sigma, so the estimate errs towards a shorter capillary time step.
constexpr double kBeckerTeschnerSigmaCalibration = 1.0;
// The setup the Akinci calibration was measured in, and how far the rest density may stray
// before surface_tension_calibration_warning() speaks (the curvature share scales as rho0, the
// cohesion's as rho0^2: 20% off moves their sum by about 10%).
constexpr double kAkinciCalibratedSupport = 2.0;    // spacings
constexpr double kAkinciCalibratedDensity = 1000.0; // kg/m^3
constexpr double kAkinciDensityBand = 0.2;
// Midpoint-rule intervals of the sigma integrals over [0, H]: the integrands are piecewise
// polynomials, so this is exact to ~1e-7.
constexpr int kSigmaQuadratureIntervals = 4096;

} // namespace

namespace {

// surface_tension_sigma() for a coefficient of 1 (sigma is linear in the coefficient).
double sigma_per_coefficient(const Scene& scene, double particle_mass) {
  const Material& mat = scene.material;
  const double H = scene.support_radius(), rho0 = mat.rest_density;
  const double n = rho0 / particle_mass; // particles per m^3
  const double dr = H / kSigmaQuadratureIntervals;
  // int_0^H f(r) r^4 dr for the pair force magnitude f (attraction positive).
  double integral = 0;
  if (mat.surface_tension_model == SurfaceTensionModel::akinci) {
    // Akinci et al. 2013 eqs. 1-2: f = gamma m^2 C(r).
    const double c_norm = 32.0 / (kPi * std::pow(H, 9));
    for (int k = 0; k < kSigmaQuadratureIntervals; ++k) {
      const double r = (k + 0.5) * dr;
      const double cubes = std::pow(H - r, 3) * std::pow(r, 3);
      const double C = c_norm * (2 * r > H ? cubes : 2 * cubes - std::pow(H, 6) / 64);
      integral += particle_mass * particle_mass * C * std::pow(r, 4) * dr;
    }
    integral *= kAkinciSigmaCalibration;
  } else {
    // Becker & Teschner 2007 eq. 13 with W taken at no less than the spacing
    // (effects/surface_tension.h): f = m kappa r W(max(r, dx)).
    const CubicSplineSet<double> cubic(H);
    const MullerSet<double> muller(H);
    for (int k = 0; k < kSigmaQuadratureIntervals; ++k) {
      const double r = (k + 0.5) * dr, rw = std::max(r, scene.particle_spacing);
      const double W = scene.solver.kernel == KernelFamily::muller ? muller.density(rw * rw, rw)
                                                                   : cubic.density(rw * rw, rw);
      integral += particle_mass * r * W * std::pow(r, 4) * dr;
    }
    integral *= kBeckerTeschnerSigmaCalibration;
  }
  return kPi / 8.0 * n * n * integral;
}

} // namespace

double surface_tension_sigma(const Scene& scene, double particle_mass) {
  if (!scene.effects.has(Effect::surface_tension) || !(particle_mass > 0)) return 0.0;
  const Material& mat = scene.material;
  if (mat.surface_tension_target_sigma > 0) return mat.surface_tension_target_sigma;
  return mat.surface_tension * sigma_per_coefficient(scene, particle_mass);
}

std::string surface_tension_calibration_warning(const Scene& scene) {
  if (!scene.effects.has(Effect::surface_tension)) return "";
  const Material& mat = scene.material;
  if (mat.surface_tension_model != SurfaceTensionModel::akinci)
    return "surface tension: becker_teschner's sigma (surface_tension_sigma in run.json, used by "
           "the capillary step limit) is an uncalibrated estimate, see docs/scene-format.md";
  std::string differs;
  auto add = [&](const std::string& what) { differs += (differs.empty() ? "" : ", ") + what; };
  if (scene.solver.kernel != KernelFamily::cubic_spline) add("kernel muller");
  if (std::abs(scene.solver.support_radius - kAkinciCalibratedSupport) > 1e-9)
    add("support radius " + std::to_string(scene.solver.support_radius) + " spacings");
  if (std::abs(mat.rest_density / kAkinciCalibratedDensity - 1) > kAkinciDensityBand)
    add("rest density " + std::to_string(mat.rest_density) + " kg/m^3");
  if (differs.empty()) return "";
  return "surface tension: akinci's sigma was calibrated with the cubic spline, support radius "
         "2 spacings and water's density; with " +
         differs + " the sigma in run.json and the capillary step limit are estimates";
}

double surface_tension_coefficient(const Scene& scene, double particle_mass) {
  if (!scene.effects.has(Effect::surface_tension) || !(particle_mass > 0)) return 0.0;
  const Material& mat = scene.material;
  if (mat.surface_tension_target_sigma > 0)
    return mat.surface_tension_target_sigma / sigma_per_coefficient(scene, particle_mass);
  return mat.surface_tension;
}

} // namespace tait::sim
