// Hydrostatic tank, slow variant: the shipped data/scenes/hydrostatic_tank.json, settled.
#include <gtest/gtest.h>

#include <string>

#include "test_helpers.h"

using namespace tait::sim;
using namespace tait::sim::testing;

TEST(HydrostaticSlow, ShippedTankSettles) {
  const Scene scene =
      load_scene(std::string(TAIT_SOURCE_DIR) + "/data/scenes/hydrostatic_tank.json");
  const HydrostaticFigures f = measure_hydrostatic(scene, scene.time.duration);
  EXPECT_LT(f.density_error_mean, 0.01);
  EXPECT_NEAR(f.floor_pressure / f.expected_floor, 1.0, 0.05); // see test_hydrostatic.cpp
  EXPECT_LT(f.ke_end, 0.05 * f.ke_peak);
  EXPECT_LT(f.ke_end, f.ke_mid);
  EXPECT_EQ(f.escaped, 0u);
  EXPECT_EQ(f.wall_clamps, 0u);
}
