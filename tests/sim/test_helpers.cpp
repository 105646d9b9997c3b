#include "test_helpers.h"

namespace tait::sim::testing {

std::string scene_json(const std::string& effects, const std::string& fluid,
                       const std::string& container, const std::string& material,
                       const std::string& extra) {
  return R"({"name": "test", "particle_spacing": 0.02, "container": )" + container +
         R"(, "fluid": )" + fluid + R"(, "material": )" + material + R"(, "effects": )" + effects +
         R"(, "time": {"duration": 1, "fps": 30})" + extra + "}";
}

Scene make_scene(const std::string& effects, const std::string& fluid, const std::string& container,
                 const std::string& material, const std::string& extra) {
  return parse_scene(scene_json(effects, fluid, container, material, extra), "test.json");
}

} // namespace tait::sim::testing

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tait/sim/solver.h"

namespace tait::sim::testing {

namespace {

// Fraction of the settling time at the end over which the pressure profile is averaged: a
// settled WCSPH tank keeps a slow sloshing mode (period 2 pi / sqrt(g k tanh(k h)), k = pi/L:
// 0.9 s in a 0.6 m tank, 0.6 s in a 0.3 m one) whose snapshot tilts the fitted profile by
// up to ~13% (measured on the shipped tank: +13.5% at 2.0 s, -1.8% at 3.5 s); the average
// over at least one period is the hydrostatic state.
constexpr double kAverageFraction = 0.4;

struct ProfileFit {
  double bottom_pressure = 0, expected_bottom = 0, signed_error = 0;
  double floor_pressure = 0, expected_floor = 0, slope = 0, surface = 0;
};

// Least-squares p(y) over the particles away from the walls (more than 2H from the side
// walls, above the two lowest layers, below the top two), extrapolated to the floor.
ProfileFit fit_profile(const Solver& solver, const Scene& scene) {
  const double s = scene.particle_spacing, H = solver.support_radius();
  const double rho0 = scene.material.rest_density, g = -scene.gravity[1];
  const std::vector<Vec3> x = solver.positions();
  const std::vector<double> p = solver.pressures(), rho = solver.densities();
  double y_min = 1e300, y_max = -1e300;
  for (const Vec3& q : x)
    y_min = std::min(y_min, q[1]), y_max = std::max(y_max, q[1]);
  double top_sum = 0, bottom_y = 0, bottom_p = 0, signed_error = 0;
  std::size_t top_n = 0, bottom_n = 0, interior_n = 0;
  double sy = 0, sp = 0, syy = 0, syp = 0;
  std::size_t fit_n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const bool away =
        x[i][0] - scene.container_min[0] > 2 * H && scene.container_max[0] - x[i][0] > 2 * H &&
        x[i][2] - scene.container_min[2] > 2 * H && scene.container_max[2] - x[i][2] > 2 * H;
    if (x[i][1] > y_max - 0.5 * s) top_sum += x[i][1], ++top_n;
    if (away && x[i][1] < y_min + 0.5 * s) bottom_y += x[i][1], bottom_p += p[i], ++bottom_n;
    if (x[i][1] < y_max - 2.5 * s) signed_error += rho[i] / rho0 - 1, ++interior_n;
    if (away && x[i][1] < y_max - 2.5 * s && x[i][1] > y_min + 1.5 * s) {
      sy += x[i][1], sp += p[i], syy += x[i][1] * x[i][1], syp += x[i][1] * p[i];
      ++fit_n;
    }
  }
  ProfileFit f;
  f.surface = top_sum / double(std::max<std::size_t>(top_n, 1)) + 0.5 * s;
  bottom_y /= double(std::max<std::size_t>(bottom_n, 1));
  f.bottom_pressure = bottom_p / double(std::max<std::size_t>(bottom_n, 1));
  f.expected_bottom = rho0 * g * (f.surface - bottom_y);
  f.signed_error = signed_error / double(std::max<std::size_t>(interior_n, 1));
  const double floor_y = scene.container_min[1];
  const double n = double(fit_n);
  f.slope = (n * syp - sy * sp) / (n * syy - sy * sy);
  const double intercept = (sp - f.slope * sy) / n;
  f.floor_pressure = intercept + f.slope * floor_y;
  f.expected_floor = rho0 * g * (f.surface - floor_y);
  return f;
}

} // namespace

HydrostaticFigures measure_hydrostatic(const Scene& scene, double settle) {
  Solver solver(scene);
  HydrostaticFigures f;
  f.particles = solver.fluid_count();
  const int samples = 20;
  const int first_averaged = samples - static_cast<int>(kAverageFraction * samples) + 1;
  ProfileFit mean;
  int averaged = 0;
  double snapshot_ratio = 0;
  for (int k = 1; k <= samples; ++k) {
    solver.advance_to(settle * k / samples);
    const double ke = solver.stats().kinetic_energy;
    f.ke_peak = std::max(f.ke_peak, ke);
    if (k == samples / 2) f.ke_mid = ke;
    if (k >= first_averaged) {
      const ProfileFit p = fit_profile(solver, scene);
      mean.bottom_pressure += p.bottom_pressure, mean.expected_bottom += p.expected_bottom;
      mean.signed_error += p.signed_error, mean.floor_pressure += p.floor_pressure;
      mean.expected_floor += p.expected_floor, mean.slope += p.slope, mean.surface += p.surface;
      ++averaged;
      if (k == samples) snapshot_ratio = p.floor_pressure / p.expected_floor;
    }
  }
  const double inv = 1.0 / averaged;
  const StateStats st = solver.stats();
  f.ke_end = st.kinetic_energy;
  f.density_error_mean = st.density_error_mean;
  f.escaped = st.escaped;
  f.wall_clamps = solver.counters().wall_clamps;
  f.steps = solver.steps();
  f.bottom_pressure = mean.bottom_pressure * inv;
  f.expected_bottom = mean.expected_bottom * inv;
  f.signed_density_error = mean.signed_error * inv;
  f.floor_pressure = mean.floor_pressure * inv;
  f.expected_floor = mean.expected_floor * inv;
  f.pressure_slope = mean.slope * inv;
  const double rho0 = scene.material.rest_density, g = -scene.gravity[1];
  std::printf("[ hydrostatic ] %zu particles, %llu steps: density error mean %.4f%% (signed "
              "interior %.4f%%); averaged over the last %.2f s (%d samples): bottom layer p = "
              "%.1f Pa vs rho0 g d = %.1f Pa (%.2f%%); fit at floor %.1f Pa vs rho0 g H = %.1f "
              "Pa (%.2f%%; last snapshot alone %.2f%%); fitted dp/dy %.1f Pa/m vs -rho0 g = "
              "%.1f; surface at %.4f m; KE peak %.3g mid %.3g end %.3g J; escaped %zu, wall "
              "clamps %llu\n",
              f.particles, (unsigned long long)f.steps, 100 * f.density_error_mean,
              100 * f.signed_density_error, settle * (samples - first_averaged) / samples, averaged,
              f.bottom_pressure, f.expected_bottom,
              100 * (f.bottom_pressure / f.expected_bottom - 1), f.floor_pressure, f.expected_floor,
              100 * (f.floor_pressure / f.expected_floor - 1), 100 * (snapshot_ratio - 1),
              f.pressure_slope, -rho0 * g, mean.surface * inv, f.ke_peak, f.ke_mid, f.ke_end,
              f.escaped, (unsigned long long)f.wall_clamps);
  return f;
}

} // namespace tait::sim::testing
