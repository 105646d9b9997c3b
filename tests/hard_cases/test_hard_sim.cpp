// Hard cases for the solver (issue "hard cases stay numerically stable"): each scene must run
// to its end with no NaN or Inf (the solver throws RunError if one appears), no particle
// through a wall (escaped = 0; the wall clamps of the last line of defence are reported),
// compression within 30% of rest density, and the time step not pinned at its floor. The
// figures each case reached are printed as one "[ hard case ]" line (the run.json figures:
// largest density error, smallest time step, particles lost).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hard_sim_support.h"
#include "tait/cache/frame.h"

namespace tait::sim::hard {
namespace {

/// Every case with each pressure solver (kSolvers).
class HardCases : public ::testing::TestWithParam<const char*> {
protected:
  static bool is_dfsph() { return std::string(GetParam()) == "dfsph"; }
};
INSTANTIATE_TEST_SUITE_P(Solvers, HardCases, ::testing::ValuesIn(kSolvers));

TEST_P(HardCases, BlocksCollidingHeadOnAtFiveMetresPerSecond) {
  const Figures f = run(GetParam(), "head_on", shipped_scene("impact_head_on"));
  expect_stable(f);
  // Held by DFSPH at this spacing and CFL number (23.2 m/s measured; 19.7 before its step bound
  // was kept from shrinking a step by more than half, 30.8 before its warm start was gated);
  // WCSPH peaks at 25.1 m/s between frames, 7% above the bound. Neither holds it at
  // finer spacings or (DFSPH) smaller steps: docs/accuracy.md, "Violent impacts".
  check_impact(f, 5.0, 0.4, is_dfsph());
}

TEST_P(HardCases, BlockThrownIntoAWallAtTwentyMetresPerSecond) {
  const Figures f = run(GetParam(), "into_wall", shipped_scene("impact_into_wall"));
  expect_stable(f);
  // Not held by either solver (measured 80 m/s with DFSPH, 123 with WCSPH, against 69.4): the
  // sheet the impact spreads along the wall at 2.5-2.8x the impact speed runs into the tank's
  // side walls and turns back along them as a wall jet. The fluid above the bound keeps its share
  // of the mass as the spacing refines (a resolved jet, not a few squeezed particles) and its
  // speed rises with refinement and, with DFSPH, with smaller steps: docs/accuracy.md,
  // "Violent impacts", and the study's impacts sweep.
  check_impact(f, 20.0, 0.5, false);
  if (is_dfsph()) {
    // What the drift adds to the constant-density solve's prediction is bounded by the step
    // (prediction_step_limit, 2% at the default tolerance): 10.3% between frames without that
    // bound, 4.6% with it (its 2% target plus the solve's 1% and a step's overshoot).
    EXPECT_LT(f.peak_density_error, 0.05);
  }
}

TEST_P(HardCases, BlockThrownIntoACornerAtThirtyMetresPerSecond) {
  // The issue's case: a block thrown at 30 m/s into a corner of a closed tank (towards the
  // corner where the floor meets two walls), default material, water's viscosity.
  const Figures f = run(GetParam(), "into_corner", shipped_scene("impact_into_corner"));
  expect_stable(f);
  // Not held by either solver (116 m/s with DFSPH, 160 with WCSPH, against 99.4), nor with
  // artificial viscosity up to alpha = 1: the block meets the floor and a wall at once and its
  // corner particle is squeezed out along the stopped edge. Pressure-impulse theory gives the
  // continuum 65 m/s at that site the instant after the impact at this spacing, and more than
  // the bound at 2.5 mm (docs/accuracy.md, "Violent impacts"; scripts/study/pressure_impulse.py).
  check_impact(f, 30.0, 0.5, false);
}

TEST(HardCasesWcsph, WarnsOnceWhenTheFlowOutrunsItsSpeedOfSound) {
  // The 20 m/s block into a wall with max_speed 25 m/s: its sheets reach 50 m/s and compress the
  // fluid far beyond eta = 1% (31% measured). One warning names the step and the remedy; the
  // column collapsing in the zero-viscosity case (same eta; 12% between frames as it hits the far
  // wall) stays below 20 x eta and gets none.
  auto warnings_of = [](const std::string& json, double until) {
    Solver solver(parse_scene(json, "warn.json"));
    std::vector<std::string> warnings;
    solver.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
    solver.advance_to(until);
    return warnings;
  };
  const auto impact = warnings_of(
      scene(R"({"min": [0, 0, 0], "max": [0.8, 0.5, 0.3]})", 0.02,
            R"([{"box": {"min": [0.3, 0.0, 0.05], "max": [0.5, 0.2, 0.25]},
                 "velocity": [20, 0, 0]}])",
            R"({"rest_density": 1000, "viscosity": 0.01, "max_speed": 25, "density_error": 0.01})",
            0.05),
      0.05);
  ASSERT_EQ(impact.size(), 1u);
  EXPECT_NE(impact[0].find("compressed by"), std::string::npos) << impact[0];
  EXPECT_NE(impact[0].find("material.max_speed"), std::string::npos) << impact[0];
  const auto calm = warnings_of(scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.3]})", 0.02,
                                      R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.3]}}])",
                                      R"({"rest_density": 1000, "viscosity": 0.01})", 0.5),
                                0.5);
  EXPECT_TRUE(calm.empty()) << calm.front();
}

TEST_P(HardCases, ALoneParticleLeavesAWallNoFasterThanItCame) {
  // A rigid wall does no work: a particle alone (no fluid neighbours, so its density is its own
  // kernel's and the walls') thrown at 24 m/s at a wall, at an edge and at a corner of the tank
  // must come back no faster (within 1% for the integration). Before DFSPH's warm starts were
  // gated and held to the last step's impulse, it came back at 30 m/s from a wall and at
  // 136 m/s from an edge (measured).
  const std::string json =
      for_solver(scene(R"({"min": [0, 0, 0], "max": [1, 1, 1]})", 0.02,
                       R"([{"box": {"min": [0.4, 0.4, 0.4], "max": [0.41, 0.41, 0.41]}}])",
                       R"({"rest_density": 1000, "max_speed": 25, "density_error": 0.01})", 0.1, 20,
                       R"(["pressure", "walls"])", R"(, "gravity": [0, 0, 0])"),
                 GetParam());
  const Scene s = parse_scene(json, "alone.json");
  const double speed = 24.0;
  const Vec3 directions[] = {
      {1, 0, 0}, {0.94, 0.342, 0}, {0.7071, 0.7071, 0}, {0.5774, 0.5774, 0.5774}};
  for (const Vec3& d : directions) {
    Solver solver(s);
    ASSERT_EQ(solver.fluid_count(), 1u);
    solver.set_particles({{0.5, 0.5, 0.5}}, {{speed * d[0], speed * d[1], speed * d[2]}});
    // Time to reach the walls (0.5 m away along each axis it moves on) and leave them.
    double nearest = 1.0; // closest approach to the x = 1 wall, m
    for (int k = 1; k <= 50; ++k) {
      solver.advance_to(0.001 * k);
      nearest = std::min(nearest, 1.0 - solver.positions()[0][0]);
    }
    const Vec3 v = solver.velocities()[0];
    const double out = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    std::printf("[ hard case ] alone into a wall (%s), direction (%.2f %.2f %.2f): in %.2f m/s, "
                "out %.2f m/s\n",
                GetParam(), d[0], d[1], d[2], speed, out);
    EXPECT_LE(out, 1.01 * speed) << d[0] << " " << d[1] << " " << d[2];
    EXPECT_LT(nearest, 0.05) << "it reached the wall";
  }
}

TEST_P(HardCases, DropFromThreeMetresIntoAShallowPool) {
  const Figures f = run(GetParam(), "drop_3m",
                        scene(R"({"min": [0, 0, 0], "max": [0.6, 3.4, 0.6]})", 0.025,
                              R"([{"box": {"min": [0, 0, 0], "max": [0.6, 0.1, 0.6]}},
                           {"sphere": {"center": [0.3, 3.2, 0.3], "radius": 0.1}}])",
                              kWater, 1.0, 10));
  expect_stable(f);
  EXPECT_GT(f.max_speed, 7.0); // it did fall ~3 m (free fall gives 7.7 m/s)
}

TEST_P(HardCases, ZeroViscosity) {
  const Figures f =
      run(GetParam(), "inviscid",
          scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.3]})", 0.02,
                R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.3]}}])",
                R"({"rest_density": 1000})", 0.5, 20, R"(["gravity", "pressure", "walls"])"));
  expect_stable(f);
  EXPECT_EQ(f.result.counters.evaluations[effect_index(Effect::viscosity)], 0u);
}

TEST_P(HardCases, VeryHighViscosityIsHeldByTheViscousStepLimit) {
  // mu = 500 Pa s (thicker than honey): the viscous limit 0.125 h^2 rho0 / mu = 1e-4 s is then
  // below the CFL limit (~3e-4 s) and binds.
  const Figures f = run(GetParam(), "honey",
                        scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.3]})", 0.02,
                              R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.3]}}])",
                              R"({"rest_density": 1000, "viscosity": 500})", 0.3));
  expect_stable(f);
  std::size_t viscous_frames = 0;
  for (const FrameRecord& r : f.result.frames)
    viscous_frames += r.dt_limit == "viscous";
  EXPECT_GT(viscous_frames, f.result.frames.size() / 2);
}

TEST_P(HardCases, VeryStiffFluid) {
  const Figures f = run(GetParam(), "stiff",
                        scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.3]})", 0.025,
                              R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.3]}}])",
                              R"({"rest_density": 1000, "viscosity": 0.01,
                                           "density_error": 0.001})",
                              0.3));
  expect_stable(f);
  // Stiff means little compression: WCSPH's eta = 0.1% holds every particle within 2%. DFSPH
  // (which drops the stiffness keys and runs at its 0.1% default) bounds the compression it
  // predicts, linear in dt; after the drift the splash against the far wall reaches 6.9% at the
  // default CFL 0.4 (0.7% at 0.2), measured, so its figure is printed and only the 30% band of
  // every case is asserted for it.
  if (std::string(GetParam()) == "wcsph") {
    EXPECT_LT(f.density_error_max, 0.02);
  }
}

TEST_P(HardCases, VerySoftFluid) {
  const Figures f = run(GetParam(), "soft",
                        scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.3]})", 0.02,
                              R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.3]}}])",
                              R"({"rest_density": 1000, "viscosity": 0.01,
                                          "density_error": 0.05})",
                              0.8));
  expect_stable(f);
}

// Fluid put by hand where sampling never puts it: `on_walls` moves 20 particles onto the floor
// plane and 20 onto the x = 0 wall plane (blocks touching the faces start one wall gap inside
// them, docs/scene-format.md); otherwise 20 particles are put on top of one another. Either
// start overlaps (those particles begin at 2.3x to 2.9x rest density, 20x before the pile is
// spread): left alone, the blast threw the fluid about at 24 m/s and the largest density error
// swung between 17% and 36% for the whole first second. The solver's start-up relaxation
// (relax_overlaps) first moves the overlapping particles apart; the cases must then hold the
// 30% band at every frame, stay finite, keep every particle inside and settle the bulk.
struct Placed {
  double largest = 0;  // largest single-particle density error over the run
  double mean_end = 0; // mean compression at the end
  std::uint64_t relaxation_steps = 0;
};
Placed run_placed(const std::string& pressure_solver, bool on_walls,
                  const std::string& case_label) {
  const std::string label = case_label + " (" + pressure_solver + ")";
  const Scene s = parse_scene(
      for_solver(scene(R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", 0.02,
                       R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])", kWater, 1.0),
                 pressure_solver),
      "placed.json");
  Solver solver(s);
  std::vector<Vec3> x = solver.positions(), v(x.size(), Vec3{0, 0, 0});
  if (on_walls) {
    for (std::size_t i = 0; i < 20; ++i)
      x[i] = {x[i][0], 0.0, x[i][2]}; // on the floor
    for (std::size_t i = 20; i < 40; ++i)
      x[i] = {0.0, x[i][1], x[i][2]}; // on x = 0
  } else {
    for (std::size_t i = 40; i < 60; ++i)
      x[i] = x[100]; // 20 duplicates of particle 100
  }
  solver.set_particles(x, v);
  Placed result;
  for (int k = 1; k <= 50; ++k) {
    solver.advance_to(0.02 * k); // throws RunError on any NaN or Inf
    const StateStats st = solver.stats();
    result.largest = std::max(result.largest, st.density_error_max);
    EXPECT_EQ(st.escaped, 0u) << "t = " << st.time;
  }
  const StateStats st = solver.stats();
  result.mean_end = st.density_error_mean;
  result.relaxation_steps = solver.counters().relaxation_steps;
  std::printf("[ hard case ] %s: %llu start-up relaxation steps, largest density error %.1f%% "
              "over 1 s, %.1f%% at 1 s, mean compression at 1 s %.2f%%; wall clamps %llu\n",
              label.c_str(), (unsigned long long)result.relaxation_steps, 100 * result.largest,
              100 * st.density_error_max, 100 * result.mean_end,
              (unsigned long long)solver.counters().wall_clamps);
  for (const Vec3& p : solver.positions())
    for (double c : p)
      EXPECT_TRUE(std::isfinite(c));
  return result;
}

// The bulk of a placed case back at the compression the scene's eta asks for (1%) at the end.
constexpr double kPlacedMeanEnd = 0.01;
// The relaxation must have run, and stopped well before its step cap (2000).
constexpr std::uint64_t kPlacedRelaxationStepsMax = 1000;

// What both placed cases must do: the 30% band at every frame, the bulk settled at the end, and
// a start-up relaxation that ran and finished well inside its cap.
void expect_placed_case_settles(const Placed& p) {
  EXPECT_LT(p.largest, kMaxCompression);
  EXPECT_LT(p.mean_end, kPlacedMeanEnd);
  EXPECT_GT(p.relaxation_steps, 0u);
  EXPECT_LT(p.relaxation_steps, kPlacedRelaxationStepsMax);
}

TEST_P(HardCases, ParticlesStartingExactlyOnTheWalls) {
  const Placed p = run_placed(GetParam(), true, "particles on the walls");
  expect_placed_case_settles(p);
}

TEST_P(HardCases, CoincidentParticlesSeparate) {
  // Twenty coincident particles would start at ~20x rest density and never separate; the
  // solver spreads them at start-up (separate_coincident) and they relax.
  const Placed p = run_placed(GetParam(), false, "coincident particles");
  expect_placed_case_settles(p);
}

TEST_P(HardCases, AParticleAloneInSpace) {
  const Figures f =
      run(GetParam(), "alone",
          scene(R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", 0.02,
                R"([{"sphere": {"center": [0.2, 0.3, 0.2], "radius": 0.005}}])", kWater, 0.5));
  EXPECT_EQ(f.particles, 1u);
  expect_stable(f);
  // It falls freely onto the floor and stays in the box. WCSPH's soft contact lets it reach the
  // frame after it touches the floor's boundary particles still moving (2.35 m/s measured).
  // DFSPH stops it at the contact, so its fastest frame is the last one before (t = 0.2 s, 0.19 m
  // fallen), where free fall gives g t = 1.962 m/s (1.962 measured).
  if (std::string(GetParam()) == "wcsph") {
    EXPECT_GT(f.max_speed, 2.0);
  } else {
    EXPECT_GT(f.max_speed, 0.99 * 9.81 * 0.2);
  }
}

// Openings (container.open): fluid leaving the tank through an open face is counted, removed a
// support radius beyond it, and reported in run.json; the rest stays in the closed walls, the
// cache frames hold exactly the particles present (ids ascending, with gaps), and nothing
// turns NaN however many leave.
struct Outflow {
  RunResult result;
  std::size_t sampled = 0;
  double largest_compression = 0;
};

Outflow run_outflow(const std::string& solver, const std::string& case_name,
                    const std::string& json) {
  const std::string name = case_name + "/" + solver;
  const Scene scene = parse_scene(for_solver(json, solver), case_name + ".json");
  Outflow out;
  RunSettings settings;
  settings.on_frame = [&](const cache::ParticleFrame& frame, const FrameRecord& record) {
    // The frame holds the particles present, in ascending id order, all finite.
    EXPECT_EQ(frame.size(), record.stats.particles) << "frame " << record.frame;
    for (std::size_t k = 1; k < frame.size(); ++k)
      ASSERT_LT(frame.id[k - 1], frame.id[k]) << "frame " << record.frame;
    for (std::size_t k = 0; k < frame.size(); ++k)
      for (double c : frame.position[k])
        ASSERT_TRUE(std::isfinite(c)) << "frame " << record.frame << " particle " << frame.id[k];
    if (out.sampled == 0) out.sampled = frame.size(); // frame 0: the sampled count
    // Every particle is either present or counted as removed.
    EXPECT_EQ(record.stats.particles + record.removed, out.sampled) << "frame " << record.frame;
    EXPECT_EQ(record.stats.escaped, 0u) << "frame " << record.frame;
    if (record.stats.particles > 0)
      out.largest_compression = std::max(out.largest_compression, record.stats.density_error_max);
  };
  out.result = run_simulation(scene, settings);
  const nlohmann::json report = run_report(scene, out.result, 1);
  EXPECT_EQ(report.at("particles_removed").get<std::uint64_t>(), out.result.counters.removed);
  EXPECT_EQ(report.at("fluid_particles_at_end").get<std::size_t>() +
                report.at("particles_removed").get<std::size_t>(),
            out.sampled);
  std::printf("[ hard case ] %s: %zu particles sampled, %llu removed through the opening, "
              "%zu left, largest density error %.1f%%, wall clamps %llu\n",
              name.c_str(), out.sampled, (unsigned long long)out.result.counters.removed,
              out.result.frames.back().stats.particles, 100 * out.largest_compression,
              (unsigned long long)out.result.counters.wall_clamps);
  return out;
}

TEST_P(HardCases, FluidLeavingThroughAnOpenSideIsCountedAndRemoved) {
  // A dam break in a tank whose far end (x_max) is open: the surge runs out of it.
  const Outflow o = run_outflow(
      GetParam(), "open_side",
      scene(R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.2], "open": ["x_max"]})", 0.02,
            R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.2]}}])", kWater, 1.0, 20));
  const std::uint64_t removed = o.result.counters.removed;
  EXPECT_GT(removed, o.sampled / 10); // a good part of the column left
  EXPECT_LT(removed, o.sampled);      // and some stayed behind the open end
  EXPECT_LE(o.largest_compression, kMaxCompression);
  // The first frames keep every particle (the surge needs ~0.2 s to reach the open end).
  EXPECT_EQ(o.result.frames[2].removed, 0u);
}

TEST_P(HardCases, FluidDrainingThroughAnOpenFloorLeavesAnEmptyTankWithoutNaN) {
  // The floor is open: the whole block falls out, and the run goes on with no particle.
  const Outflow o = run_outflow(
      GetParam(), "open_floor",
      scene(R"({"min": [0, 0, 0], "max": [0.3, 0.4, 0.3], "open": ["y_min"]})", 0.02,
            R"([{"box": {"min": [0.05, 0.1, 0.05], "max": [0.25, 0.3, 0.25]}}])", kWater, 0.6, 20));
  EXPECT_EQ(o.result.counters.removed, o.sampled);
  EXPECT_EQ(o.result.frames.back().stats.particles, 0u);
  EXPECT_EQ(o.result.counters.wall_clamps, 0u); // the side walls never had to clamp
}

} // namespace
} // namespace tait::sim::hard
