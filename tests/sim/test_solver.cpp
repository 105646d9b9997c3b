// Solver oracles: Newton's third law and momentum conservation, determinism across runs and
// thread counts, absent effects not computed, NaN detection, frames landing on frame times,
// and translation invariance (10 km from the origin).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/sim/run.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
using tait::sim::testing::make_scene;

namespace {

// A free block of 10x10x10 particles with random velocities (mean (0.5, 0.2, -0.1) m/s, spread
// 0.3 m/s) and jittered positions, no gravity and no walls: total momentum must not change.
Solver free_block(const std::string& precision) {
  const Scene scene = make_scene(R"(["pressure", "viscosity", "artificial_viscosity"])",
                                 R"([{"box": {"min": [0.3, 0.3, 0.3], "max": [0.5, 0.5, 0.5]}}])",
                                 R"({"min": [0, 0, 0], "max": [0.8, 0.8, 0.8]})",
                                 R"({"rest_density": 1000, "viscosity": 0.5, "speed_of_sound": 20,
          "artificial_viscosity": 0.1, "negative_pressure": "keep"})",
                                 R"(, "solver": {"precision": ")" + precision + R"("})");
  Solver solver(scene);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> jitter(-0.2, 0.2), spread(-0.3, 0.3);
  std::vector<Vec3> x = solver.positions(), v(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    for (int a = 0; a < 3; ++a)
      x[i][a] += jitter(rng) * scene.particle_spacing;
    v[i] = {0.5 + spread(rng), 0.2 + spread(rng), -0.1 + spread(rng)};
  }
  solver.set_particles(x, v);
  return solver;
}

// |sum m a| / sum m |a| over the last force evaluation.
double net_force_ratio(const Solver& solver) {
  double net[3] = {0, 0, 0}, magnitude = 0;
  for (const Vec3& a : solver.accelerations()) {
    for (int d = 0; d < 3; ++d)
      net[d] += a[d];
    magnitude += std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  }
  return std::sqrt(net[0] * net[0] + net[1] * net[1] + net[2] * net[2]) / magnitude;
}

Vec3 momentum(const Solver& solver) {
  Vec3 p{0, 0, 0};
  for (const Vec3& v : solver.velocities())
    for (int d = 0; d < 3; ++d)
      p[d] += solver.particle_mass() * v[d];
  return p;
}

double momentum_scale(const Solver& solver) {
  double s = 0;
  for (const Vec3& v : solver.velocities())
    s += solver.particle_mass() * std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  return s;
}

void expect_momentum_conserved(const std::string& precision, double force_tolerance,
                               double momentum_tolerance) {
  Solver solver = free_block(precision);
  ASSERT_EQ(solver.fluid_count(), 1000u);
  EXPECT_LT(net_force_ratio(solver), force_tolerance);
  const Vec3 p0 = momentum(solver);
  const double scale = momentum_scale(solver);
  for (int step = 0; step < 1000; ++step)
    solver.step(1.0);
  const Vec3 p1 = momentum(solver);
  const double drift =
      std::sqrt((p1[0] - p0[0]) * (p1[0] - p0[0]) + (p1[1] - p0[1]) * (p1[1] - p0[1]) +
                (p1[2] - p0[2]) * (p1[2] - p0[2]));
  std::printf("[ %s ] net force / sum |f| = %.3g, momentum drift over 1000 steps = %.3g of "
              "sum m|v| (t = %.3f s)\n",
              precision.c_str(), net_force_ratio(solver), drift / scale, solver.time());
  EXPECT_LT(drift / scale, momentum_tolerance);
  EXPECT_GT(solver.counters().evaluations[effect_index(Effect::pressure)], 0u);
}

// A small drop into a pool with every effect that a production scene uses.
Scene small_drop() {
  return make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                    R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.12, 0.2]}},
                        {"sphere": {"center": [0.15, 0.2, 0.1], "radius": 0.05},
                         "velocity": [0, -1, 0]}])",
                    R"({"min": [0, 0, 0], "max": [0.3, 0.3, 0.2]})");
}

std::vector<tait::cache::ParticleFrame> run_frames(const Scene& scene, int frames) {
  std::vector<tait::cache::ParticleFrame> out;
  RunSettings settings;
  settings.max_frames = frames;
  settings.on_frame = [&](const tait::cache::ParticleFrame& f, const FrameRecord&) {
    out.push_back(f);
  };
  run_simulation(scene, settings);
  return out;
}

template <typename T> bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

void expect_identical(const std::vector<tait::cache::ParticleFrame>& a,
                      const std::vector<tait::cache::ParticleFrame>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t f = 0; f < a.size(); ++f) {
    EXPECT_TRUE(same_bytes(a[f].position, b[f].position)) << what << " frame " << f;
    EXPECT_TRUE(same_bytes(a[f].velocity, b[f].velocity)) << what << " frame " << f;
    EXPECT_TRUE(same_bytes(a[f].density, b[f].density)) << what << " frame " << f;
    EXPECT_TRUE(same_bytes(a[f].pressure, b[f].pressure)) << what << " frame " << f;
    EXPECT_TRUE(same_bytes(a[f].id, b[f].id)) << what << " frame " << f;
    EXPECT_EQ(a[f].meta.time, b[f].meta.time) << what;
  }
}

} // namespace

TEST(Solver, NewtonsThirdLawAndMomentumDouble) {
  // Double precision: pairwise forces cancel to round-off, momentum drifts < 1e-10.
  expect_momentum_conserved("double", 1e-12, 1e-10);
}

TEST(Solver, NewtonsThirdLawAndMomentumFloat) {
  // Single precision (the default): the pair terms of i and j are evaluated in different
  // summation orders, so they cancel only to float round-off; drift < 1e-5.
  expect_momentum_conserved("float", 1e-5, 1e-5);
}

TEST(Solver, TwoParticleForcesAreExactlyOpposite) {
  for (const char* precision : {"float", "double"}) {
    const Scene scene = make_scene(
        R"(["pressure", "viscosity"])",
        R"([{"box": {"min": [0.3, 0.3, 0.3], "max": [0.34, 0.34, 0.34]}}])",
        R"({"min": [0, 0, 0], "max": [0.8, 0.8, 0.8]})",
        R"({"rest_density": 1000, "viscosity": 0.5, "speed_of_sound": 20, "negative_pressure": "keep"})",
        std::string(R"(, "solver": {"precision": ")") + precision + R"("})");
    Solver solver(scene);
    solver.set_particles({{0.3, 0.3, 0.3}, {0.312, 0.305, 0.301}}, {{0.1, 0, 0}, {-0.2, 0.3, 0}});
    const std::vector<Vec3> a = solver.accelerations();
    for (int d = 0; d < 3; ++d)
      EXPECT_EQ(a[0][d], -a[1][d]) << precision << " axis " << d;
    EXPECT_NE(a[0][0], 0.0);
  }
}

TEST(Solver, DeterministicAcrossRunsAndThreadCounts) {
  const Scene scene = small_drop();
  std::vector<tait::cache::ParticleFrame> two_a, two_b, one;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    two_a = run_frames(scene, 4);
    two_b = run_frames(scene, 4);
  }
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    one = run_frames(scene, 4);
  }
  ASSERT_EQ(two_a.size(), 4u);
  EXPECT_GT(two_a[0].size(), 500u);
  expect_identical(two_a, two_b, "two runs");
  expect_identical(two_a, one, "1 vs 2 threads");
  // Something moved (the test is not vacuous).
  EXPECT_FALSE(same_bytes(two_a[0].position, two_a[3].position));

  // Through the cache files too: written and read back, the caches are identical.
  const auto dir = std::filesystem::temp_directory_path() / "tait_test_determinism";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  for (std::size_t f = 0; f < two_a.size(); ++f) {
    const std::string pa = (dir / ("a_" + std::to_string(f) + ".vdb")).string();
    const std::string pb = (dir / ("b_" + std::to_string(f) + ".vdb")).string();
    tait::cache::write_frame(pa, two_a[f]);
    tait::cache::write_frame(pb, one[f]);
    const tait::cache::ParticleFrame ra = tait::cache::read_frame(pa);
    const tait::cache::ParticleFrame rb = tait::cache::read_frame(pb);
    expect_identical({ra}, {rb}, "cache files");
  }
  std::filesystem::remove_all(dir);
}

TEST(Solver, AbsentEffectIsNeverComputed) {
  const std::string fluid = R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])";
  Solver without(make_scene(R"(["gravity", "pressure", "walls"])", fluid));
  Solver with(make_scene(R"(["gravity", "pressure", "viscosity", "walls"])", fluid));
  for (int i = 0; i < 20; ++i)
    without.step(1.0), with.step(1.0);
  const auto& c0 = without.counters();
  const auto& c1 = with.counters();
  EXPECT_EQ(c0.evaluations[effect_index(Effect::viscosity)], 0u);
  EXPECT_GT(c0.evaluations[effect_index(Effect::pressure)], 0u);
  EXPECT_GT(c0.evaluations[effect_index(Effect::walls)], 0u);
  EXPECT_EQ(c0.evaluations[effect_index(Effect::artificial_viscosity)], 0u);
  EXPECT_EQ(c1.evaluations[effect_index(Effect::viscosity)],
            c1.evaluations[effect_index(Effect::pressure)]);
  EXPECT_GT(c1.evaluations[effect_index(Effect::viscosity)], 0u);

  // Gravity alone: no pairwise term at all, and no walls pass.
  Solver falling(make_scene(R"(["gravity"])", fluid));
  for (int i = 0; i < 5; ++i)
    falling.step(1e-3);
  const auto& c2 = falling.counters();
  EXPECT_EQ(c2.evaluations[effect_index(Effect::pressure)], 0u);
  EXPECT_EQ(c2.evaluations[effect_index(Effect::viscosity)], 0u);
  EXPECT_EQ(c2.evaluations[effect_index(Effect::walls)], 0u);
  EXPECT_EQ(c2.evaluations[effect_index(Effect::gravity)], 6u * falling.fluid_count());
  EXPECT_EQ(falling.boundary_count(), 0u);
  // Free fall is exact for leapfrog: v = g t.
  EXPECT_NEAR(falling.velocities()[0][1], -9.81 * falling.time(), 1e-5);
}

TEST(Solver, NonFiniteValueStopsWithStepParticleAndQuantity) {
  Solver solver(make_scene(R"(["gravity", "pressure", "walls"])",
                           R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])"));
  std::vector<Vec3> x = solver.positions(), v = solver.velocities();
  v[0][1] = std::nan("");
  solver.set_particles(x, v);
  try {
    solver.step(1.0);
    FAIL() << "no error";
  } catch (const tait::RunError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("step 1"), std::string::npos) << m;
    EXPECT_NE(m.find("particle 0: position is not finite"), std::string::npos) << m;
  }
}

TEST(Solver, FramesLandExactlyOnFrameTimes) {
  const Scene scene = small_drop();
  RunSettings settings;
  settings.max_frames = 3;
  const RunResult result = run_simulation(scene, settings);
  ASSERT_EQ(result.frames.size(), 3u);
  for (const FrameRecord& r : result.frames) {
    EXPECT_EQ(r.time, r.frame / scene.time.fps);
    if (r.frame > 0) {
      EXPECT_GT(r.steps, 0u);
      EXPECT_LE(r.dt_max, scene.time.dt_max);
      EXPECT_GE(r.dt_min, scene.time.dt_min);
    }
    EXPECT_EQ(r.stats.escaped, 0u);
  }
  const nlohmann::json doc = run_report(scene, result, 2);
  for (const char* key : {"scene", "effects", "fluid_particles", "boundary_particles", "threads",
                          "wall_seconds", "frames"})
    EXPECT_TRUE(doc.contains(key)) << key;
  for (const char* key :
       {"frame", "time", "steps", "dt_min", "dt_max", "density_error_mean", "density_error_max",
        "max_speed", "kinetic_energy", "potential_energy", "escaped", "wall_seconds"})
    EXPECT_TRUE(doc["frames"][1].contains(key)) << key;
  EXPECT_EQ(doc["effects"], nlohmann::json({"gravity", "pressure", "viscosity", "walls"}));
}

TEST(Solver, SameMotionTenKilometresFromTheOrigin) {
  // Positions are kept relative to the container's min corner, so a translated scene runs the
  // identical computation: motion relative to the container is bit-identical.
  Scene near = small_drop();
  Scene far = near;
  for (int a = 0; a < 3; ++a) {
    const double shift = a == 0 ? 10000.0 : (a == 2 ? -10000.0 : 0.0);
    far.container_min[a] += shift, far.container_max[a] += shift;
    for (FluidBlock& b : far.fluid)
      b.min[a] += shift, b.max[a] += shift, b.center[a] += shift;
  }
  Solver a(near), b(far);
  a.advance_to(0.05);
  b.advance_to(0.05);
  const auto pa = a.positions(), pb = b.positions();
  ASSERT_EQ(pa.size(), pb.size());
  double worst = 0;
  for (std::size_t i = 0; i < pa.size(); ++i)
    for (int d = 0; d < 3; ++d)
      worst = std::max(
          worst, std::abs((pa[i][d] - near.container_min[d]) - (pb[i][d] - far.container_min[d])));
  // The only difference is the double subtraction of the origin in this comparison.
  EXPECT_LT(worst, 1e-11);
}

TEST(Solver, FloatAgainstDoublePositions) {
  // What single precision costs: the same drop run in float and in double for 0.1 s (about
  // 450 steps); the largest position difference, in particle spacings.
  Scene f = small_drop(), d = small_drop();
  d.solver.precision = Precision::double_precision;
  Solver a(f), b(d);
  a.advance_to(0.1);
  b.advance_to(0.1);
  const auto pa = a.positions(), pb = b.positions();
  double worst = 0, mean = 0;
  for (std::size_t i = 0; i < pa.size(); ++i) {
    double e2 = 0;
    for (int k = 0; k < 3; ++k)
      e2 += (pa[i][k] - pb[i][k]) * (pa[i][k] - pb[i][k]);
    worst = std::max(worst, std::sqrt(e2));
    mean += std::sqrt(e2);
  }
  mean /= double(pa.size());
  std::printf("[ float vs double ] after %llu steps: position difference max %.3g, mean %.3g "
              "particle spacings\n",
              (unsigned long long)a.steps(), worst / f.particle_spacing, mean / f.particle_spacing);
  EXPECT_LT(worst / f.particle_spacing, 0.1);
}

TEST(Solver, TimeStepFloorWarns) {
  Scene scene = small_drop();
  scene.time.dt_min = 1e-3; // above the CFL step (~4e-4 s): every step hits the floor
  Solver solver(scene);
  std::vector<std::string> warnings;
  solver.set_warning_handler([&](const std::string& w) { warnings.push_back(w); });
  const AdvanceReport r = solver.advance_to(0.003);
  EXPECT_GT(r.dt_floor_hits, 0u);
  ASSERT_EQ(warnings.size(), 1u); // once per advance, not once per step
  EXPECT_NE(warnings[0].find("time.dt_min"), std::string::npos) << warnings[0];
}

TEST(Solver, InitialLatticeStartsAtRestDensity) {
  // A closed box filled with fluid: interior particles start at rho0 to round-off (the mass is
  // rho0 / lattice sum of W); particles at the walls, edges and corners within 0.5% (the wall
  // gap, and the max faces snapped onto the lattice).
  const Scene scene = make_scene(R"(["pressure", "walls"])",
                                 R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]}}])",
                                 R"({"min": [0, 0, 0], "max": [0.3, 0.3, 0.3]})");
  const Solver solver(scene);
  const std::vector<Vec3> x = solver.positions();
  const std::vector<double> rho = solver.densities();
  const double H = solver.support_radius(), rho0 = scene.material.rest_density;
  double interior = 0, face = 0, any = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    int near_walls = 0;
    for (int a = 0; a < 3; ++a)
      near_walls += (x[i][a] < H || x[i][a] > 0.3 - H) ? 1 : 0;
    const double error = std::abs(rho[i] / rho0 - 1);
    if (near_walls == 0) interior = std::max(interior, error);
    if (near_walls <= 1) face = std::max(face, error);
    any = std::max(any, error);
  }
  std::printf("[ rest density ] %zu particles: max |rho/rho0 - 1| interior %.2g, at faces %.2g, "
              "anywhere (edges, corners) %.2g\n",
              x.size(), interior, face, any);
  EXPECT_LT(interior, 1e-5);
  EXPECT_LT(face, 5e-3);
  EXPECT_LT(any, 1e-2);
}

TEST(Solver, MullerKernelsAtTwentyMicronsInFloatStartAtRestDensity) {
  // A 20 um lattice in float with the Mueller kernel set: the poly6 normalisation 315/(64 pi
  // H^9) alone would overflow float here (H = 40 um), so the kernels work in units of H. The
  // interior starts at rest density and a few steps stay finite.
  const Scene scene = make_scene(
      R"(["pressure", "viscosity", "walls"])",
      R"([{"box": {"min": [0, 0, 0], "max": [0.0003, 0.0003, 0.0003]}}])",
      R"({"min": [0, 0, 0], "max": [0.0004, 0.0004, 0.0004]})",
      R"({"rest_density": 1000, "viscosity": 0.001, "speed_of_sound": 2})",
      R"(, "particle_spacing": 0.00002, "solver": {"kernel": "muller", "precision": "float"})");
  Solver solver(scene);
  const std::vector<Vec3> x = solver.positions();
  const std::vector<double> rho = solver.densities();
  const double H = solver.support_radius();
  double interior = 0;
  std::size_t counted = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    bool inside = true;
    for (int a = 0; a < 3; ++a)
      inside = inside && x[i][a] > 2 * H && x[i][a] < 0.0003 - 2 * H;
    if (!inside) continue;
    interior = std::max(interior, std::abs(rho[i] / 1000.0 - 1));
    ++counted;
  }
  ASSERT_GT(counted, 0u);
  EXPECT_LT(interior, 1e-4);
  solver.advance_to(2e-5);
  EXPECT_GT(solver.steps(), 0u);
  for (const double r : solver.densities())
    ASSERT_TRUE(std::isfinite(r));
}

namespace {
// Openings: a block falling through an open floor. Part of it has left at 0.19 s (its bottom
// passes a support radius below the floor at 0.135 s, its top at 0.243 s).
Scene open_floor_scene() {
  return make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                    R"([{"box": {"min": [0.1, 0.05, 0.1], "max": [0.3, 0.25, 0.3]}}])",
                    R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "open": ["y_min"]})");
}
} // namespace

TEST(Solver, OpenFaceHasNoWallAndTheClosedWallsStayWhole) {
  const Scene open = open_floor_scene();
  Scene closed = open;
  closed.open_faces = {};
  const Solver a(open), b(closed);
  // Closed: every face has its lattice. Open: the floor's interior points are gone, its edges
  // (shared with the side walls) stay.
  std::size_t floor_interior = 0, floor_edges = 0;
  const double eps = 1e-9;
  double xmax = 0, zmax = 0;
  for (const Vec3& p : b.boundary_positions())
    xmax = std::max(xmax, p[0]), zmax = std::max(zmax, p[2]);
  for (const Vec3& p : b.boundary_positions()) {
    if (std::abs(p[1]) > eps) continue;
    const bool edge = std::abs(p[0]) < eps || std::abs(p[2]) < eps || std::abs(p[0] - xmax) < eps ||
                      std::abs(p[2] - zmax) < eps;
    (edge ? floor_edges : floor_interior) += 1;
  }
  ASSERT_GT(floor_interior, 0u);
  EXPECT_EQ(a.boundary_count(), b.boundary_count() - floor_interior);
  std::size_t open_floor_points = 0, open_floor_edges = 0;
  for (const Vec3& p : a.boundary_positions()) {
    if (std::abs(p[1]) > eps) continue;
    const bool edge = std::abs(p[0]) < eps || std::abs(p[2]) < eps || std::abs(p[0] - xmax) < eps ||
                      std::abs(p[2] - zmax) < eps;
    ++open_floor_points;
    open_floor_edges += edge;
  }
  EXPECT_EQ(open_floor_points, open_floor_edges);
  EXPECT_EQ(open_floor_edges, floor_edges);
}

TEST(Solver, CheckpointAfterParticlesLeftContinuesBitIdentically) {
  const Scene scene = open_floor_scene();
  Solver a(scene);
  const std::size_t sampled = a.fluid_count();
  a.advance_to(0.19);
  ASSERT_GT(a.counters().removed, 0u);
  ASSERT_LT(a.counters().removed, sampled);
  EXPECT_EQ(a.fluid_count() + a.counters().removed, sampled);
  const std::vector<char> state = a.checkpoint();
  // The ids present are ascending, unique and below the sampled count.
  const std::vector<std::int32_t> ids = a.ids();
  ASSERT_EQ(ids.size(), a.fluid_count());
  for (std::size_t k = 1; k < ids.size(); ++k)
    EXPECT_LT(ids[k - 1], ids[k]);
  EXPECT_LT(std::size_t(ids.back()), sampled);
  a.advance_to(0.23);

  Solver b(scene);
  b.restore(state);
  EXPECT_EQ(b.fluid_count(), ids.size());
  EXPECT_EQ(b.ids(), ids);
  b.advance_to(0.23);
  EXPECT_EQ(b.fluid_count(), a.fluid_count());
  EXPECT_EQ(b.counters().removed, a.counters().removed);
  EXPECT_EQ(b.ids(), a.ids());
  const std::vector<Vec3> xa = a.positions(), xb = b.positions();
  ASSERT_EQ(xa.size(), xb.size());
  EXPECT_EQ(std::memcmp(xa.data(), xb.data(), xa.size() * sizeof(Vec3)), 0);

  // A damaged checkpoint (an id repeated) is refused.
  std::vector<char> damaged = state;
  const std::size_t id_bytes = ids.size() * sizeof(std::int32_t);
  std::memcpy(damaged.data() + damaged.size() - id_bytes + sizeof(std::int32_t),
              damaged.data() + damaged.size() - id_bytes, sizeof(std::int32_t));
  Solver c(scene);
  EXPECT_THROW(c.restore(damaged), tait::InputError);
  EXPECT_EQ(c.fluid_count(), sampled); // unchanged
}

// The checkpoint format is named after its layout, and a checkpoint of another format (the
// memcpy'd one the build before the solver-core redesign wrote, or a layout this build does not
// know) is refused naming it; the solver is unchanged then.
TEST(Solver, CheckpointOfAnotherFormatIsRefusedByName) {
  const std::string& format = checkpoint_format();
  ASSERT_EQ(format.size(), std::string("tait-checkpoint-").size() + 16) << format;
  EXPECT_EQ(format.rfind("tait-checkpoint-", 0), 0u) << format;
  EXPECT_EQ(format.find_first_not_of("0123456789abcdef", 16), std::string::npos) << format;

  const Scene scene =
      load_scene(std::string(TAIT_SOURCE_DIR) + "/tests/data/checkpoints/tiny_scene.json");
  // The state bytes of the old build's checkpoint file follow its one-line header.
  std::ifstream in(std::string(TAIT_SOURCE_DIR) + "/tests/data/checkpoints/format2.tait",
                   std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::vector<char> legacy(file.begin() + file.find('\n') + 1, file.end());
  Solver solver(scene);
  const std::vector<Vec3> before = solver.positions();
  try {
    solver.restore(legacy);
    FAIL() << "an old checkpoint was accepted";
  } catch (const tait::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("tait-checkpoint-2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rerun without --resume"), std::string::npos) << e.what();
  }
  EXPECT_EQ(solver.positions(), before);

  // This build's own checkpoint with another layout digest (bytes 8-15, after the magic).
  std::vector<char> other = solver.checkpoint();
  other[8] = static_cast<char>(other[8] ^ 0x5a);
  try {
    solver.restore(other);
    FAIL() << "a checkpoint of another layout was accepted";
  } catch (const tait::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(format), std::string::npos) << e.what();
  }
  solver.restore(solver.checkpoint()); // its own is fine
}

namespace {
// Mechanical energy gained in a dam break (largest K + gravity PE above the start, over the
// run, as a fraction of the potential energy above the floor at the start). Walls do no work
// and viscosity only removes energy, so a consistent pressure force gains none.
double largest_energy_gain(const std::string& kernel, const std::string& form) {
  Scene scene = make_scene(R"(["gravity", "pressure", "viscosity", "walls"])",
                           R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.3, 0.12]}}])",
                           R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.12]})",
                           R"({"rest_density": 1000, "viscosity": 0.001, "density_error": 0.01})",
                           R"(, "solver": {"kernel": ")" + kernel + R"(", "pressure_force": ")" +
                               form + R"("})");
  scene.particle_spacing = 0.015; // 8 layers deep: walls matter, the run stays short
  Solver solver(scene);
  const StateStats start = solver.stats();
  const double e0 = start.kinetic_energy + start.potential_energy;
  double gain = -1e300;
  for (int k = 1; k <= 30; ++k) {
    solver.advance_to(0.01 * k);
    const StateStats s = solver.stats();
    gain = std::max(gain, s.kinetic_energy + s.potential_energy - e0);
  }
  const double relative = gain / start.potential_energy;
  std::printf("[ energy ] %s / %s: largest gain %.4f of the initial potential energy\n",
              kernel.c_str(), form.c_str(), relative);
  return relative;
}
// Allowed gain: 1% of the initial potential energy (float round-off and the time integration
// are far below it; the inconsistent wall term of the average form gained 30% here).
constexpr double kEnergyGainAllowed = 0.01;
} // namespace

TEST(Solver, PressureForcesCreateNoEnergyInADamBreak) {
  EXPECT_LT(largest_energy_gain("cubic_spline", "density_weighted"), kEnergyGainAllowed);
  EXPECT_LT(largest_energy_gain("cubic_spline", "average"), kEnergyGainAllowed);
  // Mueller's kernel set takes densities from poly6 and forces from spiky, so its pressure
  // force is not the one the density change implies and it does gain energy (measured in the
  // accuracy study, docs/accuracy.md); printed, not asserted.
  largest_energy_gain("muller", "density_weighted");
  largest_energy_gain("muller", "average");
}

namespace {
// A slab of water 8 cm deep sliding along the floor of a long tank at 1 m/s, without fluid
// viscosity (so only the walls can slow it), for 0.2 s: the x-momentum left, as a fraction.
struct Slide {
  double momentum_left = 0;
  std::uint64_t friction_evaluations = 0;
  double energy_gain = 0; // largest K + PE above the start, J
};
Slide slide(double wall_friction) {
  const bool on = wall_friction > 0;
  char material[160];
  std::snprintf(material, sizeof material, R"({"rest_density": 1000, "speed_of_sound": 20%s})",
                on ? (", \"wall_friction\": " + std::to_string(wall_friction)).c_str() : "");
  const Scene scene =
      make_scene(on ? R"(["gravity", "pressure", "walls", "wall_friction"])"
                    : R"(["gravity", "pressure", "walls"])",
                 R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.08, 0.2]}, "velocity": [1, 0, 0]}])",
                 R"({"min": [0, 0, 0], "max": [1.2, 0.2, 0.2]})", material);
  Solver solver(scene);
  const StateStats s0 = solver.stats();
  Slide out;
  out.energy_gain = -1e300;
  for (int k = 1; k <= 10; ++k) {
    solver.advance_to(0.02 * k);
    const StateStats s = solver.stats();
    out.energy_gain = std::max(out.energy_gain, s.kinetic_energy + s.potential_energy -
                                                    s0.kinetic_energy - s0.potential_energy);
  }
  out.momentum_left = solver.stats().momentum[0] / s0.momentum[0];
  out.friction_evaluations = solver.counters().evaluations[effect_index(Effect::wall_friction)];
  std::printf("[ friction ] mu_wall %g Pa s: x-momentum left after 0.2 s %.4f, largest energy "
              "gain %.3g J\n",
              wall_friction, out.momentum_left, out.energy_gain);
  return out;
}
} // namespace

TEST(Solver, WallFrictionSlowsFluidSlidingAlongAWallAndCostsNothingWhenAbsent) {
  const Slide free = slide(0), light = slide(0.5), heavy = slide(5);
  // Without friction (and without fluid viscosity) the walls push only along their normals, so
  // the slab keeps its x-momentum until it reaches the far wall (0.9 m away at 1 m/s).
  EXPECT_GT(free.momentum_left, 0.99);
  EXPECT_EQ(free.friction_evaluations, 0u);
  // Friction removes momentum, more with a larger coefficient, and never adds energy.
  EXPECT_LT(light.momentum_left, free.momentum_left);
  EXPECT_LT(heavy.momentum_left, light.momentum_left);
  EXPECT_GT(heavy.friction_evaluations, 0u);
  EXPECT_LE(light.energy_gain, 0.0);
  EXPECT_LE(heavy.energy_gain, 0.0);
}

namespace {
// An emitter in free space: a circular nozzle of radius 3 spacings shooting along +x at 1 m/s
// from t = 0 to 0.1 s, gravity set to zero and no pressure, so emitted particles fly
// ballistically and every layer is emitted whole.
Scene nozzle_scene(const std::string& extra_emitter_keys, const std::string& effects) {
  return make_scene(
      effects, R"([{"box": {"min": [0.0, 0.0, 0.0], "max": [0.06, 0.06, 0.06]}}])",
      R"({"min": [0, 0, 0], "max": [0.6, 0.4, 0.4]})",
      R"({"rest_density": 1000, "viscosity": 0.01, "speed_of_sound": 20})",
      R"(, "gravity": [0, 0, 0], "emitters": [{"shape": "circle", "center": [0.1, 0.2, 0.2],
                          "radius": 0.06, "velocity": [1, 0, 0], "start": 0, "end": 0.1)" +
          extra_emitter_keys + "}]");
}
// Lattice points of the nozzle (spacing 0.02 m in make_scene) within its radius, counted here
// independently: offsets i s, j s with i, j in -3..3 and (i^2 + j^2) s^2 <= r^2.
std::size_t nozzle_points() {
  std::size_t n = 0;
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j)
      n += (i * i + j * j) * 0.02 * 0.02 <= 0.06 * 0.06 + 1e-12;
  return n;
}
} // namespace

TEST(Solver, EmitterAddsWholeLayersAtTheSpacingWithFreshIds) {
  Solver solver(nozzle_scene("", R"(["gravity"])"));
  const std::size_t sampled = solver.fluid_count(), layer = nozzle_points();
  // A layer at t = 0 and one per 0.02 m travelled (every 0.02 s at 1 m/s): 3 layers by 0.05 s.
  solver.advance_to(0.05);
  EXPECT_EQ(solver.fluid_count() - sampled, 3 * layer);
  EXPECT_EQ(solver.counters().emitted, 3 * layer);
  // Ids: the sampled ones, then fresh ones in emission order, each once.
  const std::vector<std::int32_t> ids = solver.ids();
  for (std::size_t k = 0; k < ids.size(); ++k)
    EXPECT_EQ(ids[k], static_cast<std::int32_t>(k));
  // The first layer left the nozzle at t = 0 and flew 0.05 m: x = 0.15 m.
  const std::vector<Vec3> x = solver.positions();
  for (std::size_t k = sampled; k < sampled + layer; ++k)
    EXPECT_NEAR(x[k][0], 0.15, 1e-6);
  // Until the end time (0.1 s): 6 layers (t = 0, 0.02, ..., 0.1); nothing after.
  solver.advance_to(0.2);
  EXPECT_EQ(solver.counters().emitted, 6 * layer);
}

TEST(Solver, EmitterStopsAtItsCap) {
  Solver solver(nozzle_scene(R"(, "max_particles": 50)", R"(["gravity"])"));
  solver.advance_to(0.2);
  EXPECT_EQ(solver.counters().emitted, 50u);
}

TEST(Solver, CheckpointDuringEmissionContinuesBitIdentically) {
  const Scene scene = nozzle_scene("", R"(["gravity", "pressure", "viscosity", "walls"])");
  Solver a(scene);
  a.advance_to(0.031);
  const std::vector<char> state = a.checkpoint();
  a.advance_to(0.09);
  Solver b(scene);
  b.restore(state);
  b.advance_to(0.09);
  EXPECT_EQ(b.counters().emitted, a.counters().emitted);
  EXPECT_EQ(b.ids(), a.ids());
  const std::vector<Vec3> xa = a.positions(), xb = b.positions();
  ASSERT_EQ(xa.size(), xb.size());
  EXPECT_EQ(std::memcmp(xa.data(), xb.data(), xa.size() * sizeof(Vec3)), 0);
}
