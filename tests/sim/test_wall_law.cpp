// The law of the wall (effect wall_law): Spalding's formula and its inverse against the
// sublayer and log-law limits, the shear on a sliding slab against the continuum integral of
// the law's shear over the floor, the slip faces and the scene keys.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "tait/errors.h"
#include "tait/numbers.h"
#include "tait/sim/kernels.h"
#include "tait/sim/solver.h"
#include "tait/sim/wall_law.h"
#include "test_helpers.h"

using namespace tait;
using namespace tait::sim;
using namespace tait::sim::testing;

TEST(WallLaw, FrictionVelocityInvertsSpaldingsFormula) {
  // Pick u+ and u_tau, build the speed and distance they mean; the inverse must return u_tau.
  const double nu = 1e-6, u_tau = 0.05;
  for (double u_plus : {0.3, 3.0, 11.0, 25.0, 40.0}) {
    const double y_plus = spalding_y_plus(u_plus);
    const double speed = u_plus * u_tau, distance = y_plus * nu / u_tau;
    EXPECT_NEAR(wall_friction_velocity(speed, distance, nu), u_tau, 1e-9 * u_tau) << u_plus;
  }
  EXPECT_EQ(wall_friction_velocity(0.0, 1e-3, nu), 0.0);
}

TEST(WallLaw, MeetsTheSublayerAndTheLogLaw) {
  const WallLawConstants law;
  // Viscous sublayer: u+ = y+, so tau_w = mu u / y (u_tau = sqrt(nu u / y)); Spalding's
  // correction there is of order (kappa u+)^4 e^(-kappa B) / 24, 1e-7 at y+ = 0.1.
  EXPECT_NEAR(spalding_y_plus(0.1), 0.1, 1e-6);
  const double nu = 1e-6, y = 1e-5, u = 1e-3; // y+ ~ 0.1
  EXPECT_NEAR(wall_friction_velocity(u, y, nu), std::sqrt(nu * u / y),
              1e-4 * std::sqrt(nu * u / y));
  // Log layer: at y+ = 1e4, u+ = ln(y+)/kappa + B within 0.5% (the formula's buffer terms are
  // e^(-kappa u+) smaller there).
  for (double y_plus : {1e3, 1e4}) {
    const double u_plus = std::log(y_plus) / law.kappa + law.intercept;
    EXPECT_NEAR(spalding_y_plus(u_plus) / y_plus, 1.0, 0.02) << y_plus;
  }
}

namespace {

// A slab of water 8 cm deep sliding along the floor at 1 m/s, clear of the end walls, filling
// the tank's width between slip faces z_min and z_max: only the floor shears it.
Scene slab(const std::string& shear_effects, const std::string& slip, bool dfsph = false) {
  return make_scene(R"(["gravity", "pressure", "viscosity", "walls")" + shear_effects + "]",
                    R"([{"box": {"min": [0.3, 0, 0], "max": [0.6, 0.08, 0.2]},
                         "velocity": [1, 0, 0]}])",
                    R"({"min": [0, 0, 0], "max": [1.2, 0.2, 0.2], "slip": )" + slip + "}",
                    dfsph ? R"({"rest_density": 1000, "viscosity": 0.001})"
                          : R"({"rest_density": 1000, "viscosity": 0.001, "speed_of_sound": 20})",
                    dfsph ? R"(, "solver": {"pressure_solver": "dfsph"})" : "");
}
constexpr double kSlideTime = 0.01; // s: the slab slows by ~1e-3 of its speed

double x_momentum_after(const Scene& scene, std::uint64_t* evaluations = nullptr) {
  Solver solver(scene);
  solver.advance_to(kSlideTime);
  if (evaluations) *evaluations = solver.counters().evaluations[effect_index(Effect::wall_law)];
  return solver.stats().momentum[0];
}

// The density kernel's mass on a plane at distance y from its centre: int W dA, by the
// midpoint rule in the plane's radius (an independent quadrature of kernels.h's spline).
double plane_mass(const CubicSpline<double>& w, double y) {
  const double H = w.radius;
  if (y >= H) return 0;
  const double reach = std::sqrt(H * H - y * y);
  constexpr int kSteps = 4000;
  double sum = 0;
  for (int k = 0; k < kSteps; ++k) {
    const double rho = (k + 0.5) * reach / kSteps;
    const double r = std::sqrt(rho * rho + y * y);
    sum += w.value(r * r, r) * 2 * pi_v<double> * rho * reach / kSteps;
  }
  return sum;
}

} // namespace

namespace {
void check_slab_drag(bool dfsph) {
  const Scene with = slab(R"(, "wall_law")", R"(["z_min", "z_max"])", dfsph);
  const Scene without = slab("", R"([])", dfsph);
  std::uint64_t evaluations = 0;
  const double p_with = x_momentum_after(with, &evaluations);
  const double p_without = x_momentum_after(without);
  EXPECT_GT(evaluations, 0u);
  const double force = (p_without - p_with) / kSlideTime; // N, the floor's drag

  // The oracle: a wet wall passes on the law's shear rho0 u_tau(U, y)^2 over its whole area,
  // averaged over the fluid layers in the kernel's reach with the kernel's mass w(y) on the
  // floor plane as the weight; y is a particle's height above the floor's boundary particles
  // (at y = 0) at the start, floored at half a spacing (effects/wall_law.h).
  Solver start(with);
  const std::vector<Vec3> x = start.positions();
  const CubicSpline<double> kernel(with.support_radius());
  const double s = with.particle_spacing, rho0 = with.material.rest_density;
  const double nu = with.material.viscosity / rho0;
  double lowest = 1e300;
  for (const Vec3& p : x)
    lowest = std::min(lowest, p[1]);
  double weighted_shear = 0, weight = 0, area = 0;
  for (const Vec3& p : x) {
    const double u_tau = wall_friction_velocity(1.0, std::max(p[1], 0.5 * s), nu);
    const double w = plane_mass(kernel, p[1]);
    weighted_shear += w * rho0 * u_tau * u_tau, weight += w;
    if (p[1] < lowest + 0.5 * s) area += s * s; // the bottom layer's footprint
  }
  const double expected = area * weighted_shear / weight;
  // ~ 1000 * 0.045^2 * 0.06 = 0.12 N. The tolerance covers the boundary lattice's kernel sums
  // against the plane integrals, and m / rho_i against m / rho0 near the floor.
  std::printf("[ wall law ] %s: floor drag %.5f N, the law's shear over the floor %.5f N\n",
              dfsph ? "dfsph" : "wcsph", force, expected);
  EXPECT_GT(expected, 0.0);
  EXPECT_NEAR(force / expected, 1.0, 0.05);
}
} // namespace

TEST(WallLaw, ShearOnASlidingSlabIsTheLawIntegratedOverTheFloor) {
  check_slab_drag(false);
  check_slab_drag(true);
}

TEST(WallLaw, SlipFacesGiveNoShearAndAbsentItCostsNothing) {
  // Every face slip: the law finds no wall and the run is the one without it, bit for bit.
  const std::string all = R"(["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"])";
  std::uint64_t evaluations = 0;
  EXPECT_EQ(x_momentum_after(slab(R"(, "wall_law")", all)), x_momentum_after(slab("", "[]")));
  x_momentum_after(slab("", "[]"), &evaluations);
  EXPECT_EQ(evaluations, 0u);
}

TEST(WallLaw, SceneKeysAreChecked) {
  const auto error_of = [](const std::string& effects, const std::string& container,
                           const std::string& material) {
    try {
      parse_scene(scene_json(effects, R"([{"box": {"min": [0, 0, 0], "max": [0.1, 0.1, 0.1]}}])",
                             container, material),
                  "s.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string box = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4]})";
  const std::string water = R"({"rest_density": 1000, "viscosity": 0.001, "speed_of_sound": 20})";
  const std::string inviscid = R"({"rest_density": 1000, "speed_of_sound": 20})";
  EXPECT_EQ(error_of(R"(["pressure", "walls", "wall_law"])", box, water), "");
  EXPECT_NE(error_of(R"(["pressure", "wall_law"])", box, water).find("list \"walls\""),
            std::string::npos);
  EXPECT_NE(error_of(R"(["pressure", "walls", "wall_law"])", box, inviscid)
                .find("s.json: material.viscosity: the effect \"wall_law\" is listed"),
            std::string::npos);
  const std::string slip = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "slip": ["z_min"]})";
  EXPECT_NE(
      error_of(R"(["pressure", "walls"])", slip, water)
          .find("container.slip: names faces without wall shear, but the effect \"wall_law\""),
      std::string::npos);
  EXPECT_EQ(error_of(R"(["pressure", "walls", "wall_law"])", slip, water), "");
  const std::string typo = R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "slip": ["z_mn"]})";
  EXPECT_NE(error_of(R"(["pressure", "walls", "wall_law"])", typo, water)
                .find("container.slip[0]: unknown face \"z_mn\""),
            std::string::npos);
  const std::string both =
      R"({"min": [0, 0, 0], "max": [0.4, 0.4, 0.4], "open": ["x_max"], "slip": ["x_max"]})";
  EXPECT_NE(error_of(R"(["pressure", "walls", "wall_law"])", both, water).find("\"x_max\" is open"),
            std::string::npos);
}
