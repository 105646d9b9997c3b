// Mesh colliders in the solver (issue 8): water poured over a sphere mesh and into a cup mesh
// must never be inside the solid at any frame (checked with the exact CGAL inside test of
// tait_colliders, not with the solver's own guard), fluid is not sampled inside solids, and the
// cup holds the water poured into it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "tait/colliders/collider.h"
#include "tait/errors.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
namespace colliders = tait::colliders;
using tait::sim::testing::make_scene;

namespace {

std::string mesh(const std::string& name) {
  return std::string(TAIT_SOURCE_DIR) + "/data/meshes/" + name;
}

struct Poured {
  std::size_t particles = 0;
  std::size_t inside_max = 0; // particles inside the solid, largest over the frames
  std::uint64_t clamps = 0;   // guard and wall clamps over the run
  std::vector<Vec3> final_positions;
};

// Runs `scene` for `duration` s, checking every 0.02 s that no particle is inside the solid.
Poured pour(const Scene& scene, const colliders::SolidTest& solid, double duration) {
  Solver solver(scene);
  Poured out;
  out.particles = solver.fluid_count();
  auto count_inside = [&] {
    std::size_t inside = 0;
    for (const Vec3& p : solver.positions())
      inside += solid.inside(p);
    return inside;
  };
  out.inside_max = count_inside();
  const int frames = static_cast<int>(std::lround(duration / 0.02));
  for (int k = 1; k <= frames; ++k) {
    solver.advance_to(0.02 * k);
    out.inside_max = std::max(out.inside_max, count_inside());
  }
  out.clamps = solver.counters().wall_clamps;
  out.final_positions = solver.positions();
  return out;
}

colliders::ColliderMesh placed(const std::string& file, Vec3 translation, double scale) {
  colliders::ColliderPlacement p;
  p.translation = translation;
  p.scale = scale;
  return colliders::load_collider(mesh(file), p);
}

// The pour scenes at 1 cm (the cup's wall is 1.5 spacings thick).
Scene at_one_centimetre(Scene scene) {
  scene.particle_spacing = 0.01;
  return scene;
}

const char* kEffects = R"(["gravity", "pressure", "viscosity", "walls"])";
const char* kWater = R"({"rest_density": 1000, "viscosity": 0.01, "density_error": 0.01})";

} // namespace

TEST(MeshColliders, WaterPouredOverASphereNeverEntersIt) {
  // A block of water falls 0.1 m onto a sphere of radius 0.08 m and runs off it.
  const std::string colliders = R"(, "colliders": [{"mesh": ")" + mesh("sphere.obj") +
                                R"(", "translation": [0.2, 0.12, 0.2], "scale": 0.08}])";
  const Scene scene = at_one_centimetre(
      make_scene(kEffects, R"([{"box": {"min": [0.12, 0.3, 0.12], "max": [0.28, 0.4, 0.28]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.45, 0.4]})", kWater, colliders));
  const colliders::ColliderMesh sphere = placed("sphere.obj", {0.2, 0.12, 0.2}, 0.08);
  const colliders::SolidTest solid(sphere);
  const Poured p = pour(scene, solid, 0.5);
  std::printf("[ colliders ] sphere: %zu particles, largest number inside the solid %zu, "
              "clamps %llu\n",
              p.particles, p.inside_max, (unsigned long long)p.clamps);
  EXPECT_EQ(p.inside_max, 0u);
  // The water did reach and pass the sphere: some of it is now below the sphere's top.
  std::size_t below_top = 0;
  for (const Vec3& x : p.final_positions)
    below_top += x[1] < 0.2;
  EXPECT_GT(below_top, p.particles / 2);
}

// The cup of the two cup tests: outer radius 0.15 m, wall and bottom 0.015 m, rim at 0.18 m,
// on the floor at the middle of a 0.4 m tank. Its hollow: r < 0.135 m, 0.015 < y < 0.18 m.
const std::string kCup = R"(, "colliders": [{"mesh": ")" + mesh("cup.obj") +
                         R"(", "translation": [0.2, 0.0, 0.2], "scale": 0.15}])";
std::size_t in_the_hollow(const std::vector<Vec3>& positions) {
  std::size_t held = 0;
  for (const Vec3& x : positions) {
    const double r = std::hypot(x[0] - 0.2, x[2] - 0.2);
    held += r < 0.135 && x[1] > 0.015 && x[1] < 0.18;
  }
  return held;
}

TEST(MeshColliders, WaterPouredIntoACupNeverEntersItsWall) {
  // A block falls 0.2 m into the cup: it splashes (some goes over the rim), but no particle is
  // ever inside the wall or the bottom.
  const Scene scene = at_one_centimetre(
      make_scene(kEffects, R"([{"box": {"min": [0.14, 0.22, 0.14], "max": [0.26, 0.3, 0.26]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.35, 0.4]})", kWater, kCup));
  const colliders::SolidTest solid(placed("cup.obj", {0.2, 0.0, 0.2}, 0.15));
  const Poured p = pour(scene, solid, 0.6);
  const std::size_t held = in_the_hollow(p.final_positions);
  std::printf("[ colliders ] cup, poured: %zu particles, %zu in the cup at 0.6 s (the rest "
              "splashed over the rim), largest number inside the solid %zu, clamps %llu\n",
              p.particles, held, p.inside_max, (unsigned long long)p.clamps);
  EXPECT_EQ(p.inside_max, 0u);
  EXPECT_GT(held, 2 * p.particles / 3); // most of it landed in the cup (measured 80%)
}

TEST(MeshColliders, WaterStandsInAndAroundACupWithoutCrossingItsWall) {
  // Water 9 cm deep over the whole tank floor: the sampler fills the cup's hollow and the tank
  // around the cup, and leaves the wall and bottom (and a wall gap around them) empty. Both
  // start near rest; the 1.5-spacing wall and the bottom must keep them apart: every particle
  // that starts in the hollow is in it at the end, every one outside is still outside. (A
  // square block dropped into the round cup instead sloshes up the wall and over the rim.)
  const Scene scene = at_one_centimetre(
      make_scene(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.4, 0.09, 0.4]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.35, 0.4]})", kWater, kCup));
  const colliders::SolidTest solid(placed("cup.obj", {0.2, 0.0, 0.2}, 0.15));
  Solver solver(scene);
  auto in_hollow = [](const Vec3& x) {
    return std::hypot(x[0] - 0.2, x[2] - 0.2) < 0.135 && x[1] > 0.015;
  };
  const std::vector<Vec3> start = solver.positions();
  std::size_t started_in = 0;
  for (const Vec3& x : start)
    started_in += in_hollow(x);
  std::size_t inside_max = 0;
  for (int k = 1; k <= 25; ++k) {
    solver.advance_to(0.02 * k);
    std::size_t inside = 0;
    for (const Vec3& x : solver.positions())
      inside += solid.inside(x);
    inside_max = std::max(inside_max, inside);
  }
  const std::vector<Vec3> end = solver.positions();
  std::size_t crossed = 0;
  for (std::size_t i = 0; i < end.size(); ++i)
    crossed += in_hollow(start[i]) != in_hollow(end[i]);
  std::printf("[ colliders ] cup, standing: %zu particles, %zu in the hollow, %zu crossed the wall "
              "in 0.5 s, largest number inside the solid %zu, clamps %llu, max speed at the end "
              "%.3f m/s\n",
              end.size(), started_in, crossed, inside_max,
              (unsigned long long)solver.counters().wall_clamps, solver.stats().max_speed);
  EXPECT_GT(started_in, 1000u);
  EXPECT_EQ(inside_max, 0u);
  EXPECT_EQ(crossed, 0u);
}

TEST(MeshColliders, FluidIsNotSampledInsideASolid) {
  // A block of water filling the box around a sphere: no sampled particle inside the sphere,
  // and none closer to its surface than the wall gap (they would start compressed).
  const std::string colliders = R"(, "colliders": [{"mesh": ")" + mesh("sphere.obj") +
                                R"(", "translation": [0.2, 0.2, 0.2], "scale": 0.1}])";
  const Scene scene =
      make_scene(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", kWater, colliders);
  const Solver solver(scene);
  const colliders::ColliderMesh sphere = placed("sphere.obj", {0.2, 0.2, 0.2}, 0.1);
  const colliders::SolidTest solid(sphere);
  double closest = 1e9;
  for (const Vec3& x : solver.positions()) {
    EXPECT_FALSE(solid.inside(x));
    closest = std::min(closest, solid.distance(x));
  }
  EXPECT_GE(closest, scene.particle_spacing); // the wall gap is 1.1 spacings
  // The collider's boundary particles lie on its surface.
  std::size_t on_surface = 0;
  for (const Vec3& b : solver.boundary_positions())
    on_surface += solid.distance(b) < 1e-9;
  EXPECT_GT(on_surface, 0u);
  std::printf("[ colliders ] sampling: %zu fluid particles, closest to the sphere %.3f spacings, "
              "%zu boundary particles on it\n",
              solver.fluid_count(), closest / scene.particle_spacing, on_surface);
}

TEST(MeshColliders, SceneErrorsNameTheField) {
  auto error_of = [](const std::string& extra, const std::string& effects) {
    try {
      make_scene(effects, R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", kWater, extra);
    } catch (const tait::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error_of(R"(, "colliders": [{"mesh": "/nonexistent/x.obj"}])", kEffects)
                .find("colliders[0].mesh: no such mesh file /nonexistent/x.obj"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"(, "colliders": [{"mesh": ")" + mesh("box.obj") + R"(", "scale": 0}])", kEffects)
          .find("colliders[0].scale: must be positive"),
      std::string::npos);
  EXPECT_NE(
      error_of(R"(, "colliders": [{"mesh": ")" + mesh("box.obj") + R"(", "scael": 1}])", kEffects)
          .find("colliders[0].scael: unknown key (did you mean \"scale\"?)"),
      std::string::npos);
  EXPECT_NE(error_of(R"(, "colliders": [{"mesh": ")" + mesh("box.obj") + R"("}])",
                     R"(["gravity", "pressure"])")
                .find("list the effect \"walls\" too"),
            std::string::npos);
  // An open mesh cannot bound fluid: refused when the solver samples the scene.
  const Scene open =
      make_scene(kEffects, R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})", kWater,
                 R"(, "colliders": [{"mesh": ")" + mesh("open_plane.obj") +
                     R"(", "translation": [0.2, 0.2, 0.2], "scale": 0.1}])");
  try {
    Solver solver(open);
    ADD_FAILURE() << "an open mesh was accepted";
  } catch (const tait::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("open_plane.obj"), std::string::npos) << e.what();
  }
}
