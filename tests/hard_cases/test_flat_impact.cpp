// A flat impact against pressure-impulse theory (pressure_impulse.h): a block of liquid that
// hits a wall face-on gives up at once the theory's share I / (M V) of its momentum towards the
// wall and, in the incompressible limit, the same share of its kinetic energy (Kelvin); the
// block pressing on behind and the later impacts of its sheets only take more (fixed walls do no
// work; gravity is counted in the potential energy). The case is the shipped
// `impact_into_wall` (a 0.2 m block on the floor at 20 m/s), to 25 ms: its front meets the wall
// at 13.6 ms and has crossed the boundary's support (two spacings) by about 16 ms, when the
// impulsive phase is over; its jets reach the far wall, whose push would return momentum
// towards the impact wall, after about 27 ms.
//
// The energy check asks for the incompressible limit. A weakly compressible fluid without
// dissipation conserves its energy, kinetic plus compression: its pressure waves carry the
// impact's share and give it back to the flow (WCSPH without artificial viscosity keeps 99.6%
// of the mechanical energy here, measured), where the liquid it stands for loses it.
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
/// viscosity (alpha = 0.1, the usual value for impacts), which dissipates the energy its
/// pressure waves carry (see the file comment; docs/accuracy.md, "Violent impacts").
const char* const kImpactSolvers[] = {"dfsph", "wcsph_artificial_viscosity"};

class FlatImpact : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Solvers, FlatImpact, ::testing::ValuesIn(kImpactSolvers));

TEST_P(FlatImpact, GivesUpAtLeastThePressureImpulseShare) {
  const std::string variant = GetParam();
  const std::string solver = variant == "dfsph" ? "dfsph" : "wcsph";
  nlohmann::json doc = nlohmann::json::parse(shipped_scene("impact_into_wall"));
  doc["time"]["duration"] = 0.025;
  doc["time"]["fps"] = 1000;
  if (variant == "wcsph_artificial_viscosity") {
    doc["effects"].push_back("artificial_viscosity");
    doc["material"]["artificial_viscosity"] = 0.1;
  }
  const Figures f = run(solver, "flat_impact", doc.dump());
  const auto& frames = f.result.frames;
  ASSERT_EQ(frames.size(), 26u);

  // The block as the scene seeds it: 0.2 m along x (towards the wall), 0.2 m high on the floor,
  // 0.2 m wide, at 20 m/s.
  const double share = impulse_share(0.2, 0.2, 0.2, true);
  const StateStats& start = frames.front().stats;
  const double momentum0 = start.momentum[0];
  const double energy0 = start.kinetic_energy + start.potential_energy;
  ASSERT_GT(momentum0, 0.0);
  // Kelvin: the energy lost is V I / 2 = share x the kinetic energy of the block's motion.
  const double energy_bound = energy0 - share * start.kinetic_energy;
  for (const FrameRecord& r : frames) {
    if (r.time < 0.016 - 1e-9) continue; // from the end of the impulsive phase on
    const double energy = r.stats.kinetic_energy + r.stats.potential_energy;
    std::printf("[ flat impact ] %s at %.0f ms: momentum towards the wall %.3f of the start "
                "(theory: at most %.3f), mechanical energy %.3f (at most %.3f)\n",
                variant.c_str(), 1000 * r.time, r.stats.momentum[0] / momentum0, 1 - share,
                energy / energy0, energy_bound / energy0);
    EXPECT_LE(r.stats.momentum[0], (1 - share) * momentum0) << r.time;
    EXPECT_LE(energy, energy_bound) << r.time;
  }
}

} // namespace
} // namespace tait::sim::hard
