// A flat impact against pressure-impulse theory (pressure_impulse.h): a block of liquid that
// hits a wall face-on gives up at least the theory's share I / (M V) of its momentum towards the
// wall, and of its mechanical energy, however the flow goes on. The wall pushes only outwards,
// so the momentum towards it cannot come back; an incompressible impact turns V I / 2 of the
// kinetic energy into pressure waves at once (Kelvin), and the later impacts of its sheets
// only take more. The case is the shipped `impact_into_wall` (a 0.2 m block on the floor at
// 20 m/s), until 30 ms (its front meets the wall at 13.6 ms).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "hard_sim_support.h"
#include "pressure_impulse.h"

namespace tait::sim::hard {
namespace {

TEST(PressureImpulse, SeriesMeetsItsLimits) {
  // A thin slab stops whole, as a one-dimensional column does (its impulse is rho V L over the
  // face); the series sums to that within its truncation (terms to 1/400^2).
  EXPECT_NEAR(impulse_share(0.001, 10.0, 10.0, false), 1.0, 0.01);
  // A floor confines the flow, so the impact takes more of the momentum than in free flight;
  // a longer block gives up a smaller share (the far end hardly feels the wall).
  const double free_cube = impulse_share(0.2, 0.2, 0.2, false);
  const double cube_on_floor = impulse_share(0.2, 0.2, 0.2, true);
  EXPECT_GT(cube_on_floor, free_cube);
  EXPECT_LT(impulse_share(0.4, 0.2, 0.2, true), cube_on_floor);
  EXPECT_GT(free_cube, 0.1);
  EXPECT_LT(cube_on_floor, 0.5);
}

/// The pressure solvers the oracle holds for. WCSPH is run with Monaghan's artificial
/// viscosity (alpha = 0.1, the usual value for impacts): without it its pressure waves give the
/// impact's energy back to the flow (99% of the mechanical energy kept at 30 ms, measured;
/// docs/accuracy.md, "Violent impacts").
const char* const kImpactSolvers[] = {"dfsph", "wcsph_artificial_viscosity"};

class FlatImpact : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Solvers, FlatImpact, ::testing::ValuesIn(kImpactSolvers));

TEST_P(FlatImpact, GivesUpAtLeastThePressureImpulseShare) {
  const std::string variant = GetParam();
  const std::string solver = variant == "dfsph" ? "dfsph" : "wcsph";
  nlohmann::json doc = nlohmann::json::parse(for_solver(shipped_scene("impact_into_wall"), solver));
  doc["time"]["duration"] = 0.03;
  doc["time"]["fps"] = 200;
  if (variant == "wcsph_artificial_viscosity") {
    doc["effects"].push_back("artificial_viscosity");
    doc["material"]["artificial_viscosity"] = 0.1;
  }
  const Scene scene = parse_scene(doc.dump(), "flat_impact.json");
  const RunResult result = run_simulation(scene, RunSettings{});
  const auto& frames = result.frames;
  ASSERT_EQ(frames.size(), 7u);

  // The block as the scene seeds it: 0.2 m along x (towards the wall), 0.2 m high on the floor,
  // 0.2 m wide, at 20 m/s.
  const double share = impulse_share(0.2, 0.2, 0.2, true);
  const StateStats& start = frames.front().stats;
  const double momentum0 = start.momentum[0];
  const double energy0 = start.kinetic_energy + start.potential_energy;
  ASSERT_GT(momentum0, 0.0);
  for (const FrameRecord& r : frames) {
    if (r.time < 0.02 - 1e-9) continue; // the impact is 13.6-17 ms; look from 20 ms on
    const double energy = r.stats.kinetic_energy + r.stats.potential_energy;
    std::printf("[ flat impact ] %s at %.0f ms: momentum towards the wall %.3f of the start, "
                "mechanical energy %.3f; theory at most %.3f for both\n",
                variant.c_str(), 1000 * r.time, r.stats.momentum[0] / momentum0, energy / energy0,
                1 - share);
    EXPECT_LE(r.stats.momentum[0], (1 - share) * momentum0) << r.time;
    // Kelvin: the energy lost is V I / 2 = share x the kinetic energy of the block's motion.
    EXPECT_LE(energy, energy0 - share * start.kinetic_energy) << r.time;
  }
}

} // namespace
} // namespace tait::sim::hard
