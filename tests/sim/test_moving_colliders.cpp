// Moving colliders (scene colliders[i].motion): the pose against its analytic keys, a box pushed
// through still water (no fluid inside it, ever; the fluid dragged along), a gate lifted from a
// column (held, then released), a piston making waves, the checkpoint and the scene keys.
#include <gtest/gtest.h>

#include <cmath>

#include "collider_motion.h"
#include "tait/errors.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
using namespace tait::sim::testing;

namespace {

std::string mesh(const std::string& name) {
  return std::string(TAIT_SOURCE_DIR) + "/data/meshes/" + name;
}

constexpr double kSpacing = 0.01;

// A 0.4 x 0.2 x 0.06 m tank, water 0.15 m deep, and a 5 cm cube whose centre starts at (0.1,
// 0.06, 0.03), moved along x by 0.15 m between `start` and `start + 0.5` s (0.3 m/s).
Scene pushed_box(bool moving, double start = 0.15) {
  const std::string motion = moving ? R"(, "motion": [{"time": )" + std::to_string(start) +
                                          R"(}, {"time": )" + std::to_string(start + 0.5) +
                                          R"(, "translation": [0.15, 0, 0]}])"
                                    : "";
  return parse_scene(R"({"name": "push", "particle_spacing": 0.01,
      "container": {"min": [0, 0, 0], "max": [0.4, 0.2, 0.06]},
      "fluid": [{"box": {"min": [0, 0, 0], "max": [0.4, 0.15, 0.06]}}],
      "material": {"rest_density": 1000, "viscosity": 0.01, "density_error": 0.01},
      "effects": ["gravity", "pressure", "viscosity", "walls"],
      "colliders": [{"mesh": ")" +
                         mesh("box.obj") + R"(", "scale": 0.05, "translation": [0.1, 0.06, 0.03])" +
                         motion + R"(}],
      "time": {"duration": 1, "fps": 20}})",
                     "push.json");
}

// Fluid particles strictly inside the box [c - half, c + half]^3 (world).
int inside_box(const std::vector<Vec3>& x, const Vec3& centre, double half) {
  int n = 0;
  for (const Vec3& p : x) {
    bool in = true;
    for (int a = 0; a < 3; ++a)
      in = in && std::abs(p[a] - centre[a]) < half;
    n += in;
  }
  return n;
}

} // namespace

TEST(MovingColliders, PoseFollowsTheKeys) {
  const std::vector<ColliderKey> keys = {{1.0, {0, 0, 0}, {0, 0, 0}},
                                         {3.0, {0.4, 0, 0}, {0, 0, 90}},
                                         {4.0, {0.4, 0.1, 0}, {0, 0, 90}}};
  const Vec3 origin{1, 2, 3};
  // Before the first key and after the last: at rest there.
  RigidPose p = pose_at(keys, origin, 0.5);
  EXPECT_EQ(p.centre, origin);
  EXPECT_EQ(p.velocity, (Vec3{0, 0, 0}));
  p = pose_at(keys, origin, 9.0);
  EXPECT_NEAR(p.centre[1], 2.1, 1e-15);
  EXPECT_NEAR(p.rotation[0][1], -1.0, 1e-15); // 90 degrees about z: x -> y
  EXPECT_EQ(p.angular_velocity, (Vec3{0, 0, 0}));
  // Halfway along the first segment: 0.2 m along, 45 degrees about z, turning at 45 deg/s.
  p = pose_at(keys, origin, 2.0);
  EXPECT_NEAR(p.centre[0], 1.2, 1e-15);
  EXPECT_NEAR(p.velocity[0], 0.2, 1e-15);
  EXPECT_NEAR(p.rotation[0][0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(p.angular_velocity[2], 45 * M_PI / 180, 1e-14);
  EXPECT_NEAR(p.angular_velocity[0], 0, 1e-15);
  // Turning about x after a turn about z: omega is still the x axis rate (fixed axes, x first).
  const std::vector<ColliderKey> tilt = {{0, {}, {0, 0, 30}}, {1, {}, {60, 0, 30}}};
  p = pose_at(tilt, origin, 0.5);
  const double w = 60 * M_PI / 180;
  // R = Rz(30) Rx(t): omega = Rz(30) (w, 0, 0).
  EXPECT_NEAR(p.angular_velocity[0], w * std::cos(M_PI / 6), 1e-13);
  EXPECT_NEAR(p.angular_velocity[1], w * std::sin(M_PI / 6), 1e-13);
  EXPECT_NEAR(p.angular_velocity[2], 0, 1e-13);
}

// The box pushed at 0.3 m/s through still water: no fluid particle ever inside it (checked at
// every 10 ms), the water ahead of it and behind it dragged along (its mean x velocity against the
// same tank with the box at rest), and work done on the water (kinetic energy above the static
// tank's).
TEST(MovingColliders, PushedBoxKeepsFluidOutAndDragsIt) {
  Solver moving(pushed_box(true)), still(pushed_box(false));
  const double half = 0.025, u = 0.3;
  double drag = 0, still_drag = 0;
  int samples = 0;
  for (int k = 1; k <= 60; ++k) {
    const double t = 0.01 * k;
    moving.advance_to(t);
    still.advance_to(t);
    const double along = std::clamp((t - 0.15) / 0.5, 0.0, 1.0) * 0.15;
    const Vec3 centre{0.1 + along, 0.06, 0.03};
    ASSERT_EQ(inside_box(moving.positions(), centre, half - 0.1 * kSpacing), 0) << "t = " << t;
    if (t < 0.35 || t > 0.6) continue;
    // The water ahead of the box and behind it, in its band of height (above and below it the
    // water displaced flows back: the box fills most of the tank's depth in z).
    auto mean_vx = [&](const Solver& s) {
      const std::vector<Vec3> x = s.positions(), v = s.velocities();
      double sum = 0;
      int n = 0;
      for (std::size_t i = 0; i < x.size(); ++i)
        if (std::abs(x[i][0] - centre[0]) < 3 * half && std::abs(x[i][1] - centre[1]) < half)
          sum += v[i][0], ++n;
      return sum / n;
    };
    drag += mean_vx(moving);
    still_drag += mean_vx(still);
    ++samples;
  }
  drag /= samples, still_drag /= samples;
  EXPECT_GT(drag - still_drag, 0.1 * u) << drag << " " << still_drag;
  EXPECT_LT(drag, u);
  EXPECT_GT(moving.stats().kinetic_energy, 1.5 * still.stats().kinetic_energy);
  EXPECT_EQ(moving.counters().wall_clamps, still.counters().wall_clamps);
}

// A gate holding a column is lifted at 1 m/s: the column stands while the gate is down, and runs
// out once it is up; its front probe shows it. The gate is the unit box scaled to 0.25 m (a
// collider's scale is uniform), its face 5 mm from the column, lifted 0.3 m from t = 0.15 s.
TEST(MovingColliders, LiftedGateReleasesTheColumn) {
  const Scene scene = parse_scene(R"({"name": "gate", "particle_spacing": 0.01,
      "container": {"min": [0, 0, 0], "max": [0.6, 0.3, 0.04]},
      "fluid": [{"box": {"min": [0, 0, 0], "max": [0.1, 0.2, 0.04]}}],
      "material": {"rest_density": 1000, "viscosity": 0.001, "density_error": 0.01},
      "effects": ["gravity", "pressure", "viscosity", "walls"],
      "colliders": [{"mesh": ")" + mesh("box.obj") +
                                      R"(", "scale": 0.25, "translation": [0.23, 0.125, 0.02],
         "motion": [{"time": 0.15}, {"time": 0.45, "translation": [0, 0.3, 0]}]}],
      "probe_rate": 100, "probes": [{"name": "front", "type": "front", "axis": "x"}],
      "time": {"duration": 0.5, "fps": 20}})",
                                  "gate.json");
  Solver solver(scene);
  std::vector<ProbeSample> front = solver.start_probes();
  const AdvanceReport report = solver.advance_to(0.5);
  front.insert(front.end(), report.probe_samples.begin(), report.probe_samples.end());
  ASSERT_EQ(front.size(), 51u);
  for (const ProbeSample& s : front) {
    if (s.time <= 0.15 + 1e-9) { // held: the front stays at the gate's face
      EXPECT_LT(s.values[0], 0.105 + 1e-9) << s.time;
    }
  }
  // Released: at 0.5 s the surge is past the gate's far face (x = 0.355).
  EXPECT_GT(front.back().values[0], 0.36);
  // Nothing got inside the gate (the guard would have counted it), nothing escaped.
  EXPECT_EQ(solver.stats().escaped, 0u);
}

// A piston wave maker: a block at the tank's end moved 1.5 cm back and forth at 2.5 Hz (keys
// every quarter period) makes waves that a height gauge 0.25 m away sees: crests and troughs
// against the same tank with the piston at rest.
TEST(MovingColliders, PistonMakesWaves) {
  auto tank = [&](bool moving) {
    std::string motion;
    if (moving) {
      motion = R"(, "motion": [)";
      for (int k = 0; k <= 8; ++k) {
        const double x = k % 4 == 1 ? 0.015 : k % 4 == 3 ? -0.015 : 0.0;
        motion += std::string(k ? ", " : "") + R"({"time": )" + std::to_string(0.1 * k) +
                  R"(, "translation": [)" + std::to_string(x) + ", 0, 0]}";
      }
      motion += "]";
    }
    return parse_scene(R"({"name": "piston", "particle_spacing": 0.01,
        "container": {"min": [0, 0, 0], "max": [0.5, 0.2, 0.03]},
        "fluid": [{"box": {"min": [0.06, 0, 0], "max": [0.5, 0.08, 0.03]}}],
        "material": {"rest_density": 1000, "viscosity": 0.001, "density_error": 0.01},
        "effects": ["gravity", "pressure", "viscosity", "walls"],
        "colliders": [{"mesh": ")" +
                           mesh("box.obj") +
                           R"(", "scale": 0.1, "translation": [0.0, 0.05, 0.015])" + motion +
                           R"(}],
        "probe_rate": 100, "probes": [{"name": "H", "type": "height", "at": [0.3, 0, 0.015]}],
        "time": {"duration": 0.8, "fps": 10}})",
                       "piston.json");
  };
  // The gauge's signal with the piston moving, less the same tank's with it at rest (both settle
  // alike from the same start: what differs is the piston's waves).
  auto gauge = [](const Scene& scene) {
    Solver solver(scene);
    std::vector<double> h;
    for (const ProbeSample& s : solver.advance_to(0.8).probe_samples)
      h.push_back(s.values[0]);
    return h;
  };
  const std::vector<double> waves = gauge(tank(true)), calm = gauge(tank(false));
  ASSERT_EQ(waves.size(), calm.size());
  double square = 0;
  int sign_changes = 0, n = 0;
  double last = 0;
  for (std::size_t k = 20; k < waves.size(); ++k) { // after the first wave has arrived
    const double d = waves[k] - calm[k];
    square += d * d, ++n;
    if (std::abs(d) > 0.002) {
      if (last != 0 && (d > 0) != (last > 0)) ++sign_changes;
      last = d;
    }
  }
  const double rms = std::sqrt(square / n);
  EXPECT_GT(rms, 0.003) << rms;      // the stroke is 3 cm in 8 cm of water
  EXPECT_GE(sign_changes, 2) << rms; // crests and troughs pass the gauge
}

// A run restored from a checkpoint taken mid-push continues bit for bit (the pose is a function of
// the time; the boundary is re-placed on restore), with WCSPH and with DFSPH.
TEST(MovingColliders, CheckpointMidMotionContinuesBitIdentically) {
  for (const char* solver_kind : {"wcsph", "dfsph"}) {
    Scene scene = pushed_box(true, 0.02);
    if (std::string(solver_kind) == "dfsph") {
      scene.solver.pressure_solver = PressureSolverKind::dfsph;
      scene.material.stiffness = scene.material.speed_of_sound = 0;
      scene.material.stiffness_source.clear();
      scene.time.force_factor = kDfsphForceFactor;
    }
    Solver a(scene);
    a.advance_to(0.06);
    const std::vector<char> state = a.checkpoint();
    Solver b(scene);
    b.restore(state);
    a.advance_to(0.1);
    b.advance_to(0.1);
    EXPECT_EQ(a.positions(), b.positions()) << solver_kind;
    EXPECT_EQ(a.velocities(), b.velocities()) << solver_kind;
    EXPECT_EQ(a.boundary_positions(), b.boundary_positions()) << solver_kind;
  }
}

TEST(MovingColliders, MotionKeysAreChecked) {
  auto refuse = [](const std::string& motion, const std::string& expected) {
    try {
      parse_scene(R"({"name": "m", "particle_spacing": 0.02,
          "container": {"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]},
          "fluid": [{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}],
          "material": {"rest_density": 1000, "speed_of_sound": 20},
          "effects": ["gravity", "pressure", "walls"],
          "colliders": [{"mesh": ")" +
                      mesh("box.obj") +
                      R"(", "scale": 0.05, "translation": [0.3, 0.3, 0.3], "motion": )" + motion +
                      "}]}",
                  "m.json");
      ADD_FAILURE() << "accepted " << motion;
    } catch (const tait::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refuse("[]", "m.json: colliders[0].motion: expected a non-empty array");
  refuse(R"([{"translation": [0, 0, 0]}])", "colliders[0].motion[0].time: required key");
  refuse(R"([{"time": 1}, {"time": 1}])", "colliders[0].motion[1].time: 1 s does not come after");
  refuse(R"([{"time": -1}])", "colliders[0].motion[0].time: must not be negative");
  refuse(R"([{"time": 0, "rotate": [0, 0, 0]}])", "colliders[0].motion[0].rotate: unknown key");
}
