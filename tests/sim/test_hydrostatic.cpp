// Hydrostatic tank (fast variant, ~2.4k particles): water at rest in a closed box settles to
// rest density and the hydrostatic pressure rho0 g depth, and nothing leaves.
#include <gtest/gtest.h>

#include "test_helpers.h"

using namespace tait::sim;
using namespace tait::sim::testing;

TEST(Hydrostatic, SmallTankSettles) {
  const Scene scene =
      make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                 R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]}}])",
                 R"({"min": [0, 0, 0], "max": [0.3, 0.5, 0.3]})",
                 R"({"rest_density": 1000, "viscosity": 1.0, "speed_of_sound": 25})");
  const HydrostaticFigures f = measure_hydrostatic(scene, 1.5);
  EXPECT_LT(f.density_error_mean, 0.01);
  // Pressure at the bottom: the hydrostatic profile p(y) of the particles away from all walls
  // (more than 2H from the side walls, above the two lowest layers), extrapolated to the floor,
  // against rho0 g H. The layer touching the floor itself is reported, not asserted: the
  // single Akinci layer supports it with ~50% extra pressure (0.5% extra density).
  EXPECT_NEAR(f.floor_pressure / f.expected_floor, 1.0, 0.05);
  EXPECT_LT(f.ke_end, 0.05 * f.ke_peak);
  EXPECT_LT(f.ke_end, f.ke_mid);
  EXPECT_EQ(f.escaped, 0u);
  EXPECT_EQ(f.wall_clamps, 0u);
}
