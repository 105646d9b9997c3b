#include "test_helpers.h"

namespace tait::sim::testing {

std::string scene_json(const std::string& effects, const std::string& fluid,
                       const std::string& container, const std::string& material,
                       const std::string& extra) {
  return R"({"name": "test", "particle_spacing": 0.02, "container": )" + container +
         R"(, "fluid": )" + fluid + R"(, "material": )" + material + R"(, "effects": )" +
         effects + R"(, "time": {"duration": 1, "fps": 30})" + extra + "}";
}

Scene make_scene(const std::string& effects, const std::string& fluid,
                 const std::string& container, const std::string& material,
                 const std::string& extra) {
  return parse_scene(scene_json(effects, fluid, container, material, extra), "test.json");
}

} // namespace tait::sim::testing

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "tait/sim/solver.h"

namespace tait::sim::testing {

HydrostaticFigures measure_hydrostatic(const Scene& scene, double settle) {
  Solver solver(scene);
  HydrostaticFigures f;
  f.particles = solver.fluid_count();
  const int samples = 20;
  for (int k = 1; k <= samples; ++k) {
    solver.advance_to(settle * k / samples);
    const double ke = solver.stats().kinetic_energy;
    f.ke_peak = std::max(f.ke_peak, ke);
    if (k == samples / 2) f.ke_mid = ke;
  }
  const StateStats st = solver.stats();
  f.ke_end = st.kinetic_energy;
  f.density_error_mean = st.density_error_mean;
  f.escaped = st.escaped;
  f.wall_clamps = solver.counters().wall_clamps;
  f.steps = solver.steps();

  const double s = scene.particle_spacing, H = solver.support_radius();
  const double rho0 = scene.material.rest_density, g = -scene.gravity[1];
  const std::vector<Vec3> x = solver.positions();
  const std::vector<double> p = solver.pressures(), rho = solver.densities();
  double y_min = 1e300, y_max = -1e300;
  for (const Vec3& q : x) y_min = std::min(y_min, q[1]), y_max = std::max(y_max, q[1]);
  // Layers by height: the bottom layer within s/2 of the lowest particle, the top likewise.
  double top_sum = 0, bottom_y = 0, bottom_p = 0;
  std::size_t top_n = 0, bottom_n = 0, interior_n = 0;
  double signed_error = 0;
  // least squares p = a + b y over the interior (away from the side walls, below the top)
  double sy = 0, sp = 0, syy = 0, syp = 0;
  std::size_t fit_n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const bool away = x[i][0] - scene.container_min[0] > 2 * H &&
                      scene.container_max[0] - x[i][0] > 2 * H &&
                      x[i][2] - scene.container_min[2] > 2 * H &&
                      scene.container_max[2] - x[i][2] > 2 * H;
    if (x[i][1] > y_max - 0.5 * s) top_sum += x[i][1], ++top_n;
    if (away && x[i][1] < y_min + 0.5 * s) bottom_y += x[i][1], bottom_p += p[i], ++bottom_n;
    if (x[i][1] < y_max - 2.5 * s) signed_error += rho[i] / rho0 - 1, ++interior_n;
    if (away && x[i][1] < y_max - 2.5 * s && x[i][1] > y_min + 1.5 * s) {
      sy += x[i][1], sp += p[i], syy += x[i][1] * x[i][1], syp += x[i][1] * p[i];
      ++fit_n;
    }
  }
  const double surface = top_sum / std::max<std::size_t>(top_n, 1) + 0.5 * s;
  bottom_y /= std::max<std::size_t>(bottom_n, 1);
  f.bottom_pressure = bottom_p / std::max<std::size_t>(bottom_n, 1);
  f.expected_bottom = rho0 * g * (surface - bottom_y);
  f.signed_density_error = signed_error / std::max<std::size_t>(interior_n, 1);
  const double floor_y = scene.container_min[1];
  const double n = double(fit_n);
  const double slope = (n * syp - sy * sp) / (n * syy - sy * sy);
  const double intercept = (sp - slope * sy) / n;
  f.floor_pressure = intercept + slope * floor_y;
  f.pressure_slope = slope;
  f.expected_floor = rho0 * g * (surface - floor_y);
  std::printf("[ hydrostatic ] %zu particles, %llu steps: density error mean %.4f%% (signed "
              "interior %.4f%%); bottom layer p = %.1f Pa vs rho0 g d = %.1f Pa (%.2f%%); fit at "
              "floor %.1f Pa vs rho0 g H = %.1f Pa (%.2f%%); KE peak %.3g mid %.3g end %.3g J; "
              "escaped %zu, wall clamps %llu; fitted dp/dy %.1f Pa/m vs -rho0 g = %.1f; surface at %.4f m\n",
              f.particles, (unsigned long long)f.steps, 100 * f.density_error_mean,
              100 * f.signed_density_error, f.bottom_pressure, f.expected_bottom,
              100 * (f.bottom_pressure / f.expected_bottom - 1), f.floor_pressure,
              f.expected_floor, 100 * (f.floor_pressure / f.expected_floor - 1), f.ke_peak,
              f.ke_mid, f.ke_end, f.escaped, (unsigned long long)f.wall_clamps, slope, -rho0 * g, surface);
  return f;
}

} // namespace tait::sim::testing
