// The impacts sweep: the violent hard cases (data/scenes/impact_*.json, the scenes of
// tests/hard_cases) with both pressure solvers at several spacings and, at the coarsest, several
// CFL numbers. What it measures is what the fastest fluid is: a few particles squeezed out of
// the fluid would be the same few at every spacing (their share of the mass falling as the
// spacing refines), a jet the flow resolves keeps its share of the mass. Every step is looked at
// (an impact's peaks fall between frames). Writes impacts.csv, one row per case.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>

#include "study/study_dam_break.h"
#include "tait/timing.h"

namespace tait::study::internal {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The share of the fluid whose speed the `speed_fastest_1pct` column reports: the speed exceeded by
// 1% of the particles, the fastest step's. A share, not a count, so that it means the same mass at
// every spacing; 1%, so that it is at least 9 particles at the coarsest spacing (900-2,250).
constexpr double kFastShare = 0.01;

struct ImpactOutcome {
  std::size_t fluid = 0;
  std::uint64_t steps = 0;
  double wall_seconds = 0;
  double bound = 0;                ///< m/s, 3 (v0 + sqrt(2 g h_tank))
  double peak_speed = 0;           ///< m/s, after any step
  double share_speed = 0;          ///< m/s, max over steps of the speed exceeded by kFastShare
  std::size_t above_at_once = 0;   ///< most particles above the bound after one step
  std::size_t above_ever = 0;      ///< particles that were above the bound after some step
  double peak_density_error = 0;   ///< max over steps of max(rho / rho0) - 1
  double kinetic_energy_ratio = 0; ///< KE at the end / KE at the start
};

// The bound on the fastest particle: 3 x (the fastest initial speed + the free-fall speed
// over the tank's height), as tests/hard_cases/hard_sim_support.h checks it.
double speed_bound(const sim::Scene& scene) {
  double v0 = 0;
  for (const sim::FluidBlock& block : scene.fluid) {
    const sim::Vec3& v = block.velocity;
    v0 = std::max(v0, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  const sim::Vec3& g = scene.gravity;
  const double g_norm = std::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
  const double height = scene.container_max[1] - scene.container_min[1];
  return 3.0 * (v0 + std::sqrt(2.0 * g_norm * height));
}

ImpactOutcome run_impact(const sim::Scene& scene) {
  ImpactOutcome o;
  sim::Solver solver(scene);
  o.fluid = solver.fluid_count();
  o.bound = speed_bound(scene);
  const double ke0 = solver.stats().kinetic_energy, rho0 = scene.material.rest_density;
  std::vector<char> was_above(o.fluid, 0);
  std::vector<double> speeds;
  const double end = scene.time.duration;
  while (solver.time() < end) {
    const auto start = Clock::now();
    solver.step(end - solver.time());
    o.wall_seconds += seconds_since(start);
    const std::vector<sim::Vec3> v = solver.velocities();
    const std::vector<std::int32_t> ids = solver.ids();
    speeds.resize(v.size());
    std::size_t above = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      speeds[i] = std::sqrt(v[i][0] * v[i][0] + v[i][1] * v[i][1] + v[i][2] * v[i][2]);
      if (speeds[i] <= o.bound) continue;
      ++above;
      char& seen = was_above[static_cast<std::size_t>(ids[i])];
      o.above_ever += seen ? 0 : 1;
      seen = 1;
    }
    o.above_at_once = std::max(o.above_at_once, above);
    if (speeds.empty()) continue;
    const std::size_t k = static_cast<std::size_t>(kFastShare * double(speeds.size()));
    std::nth_element(speeds.begin(), speeds.begin() + k, speeds.end(), std::greater<double>());
    o.share_speed = std::max(o.share_speed, speeds[k]);
    o.peak_speed =
        std::max(o.peak_speed, *std::max_element(speeds.begin(), speeds.begin() + k + 1));
    for (double rho : solver.densities())
      o.peak_density_error = std::max(o.peak_density_error, rho / rho0 - 1.0);
  }
  o.steps = solver.steps();
  o.kinetic_energy_ratio = ke0 > 0 ? solver.stats().kinetic_energy / ke0 : kNaN;
  return o;
}

} // namespace

std::vector<std::string> impacts(const StudySettings& settings, const SolverPlan& plan) {
  CsvTable table{{"scene", "solver", "spacing", "cfl", "fluid", "steps", "wall_seconds", "bound",
                  "peak_speed", "peak_over_bound", "speed_fastest_1pct", "above_bound_at_once",
                  "above_bound_ever", "above_bound_share", "peak_density_error",
                  "kinetic_energy_ratio"},
                 {}};
  for (const std::string& name : plan.impact_scenes) {
    const std::string path =
        (fs::path(settings.source_dir) / "data" / "scenes" / (name + ".json")).string();
    const std::string text = read_text(path);
    for (const std::string solver : {"wcsph", "dfsph"}) {
      // Each spacing at the scene's CFL number, then the other CFL numbers at the scene's spacing.
      std::vector<std::pair<double, double>> cases; // (spacing scale, cfl; NaN = the scene's)
      for (double scale : plan.impact_spacing_scales)
        cases.push_back({scale, kNaN});
      for (double cfl : plan.impact_cfl_numbers)
        cases.push_back({1.0, cfl});
      for (const auto& [scale, cfl] : cases) {
        json doc = json::parse(text);
        doc["particle_spacing"] = doc.at("particle_spacing").get<double>() * scale;
        if (!std::isnan(cfl)) doc["time"]["cfl"] = cfl;
        apply_pressure_solver(doc, PressureSolverChoice{solver});
        const sim::Scene scene = sim::parse_scene(doc.dump(), path + " (study variant)");
        const ImpactOutcome o = run_impact(scene);
        const double share = o.fluid ? double(o.above_ever) / double(o.fluid) : kNaN;
        log_line(settings, "impacts: " + name + " " + solver + " spacing " +
                               cell(scene.particle_spacing) + " cfl " + cell(scene.time.cfl) +
                               ": fastest " + fixed(o.peak_speed, 1) + " m/s (bound " +
                               fixed(o.bound, 1) + "), " + std::to_string(o.above_ever) + " of " +
                               std::to_string(o.fluid) + " particles above it, " +
                               fixed(o.wall_seconds, 1) + " s");
        table.rows.push_back(
            {name, solver, cell(scene.particle_spacing), cell(scene.time.cfl),
             std::to_string(o.fluid), std::to_string(o.steps), cell(o.wall_seconds), cell(o.bound),
             cell(o.peak_speed), cell(o.peak_speed / o.bound), cell(o.share_speed),
             std::to_string(o.above_at_once), std::to_string(o.above_ever), cell(share),
             cell(o.peak_density_error), cell(o.kinetic_energy_ratio)});
      }
    }
  }
  const std::string out = out_path(settings, "impacts.csv");
  write_csv(out, table);
  return {out};
}

} // namespace tait::study::internal
