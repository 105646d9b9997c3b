// Small scenes built in code for the solver tests.
#pragma once

#include <string>

#include "tait/sim/scene.h"

namespace tait::sim::testing {

/// A scene document with the given parts spliced in (JSON fragments).
std::string scene_json(const std::string& effects, const std::string& fluid,
                       const std::string& container = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                       const std::string& material = R"({"rest_density": 1000, "viscosity": 0.05,
                                                          "speed_of_sound": 20})",
                       const std::string& extra = "");

/// parse_scene of scene_json(...).
Scene make_scene(const std::string& effects, const std::string& fluid,
                 const std::string& container = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                 const std::string& material = R"({"rest_density": 1000, "viscosity": 0.05,
                                                    "speed_of_sound": 20})",
                 const std::string& extra = "");

} // namespace tait::sim::testing

namespace tait::sim::testing {

/// What the hydrostatic tank settles to.
struct HydrostaticFigures {
  std::size_t particles = 0;
  double density_error_mean = 0;   ///< mean max(rho/rho0 - 1, 0) at the end
  double signed_density_error = 0; ///< mean rho/rho0 - 1 over particles below the top two layers
  double bottom_pressure = 0;      ///< mean p of the bottom layer away from the side walls, Pa
  double expected_bottom = 0;      ///< rho0 g (surface - y of that layer), Pa
  double floor_pressure = 0;       ///< linear fit of p(y) at the floor, Pa, time-averaged (below)
  double expected_floor = 0;       ///< rho0 g H, H = surface height above the floor, Pa
  double pressure_slope = 0;       ///< fitted dp/dy, Pa/m (hydrostatic: -rho0 g)
  double ke_peak = 0, ke_mid = 0, ke_end = 0; ///< J
  std::size_t escaped = 0;
  std::uint64_t wall_clamps = 0;
  std::uint64_t steps = 0;
};

/// Runs a tank at rest for `settle` seconds and measures it; the pressure figures are averaged
/// over the last 40% of that time (at least one sloshing period; see test_helpers.cpp).
HydrostaticFigures measure_hydrostatic(const Scene& scene, double settle);

} // namespace tait::sim::testing
