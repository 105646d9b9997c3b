// Hard cases for the solver that take minutes (ctest label `slow`): the deep column.
#include <gtest/gtest.h>

#include "hard_sim_support.h"

namespace tait::sim::hard {
namespace {

/// The slow cases with each pressure solver (kSolvers).
class HardCasesSlow : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Solvers, HardCasesSlow, ::testing::ValuesIn(kSolvers));

TEST_P(HardCasesSlow, DeepColumnStandsForTenSeconds) {
  // A 2 m column (spacing 5 cm, 624 particles) standing in a closed tank for 10 s.
  const Figures f = run(GetParam(), "deep_column",
                        scene(R"({"min": [0, 0, 0], "max": [0.3, 2.2, 0.3]})", 0.05,
                              R"([{"box": {"min": [0, 0, 0], "max": [0.3, 2.0, 0.3]}}])",
                              R"({"rest_density": 1000, "viscosity": 1.0})", 10.0, 5));
  expect_stable(f);
  EXPECT_LT(f.ke_end, 0.1 * f.ke_first_half_max); // kinetic energy decays
  // No drift: the centre of mass (potential energy / (M g)) settles within the first seconds
  // and then stays put.
  const auto& frames = f.result.frames;
  const double weight = double(f.particles) * f.result.particle_mass * 9.81;
  const double y0 = frames.front().stats.potential_energy / weight;
  const double y_mid = frames[frames.size() / 2].stats.potential_energy / weight;
  const double y_end = frames.back().stats.potential_energy / weight;
  std::printf("[ hard case ] deep column: centre of mass %.4f m at start, %.4f m at 5 s, %.4f m "
              "at 10 s\n",
              y0, y_mid, y_end);
  EXPECT_NEAR(y_end, y0, 0.05);     // settles by less than one spacing
  EXPECT_NEAR(y_end, y_mid, 0.005); // and does not creep afterwards
}

} // namespace
} // namespace tait::sim::hard
