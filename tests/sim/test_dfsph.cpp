// DFSPH (solver.pressure_solver "dfsph") against the same oracles as WCSPH: the hydrostatic
// tank, energy in a dam break, momentum without walls, both kernel sets, determinism across
// thread counts and through a checkpoint, and the scene keys that belong to one solver only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include <tbb/global_control.h>

#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/sim/run.h"
#include "tait/sim/solver.h"

#include "test_helpers.h"

using namespace tait::sim;
using namespace tait::sim::testing;

namespace {

constexpr const char* kWater = R"({"rest_density": 1000, "viscosity": 0.01})";
const std::string kDfsph = R"(, "solver": {"pressure_solver": "dfsph"})";

Scene dfsph_tank(const std::string& kernel = "cubic_spline") {
  return make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                    R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]}}])",
                    R"({"min": [0, 0, 0], "max": [0.3, 0.5, 0.3]})",
                    R"({"rest_density": 1000, "viscosity": 1.0})",
                    R"(, "solver": {"pressure_solver": "dfsph", "kernel": ")" + kernel + "\"}");
}

void print_tank(const char* what, const HydrostaticFigures& f) {
  std::printf("[ dfsph tank %s ] floor pressure %.4g of rho0 g H, bottom layer %.4g, density "
              "error mean %.3g%%, KE end/peak %.3g, steps %llu\n",
              what, f.floor_pressure / f.expected_floor, f.bottom_pressure / f.expected_bottom,
              100 * f.density_error_mean, f.ke_end / f.ke_peak,
              static_cast<unsigned long long>(f.steps));
}

} // namespace

TEST(Dfsph, HydrostaticTankSettlesToRhoGH) {
  // The 2 cm tank of Hydrostatic.SmallTankSettles (15 layers), with its band: the surface there
  // is known to half a spacing (1.8% of H). The 2% of the issue is held at 1 cm by the slow
  // DfsphSlow.HydrostaticTankAtOneCentimetre.
  const Scene scene = dfsph_tank();
  const HydrostaticFigures f = measure_hydrostatic(scene, 1.5);
  print_tank("cubic_spline", f);
  EXPECT_NEAR(f.floor_pressure / f.expected_floor, 1.0, 0.05);
  // Of the density summed after the drift; the solve bounds its linear prediction (see the slow
  // test for the difference).
  EXPECT_LT(f.density_error_mean, 1.05 * scene.solver.density_tolerance);
  EXPECT_LT(f.ke_end, 0.05 * f.ke_peak);
  EXPECT_EQ(f.escaped, 0u);
  EXPECT_EQ(f.wall_clamps, 0u);
}

TEST(Dfsph, HydrostaticTankWithTheMuellerSetStaysAtRest) {
  // Mueller's set (poly6 density, spiky gradient) does not settle as far: the solve predicts the
  // density with the spiky gradient and the next pass sums it with poly6. Measured: floor
  // pressure 13-14% above rho0 g H, kinetic energy holding at 20-35% of its peak (about 0.03 J,
  // 5 cm/s rms). WCSPH with this set in the same tank does not stay at rest at all (its kinetic
  // energy grows to 58 J in 2 s), so the bands here say "bounded", not "hydrostatic".
  const Scene scene = dfsph_tank("muller");
  const HydrostaticFigures f = measure_hydrostatic(scene, 1.5);
  print_tank("muller", f);
  EXPECT_NEAR(f.floor_pressure / f.expected_floor, 1.0, 0.2);
  // Measured 0.102% after the drift against the solve's 0.1% predicted (the same mismatch).
  EXPECT_LT(f.density_error_mean, 1.5 * scene.solver.density_tolerance);
  EXPECT_LT(f.ke_end, 0.5 * f.ke_peak);
  EXPECT_EQ(f.escaped, 0u);
  EXPECT_EQ(f.wall_clamps, 0u);
}

TEST(Dfsph, TakesFlowSpeedStepsAndReportsItsIterations) {
  // The same tank, WCSPH at its default density error against DFSPH: DFSPH's steps follow the
  // flow speed, many times WCSPH's sound-speed steps, and run.json carries its iterations.
  const Scene scene = dfsph_tank();
  RunSettings settings;
  settings.max_frames = 4;
  const RunResult result = run_simulation(scene, settings);
  ASSERT_EQ(result.frames.size(), 4u);
  std::uint64_t steps = 0;
  for (std::size_t f = 1; f < result.frames.size(); ++f) {
    const FrameRecord& r = result.frames[f];
    steps += r.steps;
    EXPECT_GT(r.density_iterations_max, 0u) << f;
    EXPECT_LE(r.solver_density_error, scene.solver.density_tolerance) << f;
    EXPECT_EQ(r.iteration_cap_hits, 0u) << f;
  }
  const nlohmann::json doc = run_report(scene, result, 1);
  EXPECT_EQ(doc["pressure_solver"], "dfsph");
  EXPECT_TRUE(doc["frames"][1].contains("density_iterations_mean"));
  Scene wcsph = make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                           R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]}}])",
                           R"({"min": [0, 0, 0], "max": [0.3, 0.5, 0.3]})",
                           R"({"rest_density": 1000, "viscosity": 1.0})");
  const RunResult w = run_simulation(wcsph, settings);
  std::uint64_t wsteps = 0;
  for (const FrameRecord& r : w.frames)
    wsteps += r.steps;
  std::printf("[ dfsph steps ] %llu DFSPH steps against %llu WCSPH steps for 0.1 s\n",
              static_cast<unsigned long long>(steps), static_cast<unsigned long long>(wsteps));
  EXPECT_LT(3 * steps, wsteps);
}

TEST(Dfsph, MomentumIsConservedWithoutWalls) {
  // Two blocks colliding in free space, no gravity, no walls: the solves' velocity corrections
  // are pairwise antisymmetric (m (K_i + K_j) grad W_ij), so momentum stays at its start.
  for (const std::string kernel : {"cubic_spline", "muller"}) {
    const Scene scene = make_scene(
        R"(["pressure", "viscosity"])",
        R"([{"box": {"min": [0.1, 0.1, 0.1], "max": [0.2, 0.2, 0.2]}, "velocity": [1, 0, 0]},
            {"box": {"min": [0.2, 0.1, 0.1], "max": [0.3, 0.2, 0.2]}, "velocity": [-0.5, 0.2, 0]}])",
        R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", kWater,
        R"(, "gravity": [0, 0, 0], "solver": {"pressure_solver": "dfsph", "kernel": ")" + kernel +
            "\"}");
    Solver solver(scene);
    const StateStats before = solver.stats();
    solver.advance_to(0.05);
    const StateStats after = solver.stats();
    const double scale = solver.particle_mass() * double(solver.fluid_count()) * 1.0;
    for (int a = 0; a < 3; ++a)
      EXPECT_NEAR(after.momentum[a], before.momentum[a], 1e-5 * scale) << kernel << " " << a;
    EXPECT_GT(solver.steps(), 5u) << kernel;
  }
}

TEST(Dfsph, DamBreakGainsNoEnergy) {
  // A column collapsing in a closed tank: kinetic plus potential energy never rises above the
  // start by more than 1% of the potential energy released so far (viscosity and the solves
  // only dissipate), for both kernel sets.
  for (const std::string kernel : {"cubic_spline", "muller"}) {
    const Scene scene =
        make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                   R"([{"box": {"min": [0, 0, 0], "max": [0.15, 0.3, 0.15]}}])",
                   R"({"min": [0, 0, 0], "max": [0.5, 0.4, 0.15]})", kWater,
                   R"(, "solver": {"pressure_solver": "dfsph", "kernel": ")" + kernel + "\"}");
    Solver solver(scene);
    const StateStats start = solver.stats();
    const double e0 = start.kinetic_energy + start.potential_energy;
    double worst = 0, released_max = 0;
    for (int k = 1; k <= 25; ++k) {
      solver.advance_to(0.02 * k);
      const StateStats s = solver.stats();
      const double released = start.potential_energy - s.potential_energy;
      released_max = std::max(released_max, released);
      if (released > 0)
        worst = std::max(worst, (s.kinetic_energy + s.potential_energy - e0) / released);
    }
    std::printf("[ dfsph dam break %s ] largest energy gain %.3g of the potential energy "
                "released (%.3g J at most)\n",
                kernel.c_str(), worst, released_max);
    EXPECT_GT(released_max, 0.1 * start.potential_energy) << kernel; // the column did fall
    EXPECT_LT(worst, 0.01) << kernel;
  }
}

TEST(Dfsph, ABlockStartedAgainstAWallGainsNoEnergyAtATightTolerance) {
  // A block seeded against a wall and moving into it at 20 m/s, no gravity, no viscosity: the
  // walls are still, so nothing can add kinetic energy. The first step (2.5e-4 s, before any
  // step bound) leaves 6% of compression; if the solver's bound on the next step shrank it at
  // once (to 1.4e-5 s), the solve would remove that compression as a velocity 18x faster, and so
  // on: 160, then 300 m/s and 22x the kinetic energy at tolerance 1e-5 (measured before the
  // bound was limited to halving a step, kStepShrinkFactor). Now at most 0.88 of the start.
  for (const char* tolerance : {"1e-4", "1e-5"}) {
    const Scene scene = make_scene(
        R"(["pressure", "walls"])",
        R"([{"box": {"min": [0.6, 0.0, 0.05], "max": [0.8, 0.2, 0.25]}, "velocity": [20, 0, 0]}])",
        R"({"min": [0, 0, 0], "max": [0.8, 0.5, 0.3]})",
        R"({"rest_density": 1000, "viscosity": 0})",
        std::string(R"(, "gravity": [0, 0, 0], "solver": {"pressure_solver": "dfsph", )") +
            R"("density_tolerance": )" + tolerance + R"(, "divergence_tolerance": )" + tolerance +
            "}");
    Solver solver(scene);
    const double start = solver.stats().kinetic_energy;
    double largest = 0, fastest = 0;
    for (int k = 1; k <= 4; ++k) {
      solver.advance_to(0.0005 * k);
      const StateStats s = solver.stats();
      largest = std::max(largest, s.kinetic_energy / start);
      fastest = std::max(fastest, s.max_speed);
    }
    std::printf("[ dfsph block against a wall, tolerance %s ] kinetic energy at most %.3g of its "
                "start, fastest %.1f m/s, %llu steps\n",
                tolerance, largest, fastest, static_cast<unsigned long long>(solver.steps()));
    EXPECT_LE(largest, 1.0) << tolerance;
  }
}

TEST(Dfsph, BitIdenticalAcrossThreadCountsAndThroughACheckpoint) {
  const Scene scene = make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                                 R"([{"box": {"min": [0, 0, 0], "max": [0.15, 0.3, 0.15]}}])",
                                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.15]})", kWater, kDfsph);
  // Every run stops at 0.05 s and 0.1 s, as frames do: a step lands exactly on each.
  auto run = [&](int threads, double until) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    Solver s(scene);
    for (double t : {0.05, 0.1})
      if (t <= until) s.advance_to(t);
    return s;
  };
  const Solver one = run(1, 0.1), two = run(2, 0.1);
  const std::vector<Vec3> x1 = one.positions(), x2 = two.positions();
  ASSERT_EQ(x1.size(), x2.size());
  EXPECT_EQ(std::memcmp(x1.data(), x2.data(), x1.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(one.pressures(), two.pressures());

  // Through a checkpoint at 0.05 s (warm-start pressures included).
  Solver first = run(2, 0.05);
  const std::vector<char> state = first.checkpoint();
  Solver second(scene);
  second.restore(state);
  EXPECT_EQ(second.pressures(), first.pressures());
  first.advance_to(0.1);
  second.advance_to(0.1);
  const std::vector<Vec3> a = first.positions(), b = second.positions();
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)), 0);
  EXPECT_EQ(std::memcmp(a.data(), x2.data(), a.size() * sizeof(Vec3)), 0);
}

TEST(Dfsph, SceneKeysBelongToOneSolver) {
  const std::string box = R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])";
  const std::string container = R"({"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]})";
  auto refused = [&](const std::string& material, const std::string& extra,
                     const std::string& expected) {
    try {
      parse_scene(scene_json(R"(["gravity", "pressure"])", box, container, material, extra),
                  "scene.json");
      ADD_FAILURE() << "accepted: " << expected;
    } catch (const tait::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  for (const char* key : {"stiffness", "speed_of_sound", "density_error", "exponent"})
    refused(std::string(R"({"rest_density": 1000, ")") + key + R"(": 7})", kDfsph,
            std::string("material.") + key + ": belongs to WCSPH's equation of state");
  refused(kWater, R"(, "solver": {"density_tolerance": 0.001})",
          "solver.density_tolerance: belongs to solver.pressure_solver \"dfsph\"");
  refused(kWater, R"(, "solver": {"pressure_solver": "dfsph", "density_tolerance": 0.5})",
          "solver.density_tolerance: must lie in (0, 0.1)");
  refused(kWater, R"(, "solver": {"pressure_solver": "dfsph", "pressure_force": "average"})",
          "solver.pressure_force: DFSPH applies its pressure in the density-weighted form");
  refused(kWater, R"(, "solver": {"pressure_solver": "dfspH"})", "did you mean \"dfsph\"");
  const Scene s =
      parse_scene(scene_json(R"(["gravity", "pressure"])", box, container, kWater,
                             R"(, "solver": {"pressure_solver": "dfsph", "density_tolerance": 0.002,
                    "divergence_tolerance": 0.004, "max_density_iterations": 50})"),
                  "scene.json");
  EXPECT_EQ(s.solver.pressure_solver, PressureSolverKind::dfsph);
  EXPECT_EQ(s.solver.density_tolerance, 0.002);
  EXPECT_EQ(s.solver.divergence_tolerance, 0.004);
  EXPECT_EQ(s.solver.max_density_iterations, 50);
  EXPECT_EQ(s.material.stiffness, 0.0);
}

TEST(Dfsph, WarnsAtStartWhenTheDensityToleranceIsLooserThanTheDefault) {
  // The study's dam breaks gain energy at 0.3% (docs/accuracy.md, "Pressure solvers"): a scene
  // asking for it hears so once, at start; the default and tighter tolerances are quiet.
  const std::string box = R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])";
  const std::string container = R"({"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]})";
  auto warnings = [&](const std::string& tolerance) {
    const std::string solver = R"(, "solver": {"pressure_solver": "dfsph")" +
                               (tolerance.empty() ? "" : R"(, "density_tolerance": )" + tolerance) +
                               "}";
    const Scene scene = parse_scene(
        scene_json(R"(["gravity", "pressure", "walls"])", box, container, kWater, solver),
        "scene.json");
    return Solver(scene).setup_warnings();
  };
  const std::vector<std::string> loose = warnings("0.003");
  ASSERT_EQ(loose.size(), 1u);
  EXPECT_NE(loose[0].find("solver.density_tolerance 0.003 is looser than the default 0.001"),
            std::string::npos)
      << loose[0];
  EXPECT_TRUE(warnings("").empty());
  EXPECT_TRUE(warnings("0.0003").empty());
}

namespace {

// A scene with every effect, a mesh collider, an emitter and an open face, with DFSPH.
// surface_tension: Akinci's calibrated to water's sigma; Becker & Teschner's by its coefficient
// (the one Solver's surface-tension tests round a cube with).
std::string every_feature_scene(const std::string& surface_tension) {
  const std::string box = std::string(TAIT_SOURCE_DIR) + "/data/meshes/box.obj";
  return R"({"name": "everything", "particle_spacing": 0.02,
    "container": {"min": [0, 0, 0], "max": [0.6, 0.4, 0.3], "open": ["x_max"]},
    "fluid": [{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.3]}}],
    "colliders": [{"mesh": ")" +
         box + R"(", "translation": [0.4, 0.05, 0.15], "scale": 0.1}],
    "emitters": [{"shape": "circle", "center": [0.3, 0.3, 0.15], "radius": 0.03,
                  "velocity": [0, -1, 0], "start": 0, "end": 0.2}],
    "material": {"rest_density": 1000, "viscosity": 0.01, "artificial_viscosity": 0.05,
                 "wall_friction": 0.01, "surface_tension": )" +
         surface_tension + R"(},
    "effects": ["gravity", "pressure", "viscosity", "artificial_viscosity", "walls",
                "wall_friction", "surface_tension"],
    "solver": {"pressure_solver": "dfsph"},
    "time": {"duration": 0.4, "fps": 20}})";
}

} // namespace

TEST(Dfsph, ComposesWithEveryEffectAColliderAnEmitterAndAnOpenFace) {
  // Every pair effect (both surface tension models), a mesh collider, an emitter, an open face:
  // the run stays finite (it throws otherwise), keeps the 30% compression band of the hard
  // cases, loses no particle through a wall, every effect is evaluated, the solves never hit
  // their caps, and 1 and 2 threads give the same particles.
  for (const std::string model : {"akinci", "becker_teschner"}) {
    const Scene scene =
        parse_scene(every_feature_scene(
                        model == "akinci" ? R"({"model": "akinci", "sigma": 0.072})"
                                          : R"({"model": "becker_teschner", "coefficient": 2e-4})"),
                    "everything.json");
    auto run = [&](int threads) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      std::vector<std::vector<tait::cache::Vec3d>> frames;
      RunSettings settings;
      settings.on_frame = [&](const tait::cache::ParticleFrame& frame, const FrameRecord&) {
        frames.push_back(frame.position);
      };
      RunResult result = run_simulation(scene, settings);
      return std::make_pair(std::move(result), std::move(frames));
    };
    const auto [result, frames] = run(2);
    double largest = 0;
    std::uint64_t caps = 0;
    for (const FrameRecord& r : result.frames) {
      largest = std::max(largest, r.stats.density_error_max);
      caps += r.iteration_cap_hits;
      EXPECT_EQ(r.stats.escaped, 0u) << model << " frame " << r.frame;
    }
    std::printf("[ dfsph everything %s ] largest density error %.2f%%, emitted %llu, removed %llu, "
                "wall clamps %llu\n",
                model.c_str(), 100 * largest, (unsigned long long)result.counters.emitted,
                (unsigned long long)result.counters.removed,
                (unsigned long long)result.counters.wall_clamps);
    EXPECT_LT(largest, 0.3) << model;
    EXPECT_EQ(caps, 0u) << model;
    EXPECT_GT(result.counters.emitted, 0u) << model;
    for (const Effect e : {Effect::viscosity, Effect::artificial_viscosity, Effect::wall_friction,
                           Effect::surface_tension})
      EXPECT_GT(result.counters.evaluations[effect_index(e)], 0u) << model << " " << int(e);
    const auto [result1, frames1] = run(1);
    ASSERT_EQ(frames1.size(), frames.size()) << model;
    for (std::size_t k = 0; k < frames.size(); ++k) {
      ASSERT_EQ(frames1[k].size(), frames[k].size()) << model << " frame " << k;
      EXPECT_EQ(std::memcmp(frames1[k].data(), frames[k].data(),
                            frames[k].size() * sizeof(tait::cache::Vec3d)),
                0)
          << model << " frame " << k;
    }
  }
}
