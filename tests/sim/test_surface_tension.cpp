// Surface tension (issue 8): a cube of fluid in zero gravity becomes a sphere, measured on the
// reconstructed surface; the capillary time-step limit acts only when the effect is on; the
// effect conserves momentum, costs nothing when absent, and is deterministic. The droplet's mode-2
// calibration against Rayleigh's frequency is in test_surface_tension_slow.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "surface_tension_support.h"
#include "tait/cache/frame.h"
#include "tait/numbers.h"
#include "tait/reconstruct/reconstruct.h"
#include "tait/sim/scene.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
using tait::sim::testing::make_scene;
using tait::sim::testing::zero_g_cube;
using tait::sim::testing::zero_g_cube_with;

namespace {

using tait::kPi;

// Sphericity psi = pi^(1/3) (6 V)^(2/3) / A (Wadell 1935) of the surface reconstructed from the
// solver's particles: 1 for a sphere, 0.806 for a cube. The anisotropic kernels (tait run's
// default) keep a cube's edges and faces sharpest: its 10^3-particle cube measures 0.853, the
// isotropic kernel's 0.907 (both round the edges by about a kernel radius). The isotropic
// kernel bridges gaps of a spacing or two between particles, so it sees the outline only.
double sphericity(const Solver& solver, const std::string& kernel = "aniso") {
  tait::cache::ParticleFrame frame;
  solver.fill_frame(frame, 0);
  tait::reconstruct::ReconstructionSettings settings;
  settings.kernel = tait::reconstruct::parse_kernel(kernel);
  const tait::reconstruct::SurfaceResult surface =
      tait::reconstruct::reconstruct_surface(frame, settings);
  EXPECT_TRUE(surface.metrics.closed);
  EXPECT_TRUE(surface.metrics.manifold);
  const double V = surface.metrics.volume, A = surface.metrics.area;
  return std::cbrt(kPi) * std::pow(6 * V, 2.0 / 3.0) / A;
}

struct Rounding {
  double psi_start = 0, psi_end = 0;         ///< anisotropic reconstruction
  double outline_start = 0, outline_end = 0; ///< isotropic reconstruction (the outline)
  double momentum = 0;                       ///< |total momentum| at the end, kg m/s
  double density_error_max = 0;
  std::uint64_t evaluations = 0; ///< surface tension pair terms evaluated
};

Rounding round_cube(const std::string& model, double coefficient, double duration) {
  Solver solver(zero_g_cube(model, coefficient));
  Rounding out;
  out.psi_start = sphericity(solver);
  out.outline_start = sphericity(solver, "iso");
  solver.advance_to(duration);
  out.psi_end = sphericity(solver);
  out.outline_end = sphericity(solver, "iso");
  const StateStats stats = solver.stats();
  out.momentum = std::hypot(stats.momentum[0], stats.momentum[1], stats.momentum[2]);
  out.density_error_max = stats.density_error_max;
  out.evaluations = solver.counters().evaluations[effect_index(Effect::surface_tension)];
  std::printf("%s %g: sphericity %.4f -> %.4f (outline %.4f -> %.4f) in %g s, sigma %.4g N/m, "
              "|P| %.2e kg m/s, max density error %.4f\n",
              model.c_str(), coefficient, out.psi_start, out.psi_end, out.outline_start,
              out.outline_end, duration, solver.surface_tension_sigma(), out.momentum,
              out.density_error_max);
  return out;
}

// What both models must do whatever the shape: evaluate their term, conserve momentum to
// round-off (the pair terms are antisymmetric; 1 kg of fluid) and keep the fluid incompressible
// to a few percent.
void expect_sound_dynamics(const Rounding& r) {
  EXPECT_GT(r.evaluations, 0u);
  EXPECT_LT(r.momentum, 1e-9);
  EXPECT_LT(r.density_error_max, 0.03);
}

} // namespace

// Akinci et al. 2013, gamma = 0.005 (sigma ~ 0.012 N/m at this spacing): a 10 cm cube of 1000
// particles rounds within 1.5 s, from the reconstructed cube's 0.853 to above 0.95.
TEST(SurfaceTension, AkinciPullsACubeIntoASphere) {
  const Rounding r = round_cube("akinci", 0.005, 1.5);
  EXPECT_LT(r.psi_start, 0.87);
  EXPECT_GT(r.psi_end, 0.95);
  EXPECT_GT(r.outline_end, 0.95);
  expect_sound_dynamics(r);
}

// Becker & Teschner 2007 cohesion, kappa = 2e-4 m^3/s^2 (sigma ~ 0.006 N/m by the continuum
// estimate): the outline rounds as well, but a purely attractive pair force has no preferred
// distance, so the particles pack tighter in places and open gaps of a spacing or so between
// them, which the anisotropic surface wraps one by one (docs/scene-format.md). The test holds the
// outline to the Akinci band and prints the anisotropic figure.
TEST(SurfaceTension, BeckerTeschnerPullsACubesOutlineIntoASphere) {
  const Rounding r = round_cube("becker_teschner", 2e-4, 1.5);
  EXPECT_LT(r.outline_start, 0.92);
  EXPECT_GT(r.outline_end, 0.95);
  expect_sound_dynamics(r);
}

// Without the effect the cube keeps its shape (nothing pulls it), and no surface tension term
// is evaluated.
TEST(SurfaceTension, AbsentEffectIsNeverComputedAndTheCubeStaysACube) {
  Solver solver(zero_g_cube_with(""));
  const double psi_start = sphericity(solver);
  solver.advance_to(0.5);
  EXPECT_NEAR(sphericity(solver), psi_start, 0.01);
  EXPECT_EQ(solver.counters().evaluations[effect_index(Effect::surface_tension)], 0u);
  EXPECT_EQ(solver.surface_tension_sigma(), 0.0);
}

// The capillary limit dt <= 0.25 sqrt(rho0 h^3 / (2 pi sigma)) holds every step when surface
// tension is on, binds when sigma is large, and is never applied when the effect is off.
TEST(SurfaceTension, CapillaryStepLimitOnlyWhenOn) {
  auto run = [](const std::string& surface) {
    Solver solver(zero_g_cube_with(surface));
    const AdvanceReport report = solver.advance_to(0.02);
    return std::make_pair(report, solver.surface_tension_sigma());
  };
  const double h = 0.01; // smoothing length: support radius 2 dx, h = dx
  const auto [off, sigma_off] = run("");
  EXPECT_EQ(sigma_off, 0.0);
  EXPECT_EQ(off.limits[static_cast<std::size_t>(StepLimit::capillary)], 0u);
  // gamma = 50 gives sigma ~ 120 N/m: the capillary limit (~2.9e-4 s) is below the CFL step
  // at rest (0.4 h / c = 8e-4 s), so it must bind.
  const auto [on, sigma_on] = run(R"({"model": "akinci", "coefficient": 50})");
  ASSERT_GT(sigma_on, 0.0);
  const double limit = 0.25 * std::sqrt(1000 * h * h * h / (2 * kPi * sigma_on));
  EXPECT_LE(on.dt_max, limit * (1 + 1e-12));
  EXPECT_GT(on.limits[static_cast<std::size_t>(StepLimit::capillary)], 0u);
  EXPECT_LT(on.dt_max, off.dt_max);
}

// The surface tension terms are per-particle sums in a fixed order: the same positions, bit for
// bit, with 1 and 2 threads, and a checkpoint taken mid-run continues bit-identically (the
// normals are recomputed from the state, not stored).
TEST(SurfaceTension, DeterministicAcrossThreadCountsAndThroughACheckpoint) {
  for (const std::string model : {"akinci", "becker_teschner"}) {
    SCOPED_TRACE(model);
    const Scene scene = zero_g_cube(model, model == "akinci" ? 0.005 : 2e-4);
    auto run = [&](int threads) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      Solver solver(scene);
      solver.advance_to(0.1);
      return solver.positions();
    };
    const std::vector<Vec3> two = run(2), one = run(1);
    ASSERT_EQ(two.size(), one.size());
    EXPECT_EQ(std::memcmp(two.data(), one.data(), two.size() * sizeof(Vec3)), 0);

    Solver first(scene);
    first.advance_to(0.05);
    const std::vector<char> bytes = first.checkpoint();
    first.advance_to(0.1);
    Solver second(scene);
    second.restore(bytes);
    second.advance_to(0.1);
    const std::vector<Vec3> a = first.positions(), b = second.positions();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)), 0);
    // Something moved (the test is not vacuous).
    const std::vector<Vec3> start = Solver(scene).positions();
    EXPECT_NE(std::memcmp(a.data(), start.data(), a.size() * sizeof(Vec3)), 0);
  }
}

// "sigma" instead of "coefficient" (Akinci only): the solver takes the coefficient that gives
// that sigma at the scene's spacing, reports both, and runs exactly as a scene given that
// coefficient. (Bit for bit because the capillary limit does not bind here: the two sigmas may
// differ in the last bit, and with it the step.)
TEST(SurfaceTension, TargetSigmaPicksTheCoefficientThatGivesIt) {
  {
    const std::string model = "akinci";
    auto scene_with = [&](const std::string& key, double value) {
      char surface[200];
      std::snprintf(surface, sizeof surface, R"({"model": "%s", "%s": %.17g})", model.c_str(),
                    key.c_str(), value);
      return zero_g_cube_with(surface);
    };
    Solver by_sigma(scene_with("sigma", 0.03));
    const double coefficient = by_sigma.surface_tension_coefficient();
    // sigma = 2.0 x 4 gamma rho0^2 H^2 I, I = 21/28160 (docs/scene-format.md; the particle
    // mass cancels): gamma = 0.01257 at H = 2 cm. The solver integrates numerically.
    const double expected = 0.03 / (8 * 1e6 * 0.02 * 0.02 * 21.0 / 28160.0);
    EXPECT_NEAR(coefficient, expected, 1e-5 * expected);
    Solver by_coefficient(scene_with("coefficient", coefficient));
    EXPECT_NEAR(by_coefficient.surface_tension_sigma(), 0.03, 1e-12);
    by_sigma.advance_to(0.05);
    by_coefficient.advance_to(0.05);
    const std::vector<Vec3> a = by_sigma.positions(), b = by_coefficient.positions();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(Vec3)), 0);
  }
}

// Surface tension with everything else a scene may hold: walls, an emitter adding particles
// mid-run (their normals are computed like everyone's), the Mueller kernel set, and a spacing of
// 20 um in float precision (the Akinci spline is evaluated in units of H, so no power of H
// leaves float range). Every run must stay finite (a NaN stops the solver with an error).
TEST(SurfaceTension, ComposesWithWallsEmittersTheMullerKernelAndTinySpacings) {
  const Scene pool =
      make_scene(R"(["gravity", "pressure", "viscosity", "walls", "surface_tension"])",
                 R"([{"box": {"min": [0, 0, 0], "max": [0.02, 0.005, 0.02]}}])",
                 R"({"min": [0, 0, 0], "max": [0.02, 0.02, 0.02]})",
                 R"({"rest_density": 1000, "viscosity": 0.001, "speed_of_sound": 5,
          "surface_tension": {"sigma": 0.072}})",
                 R"(, "particle_spacing": 0.001, "solver": {"kernel": "muller"},
          "emitters": [{"shape": "circle", "center": [0.01, 0.015, 0.01], "radius": 0.002,
                        "velocity": [0, -0.5, 0], "start": 0, "end": 0.05}])");
  Solver solver(pool);
  EXPECT_FALSE(solver.setup_warnings().empty()); // muller: the calibration does not hold
  const std::size_t sampled = solver.fluid_count();
  solver.advance_to(0.05);
  EXPECT_GT(solver.fluid_count(), sampled);
  EXPECT_GT(solver.counters().evaluations[effect_index(Effect::surface_tension)], 0u);
  EXPECT_EQ(solver.stats().escaped, 0u);

  const Scene tiny = make_scene(
      R"(["pressure", "viscosity", "surface_tension"])",
      R"([{"box": {"min": [0.0004, 0.0004, 0.0004], "max": [0.00052, 0.00052, 0.00052]}}])",
      R"({"min": [0, 0, 0], "max": [0.001, 0.001, 0.001]})",
      R"({"rest_density": 1000, "viscosity": 0.001, "speed_of_sound": 2,
          "surface_tension": {"sigma": 0.072}})",
      R"(, "particle_spacing": 0.00002, "gravity": [0, 0, 0])");
  Solver small(tiny);
  EXPECT_TRUE(small.setup_warnings().empty());
  small.advance_to(1e-4);
  for (const Vec3& a : small.accelerations())
    for (double c : a)
      ASSERT_TRUE(std::isfinite(c));
  EXPECT_GT(small.steps(), 0u);
}
