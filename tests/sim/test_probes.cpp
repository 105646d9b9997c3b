// Probes (scene "probes"): each measurement against a brute-force oracle on the same state, the
// hydrostatic tank's pressure and surface height against rho0 g depth, the sample times, and the
// scene keys' errors.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numeric>

#include "tait/errors.h"
#include "tait/sim/kernels.h"
#include "tait/sim/solver.h"
#include "test_helpers.h"

using namespace tait::sim;
using namespace tait::sim::testing;

namespace {

constexpr double kSpacing = 0.02;

// A 0.3 m tank filled 0.2 m deep, with one probe of each kind (and a dry one above the water).
std::string tank_probes(double rate) {
  return R"(, "probe_rate": )" + std::to_string(rate) + R"(, "probes": [
      {"name": "floor", "type": "pressure", "at": [0.15, 0.0, 0.15]},
      {"name": "mid", "type": "pressure", "at": [0.15, 0.1, 0.15]},
      {"name": "gauge", "type": "height", "at": [0.15, 0.0, 0.15]},
      {"name": "gauge_side", "type": "height", "at": [0.07, 0.3, 0.21]},
      {"name": "front_x", "type": "front", "axis": "x"},
      {"name": "front_y", "type": "front", "axis": "y"},
      {"name": "dry", "type": "pressure", "at": [0.15, 0.35, 0.15]},
      {"name": "floor_wall", "type": "wall_pressure", "at": [0.15, 0.0, 0.15]},
      {"name": "side_wall", "type": "wall_pressure", "at": [0.0, 0.1, 0.15]}])";
}

Scene tank(double rate,
           const std::string& block = R"([{"box": {"min": [0, 0, 0], "max": [0.3, 0.2, 0.3]}}])") {
  return make_scene(R"(["gravity", "pressure", "viscosity", "walls"])", block,
                    R"({"min": [0, 0, 0], "max": [0.3, 0.4, 0.3]})",
                    R"({"rest_density": 1000, "viscosity": 1.0, "speed_of_sound": 25})",
                    tank_probes(rate));
}

// Brute-force colour field and Shepard pressure over the solver's state (id order, world).
struct State {
  std::vector<Vec3> x;
  std::vector<double> rho, p;
  double mass = 0, H = 0;
  explicit State(const Solver& s)
      : x(s.positions()), rho(s.densities()), p(s.pressures()), mass(s.particle_mass()),
        H(s.support_radius()) {}
  double w(const Vec3& a, const Vec3& b) const {
    const CubicSplineSet<double> kernel(H);
    double r2 = 0;
    for (int k = 0; k < 3; ++k)
      r2 += (a[k] - b[k]) * (a[k] - b[k]);
    return r2 < H * H ? kernel.density(r2, std::sqrt(r2)) : 0.0;
  }
  double colour(const Vec3& at) const {
    double c = 0;
    for (std::size_t j = 0; j < x.size(); ++j)
      c += mass / rho[j] * w(at, x[j]);
    return c;
  }
  double shepard(const Vec3& at) const {
    double num = 0, den = 0;
    for (std::size_t j = 0; j < x.size(); ++j) {
      const double v = mass / rho[j] * w(at, x[j]);
      num += v * p[j];
      den += v;
    }
    return den > 0 ? num / den : 0.0;
  }
  // The fluid's normal force per area on the boundary particles within half a spacing of the
  // wall plane through `at` (normal n into the fluid), weighted by the 2-D cubic spline.
  double wall(const Vec3& at, const Vec3& n, const std::vector<Vec3>& boundary,
              const std::vector<double>& volumes, double rho0) const {
    const CubicSplineSet<double> kernel(H);
    const double sigma = 40.0 / (7.0 * M_PI * H * H);
    // The area per boundary volume: 2 pi int_0^H W(r) r dr (trapezoids, fine).
    double plane_integral = 0;
    const int n_r = 20000;
    for (int k = 0; k < n_r; ++k) {
      const double r = (k + 0.5) * H / n_r;
      plane_integral += 2 * M_PI * kernel.density(r * r, r) * r * H / n_r;
    }
    double load = 0, area = 0;
    for (std::size_t b = 0; b < boundary.size(); ++b) {
      Vec3 d{};
      double off = 0, d2 = 0;
      for (int k = 0; k < 3; ++k)
        d[k] = boundary[b][k] - at[k], off += d[k] * n[k], d2 += d[k] * d[k];
      const double in_plane = std::sqrt(std::max(d2 - off * off, 0.0)), q = in_plane / H;
      if (std::abs(off) > 0.5 * kSpacing || q >= 1) continue;
      const double weight =
          q <= 0.5 ? sigma * (6 * q * q * q - 6 * q * q + 1) : 2 * sigma * std::pow(1 - q, 3);
      double force = 0;
      for (std::size_t i = 0; i < x.size(); ++i) {
        Vec3 r{};
        double r2 = 0;
        for (int k = 0; k < 3; ++k)
          r[k] = x[i][k] - boundary[b][k], r2 += r[k] * r[k];
        if (r2 >= H * H || r2 <= 0) continue;
        const double g = kernel.gradient_factor(r2, std::sqrt(r2));
        const double c = mass * rho0 * volumes[b] * p[i] / (rho[i] * rho[i]) * g;
        force -= c * (r[0] * n[0] + r[1] * n[1] + r[2] * n[2]);
      }
      load += weight * force;
      area += weight * plane_integral * volumes[b];
    }
    return area > 0 ? load / area : 0.0;
  }
  // Largest coordinate along `axis` of the largest cluster linked at H, all pairs.
  double front(int axis, double spacing) const {
    std::vector<std::size_t> parent(x.size());
    std::iota(parent.begin(), parent.end(), 0);
    std::function<std::size_t(std::size_t)> find = [&](std::size_t i) {
      return parent[i] == i ? i : parent[i] = find(parent[i]);
    };
    for (std::size_t i = 0; i < x.size(); ++i)
      for (std::size_t j = i + 1; j < x.size(); ++j) {
        double r2 = 0;
        for (int k = 0; k < 3; ++k)
          r2 += (x[i][k] - x[j][k]) * (x[i][k] - x[j][k]);
        if (r2 < H * H) {
          const std::size_t a = find(i), b = find(j);
          parent[std::max(a, b)] = std::min(a, b);
        }
      }
    std::vector<std::size_t> size(x.size(), 0);
    std::size_t largest = 0;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (++size[find(i)] > size[largest]) largest = find(i);
    double f = -1e300;
    for (std::size_t i = 0; i < x.size(); ++i)
      if (find(i) == largest) f = std::max(f, x[i][axis]);
    return f + 0.5 * spacing;
  }
};

std::size_t column(const Scene& s, const std::string& name) {
  for (std::size_t k = 0; k < s.probes.size(); ++k)
    if (s.probes[k].name == name) return k;
  ADD_FAILURE() << "no probe " << name;
  return 0;
}

} // namespace

// Every probe of a state against the brute-force oracle: the Shepard pressure and the front
// exactly (float state, double sums), the gauge to its scan step (a quarter spacing).
TEST(Probes, MatchBruteForceOnTheSameState) {
  // A block off-centre with a detached droplet (the front must leave the droplet out).
  const Scene scene = tank(100, R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.16, 0.3]}},
                                    {"sphere": {"center": [0.27, 0.3, 0.15], "radius": 0.021}}])");
  Solver solver(scene);
  solver.advance_to(0.05); // moving, compressed here and there: not the lattice any more
  const std::vector<double> values = solver.probe_values();
  const State st(solver);
  // Pressure: the first sample of an interval is the mean of its steps; the state's own
  // pressure is what probe_values gives with no step since the last sample.
  Solver fresh(scene);
  const std::vector<ProbeSample> first = fresh.start_probes();
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(first[0].time, 0.0);
  const State st0(fresh);
  for (const char* name : {"floor", "mid", "dry"}) {
    const Vec3 at = scene.probes[column(scene, name)].at;
    EXPECT_NEAR(first[0].values[column(scene, name)], st0.shepard(at),
                1e-5 * std::abs(st0.shepard(at)) + 1e-6)
        << name;
  }
  EXPECT_EQ(first[0].values[column(scene, "dry")], 0.0);
  // The state at 0.05 s: the sample there was just taken, so probe_values holds the state's
  // own pressures (no step since). The Shepard average, and the walls' pressure: the fluid's force
  // on the floor's and the side wall's boundary particles.
  for (const char* name : {"floor", "mid"}) {
    const Vec3 at = scene.probes[column(scene, name)].at;
    EXPECT_NEAR(values[column(scene, name)], st.shepard(at), 1e-5 * std::abs(st.shepard(at)))
        << name;
    EXPECT_GT(st.shepard(at), 100.0) << name;
  }
  const std::vector<Vec3> boundary = solver.boundary_positions();
  const std::vector<double> volumes = solver.boundary_volumes();
  for (const auto& [name, n] :
       {std::pair{"floor_wall", Vec3{0, 1, 0}}, {"side_wall", Vec3{1, 0, 0}}}) {
    const double expected =
        st.wall(scene.probes[column(scene, name)].at, n, boundary, volumes, 1000.0);
    EXPECT_NEAR(values[column(scene, name)], expected, 1e-5 * std::abs(expected)) << name;
    EXPECT_GT(expected, 100.0) << name;
  }
  // Gauges: the highest y where the colour field is 1/2, found by a fine brute-force scan.
  for (const char* name : {"gauge", "gauge_side"}) {
    const Vec3 at = scene.probes[column(scene, name)].at;
    double top = 0;
    for (double y = 0.4 + st.H; y >= 0; y -= 0.001)
      if (st.colour({at[0], y, at[2]}) >= 0.5) {
        top = y;
        break;
      }
    EXPECT_NEAR(values[column(scene, name)], top, 0.25 * kSpacing) << name;
    EXPECT_GT(top, 0.1) << name;
  }
  for (int axis : {0, 1}) {
    const std::size_t k = column(scene, axis == 0 ? "front_x" : "front_y");
    EXPECT_NEAR(values[k], st.front(axis, kSpacing), 1e-6);
  }
  // The droplet is higher and farther along x than the block, and is left out of both fronts.
  EXPECT_LT(values[column(scene, "front_x")], 0.23);
  EXPECT_LT(values[column(scene, "front_y")], 0.2);
}

// The settled tank: the pressure probe at mid-depth reads rho0 g (surface - y) within 3%, the
// gauge the surface the particles' volume gives within half a spacing, the dry probe 0.
TEST(Probes, HydrostaticTankReadsRhoGDepth) {
  const Scene scene = tank(30);
  Solver solver(scene);
  std::vector<ProbeSample> samples = solver.start_probes();
  const AdvanceReport report = solver.advance_to(1.5);
  samples.insert(samples.end(), report.probe_samples.begin(), report.probe_samples.end());
  ASSERT_EQ(samples.size(), 46u); // 0, 1/30, ..., 1.5 s
  // Averaged over the last 0.6 s (the tank's slow sloshing mode, test_helpers.cpp).
  double mid = 0, gauge = 0, side = 0, floor = 0, floor_wall = 0, side_wall = 0;
  int n = 0;
  for (const ProbeSample& s : samples)
    if (s.time > 0.9 + 1e-9) {
      mid += s.values[column(scene, "mid")];
      floor += s.values[column(scene, "floor")];
      floor_wall += s.values[column(scene, "floor_wall")];
      side_wall += s.values[column(scene, "side_wall")];
      gauge += s.values[column(scene, "gauge")];
      side += s.values[column(scene, "gauge_side")];
      EXPECT_EQ(s.values[column(scene, "dry")], 0.0);
      ++n;
    }
  mid /= n, gauge /= n, side /= n, floor /= n, floor_wall /= n, side_wall /= n;
  const double g = 9.81, rho0 = 1000;
  // The surface: half a spacing above the centres of the top layer of particles (each stands
  // for a cube of one spacing; for a continuum half-space c = 1/2 lies exactly on its face).
  // The top layer: the particles within half a spacing of the highest one, at the last state.
  double highest = 0;
  for (const Vec3& x : solver.positions())
    highest = std::max(highest, x[1]);
  double top = 0;
  int layer = 0;
  for (const Vec3& x : solver.positions())
    if (x[1] > highest - 0.5 * kSpacing) top += x[1], ++layer;
  top /= layer;
  EXPECT_NEAR(gauge, top + 0.5 * kSpacing, 0.25 * kSpacing) << top;
  EXPECT_NEAR(side, top + 0.5 * kSpacing, 0.25 * kSpacing) << top;
  EXPECT_NEAR(mid / (rho0 * g * (gauge - 0.1)), 1.0, 0.03) << mid;
  // The floor carries the weight of the water above it: at rest (no wall friction, no viscous
  // stress) its pressure at the centre is g times the mass per area of the central column
  // (particles within 5 cm of the gauge's line in x and z), which the wall probe reads within 3%;
  // the side wall at y = 0.1 m feels rho0 g (surface - 0.1) within 5% (the surface from the
  // gauge). The fluid's own layer on the floor reads far more (the Shepard probe "floor": +40%).
  double column_mass = 0;
  for (const Vec3& x : solver.positions())
    if (std::abs(x[0] - 0.15) < 0.05 && std::abs(x[2] - 0.15) < 0.05)
      column_mass += solver.particle_mass();
  const double weight_per_area = column_mass * g / (0.1 * 0.1);
  EXPECT_NEAR(floor_wall / weight_per_area, 1.0, 0.03) << floor_wall << " " << weight_per_area;
  EXPECT_NEAR(side_wall / (rho0 * g * (gauge - 0.1)), 1.0, 0.05) << side_wall;
  EXPECT_GT(floor / weight_per_area, 1.2) << floor;
  for (std::size_t k = 0; k < samples.size(); ++k)
    EXPECT_EQ(samples[k].time, double(k) / 30.0); // each sample exactly at k / rate
}

// Samples land exactly on k / probe_rate between frames; with probe_rate = fps they coincide
// with the frames and cost no extra step (the state is the one without probes, bit for bit).
TEST(Probes, SamplesLandOnTheirTimesAndAtTheFrameRateCostNothing) {
  const Scene with = tank(30);
  Scene without = with;
  without.probes.clear();
  Solver a(with), b(without);
  a.start_probes();
  const AdvanceReport ra = a.advance_to(1.0 / 30), rb = b.advance_to(1.0 / 30);
  EXPECT_EQ(ra.steps, rb.steps);
  ASSERT_EQ(ra.probe_samples.size(), 1u);
  EXPECT_EQ(ra.probe_samples[0].time, 1.0 / 30);
  EXPECT_EQ(a.positions(), b.positions());
  EXPECT_TRUE(rb.probe_samples.empty());

  const Scene fast = tank(1000);
  Solver c(fast);
  c.start_probes();
  const AdvanceReport rc = c.advance_to(1.0 / 30);
  ASSERT_EQ(rc.probe_samples.size(), 33u); // 1, 2, ..., 33 ms
  for (std::size_t k = 0; k < rc.probe_samples.size(); ++k)
    EXPECT_EQ(rc.probe_samples[k].time, double(k + 1) / 1000.0);
  EXPECT_GE(rc.steps, 33u);
}

// A wall_pressure probe must sit on a wall: the solver refuses one in the open, naming it.
TEST(Probes, WallPressureOffAWallIsRefused) {
  const Scene scene = make_scene(R"(["gravity", "pressure", "walls"])",
                                 R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])",
                                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                                 R"({"rest_density": 1000, "speed_of_sound": 20})",
                                 R"(, "probes": [{"name": "W", "type": "wall_pressure",
                                      "at": [0.2, 0.05, 0.2]}])");
  try {
    Solver solver(scene);
    ADD_FAILURE() << "accepted a wall probe in the open";
  } catch (const tait::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("probes[0].at: \"W\" is not within half a spacing"),
              std::string::npos)
        << e.what();
  }
}

TEST(Probes, SceneKeysAreChecked) {
  auto refuse = [](const std::string& probes, const std::string& expected) {
    try {
      make_scene(R"(["gravity", "pressure", "walls"])",
                 R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                 R"({"rest_density": 1000, "speed_of_sound": 20})", probes);
      ADD_FAILURE() << "accepted " << probes;
    } catch (const tait::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
    }
  };
  refuse(R"(, "probes": [{"name": "a", "type": "presure", "at": [0, 0, 0]}])",
         "test.json: probes[0].type: \"presure\" is not one of");
  refuse(R"(, "probes": [{"name": "a", "type": "pressure"}])", "probes[0].at: required");
  refuse(R"(, "probes": [{"name": "a", "type": "front", "at": [0, 0, 0]}])",
         "probes[0].at: a front probe takes \"axis\"");
  refuse(R"(, "probes": [{"name": "a", "type": "front", "axis": "w"}])", "probes[0].axis");
  refuse(R"(, "probes": [{"name": "a", "type": "height", "at": [0, 0, 0], "axis": "x"}])",
         "probes[0].axis");
  refuse(R"(, "probes": [{"name": "a", "type": "height", "at": [0, 0, 0]},
                         {"name": "a", "type": "height", "at": [0.1, 0, 0]}])",
         "probes[1].name: \"a\" names another probe");
  refuse(R"(, "probes": [{"name": "a,b", "type": "height", "at": [0, 0, 0]}])", "probes[0].name");
  refuse(R"(, "probes": [{"name": "time", "type": "height", "at": [0, 0, 0]}])", "probes[0].name");
  refuse(R"(, "probes": [{"name": "a", "type": "pressure", "at": [0.2, 0.2, 0.9]}])",
         "probes[0].at[2]: 0.9 m lies outside the container");
  refuse(R"(, "probes": [{"name": "a", "type": "pressure", "at": [0, 0, 0], "rate": 5}])",
         "probes[0].rate: unknown key");
  refuse(R"(, "probe_rate": 10)", "probe_rate: must be at least time.fps = 30 Hz");
  refuse(R"(, "probes": {"name": "a"})", "probes: expected an array");
  // A gauge's y is free (the gauge spans the height); the default rate is 1 kHz.
  const Scene ok =
      make_scene(R"(["gravity", "pressure", "walls"])",
                 R"([{"box": {"min": [0, 0, 0], "max": [0.2, 0.2, 0.2]}}])",
                 R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})",
                 R"({"rest_density": 1000, "speed_of_sound": 20})",
                 R"(, "probes": [{"name": "H1", "type": "height", "at": [0.1, 7, 0.1]}])");
  EXPECT_EQ(ok.probe_rate, kDefaultProbeRate);
  ASSERT_EQ(ok.probes.size(), 1u);
  EXPECT_EQ(ok.probes[0].type, ProbeSpec::Type::height);
}
