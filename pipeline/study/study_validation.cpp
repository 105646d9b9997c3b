// The validation sweep spheric_test2: data/scenes/spheric_test2.json (Kleefsman et al. 2005) with
// WCSPH and DFSPH at the plan's spacings, its probes against the experiment's sensors P1 and P3
// (data/reference/kleefsman_2005_p1.csv, _p3.csv). Writes spheric_test2.csv (one row per case:
// impact time, first peak and plateau of each sensor, simulated and measured, and the targets)
// and spheric_test2_series.csv (the probes against time, dimensionless).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "study/study_dam_break.h"
#include "tait/errors.h"
#include "tait/sim/solver.h"
#include "tait/timing.h"

namespace tait::study::internal {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

// The experiment's scales: the column's height and the pressure and time it sets.
constexpr double kColumnHeight = 0.55; // H, m
constexpr double kGravity = 9.81;      // m/s^2
constexpr double kRho = 1000;          // kg/m^3
// The impact: the first time a sensor's p / (rho g H) rises through this level (linear between
// samples, in the data and in the run alike); above the dry sensor's noise (0.005-0.03 in the
// data), below the rise's middle.
constexpr double kImpactLevel = 0.25;
// The first peak: the largest p / (rho g H) within this long after the impact (T units: P1's
// measured peak comes 0.085 after its impact, P3's 0.16, and the pressure has halved by 0.6).
constexpr double kPeakWindow = 0.5;
// The plateau after the impact: its mean over T in [4, 9] (P1 measured 0.46-0.59 there, before the
// wave reflected from the far wall returns at T ~ 9.5).
constexpr double kPlateauFrom = 4.0, kPlateauTo = 9.0;
// The targets for P1: impact time within 3%, first peak within 25%, plateau within 15%.
constexpr double kImpactTarget = 0.03, kPeakTarget = 0.25, kPlateauTarget = 0.15;

struct Curve {
  std::vector<double> T, P;
};

Curve read_curve(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the reference data");
  Curve c;
  std::string line;
  std::getline(in, line); // T,P
  for (int number = 2; std::getline(in, line); ++number) {
    double T = 0, P = 0;
    char comma = 0;
    std::istringstream row(line);
    if (!(row >> T >> comma >> P) || comma != ',')
      throw InputError(path + ": line " + std::to_string(number) + ": expected T,P");
    c.T.push_back(T), c.P.push_back(P);
  }
  return c;
}

struct Reading {
  double impact = kNaN, peak = kNaN, plateau = kNaN;
};

// Impact, first peak and plateau mean (trapezoids over the samples in the window) of a curve.
Reading read_of(const Curve& c) {
  Reading r;
  for (std::size_t k = 1; k < c.T.size(); ++k)
    if (c.P[k - 1] < kImpactLevel && c.P[k] >= kImpactLevel) {
      r.impact =
          c.T[k - 1] + (kImpactLevel - c.P[k - 1]) / (c.P[k] - c.P[k - 1]) * (c.T[k] - c.T[k - 1]);
      break;
    }
  if (std::isnan(r.impact)) return r;
  for (std::size_t k = 0; k < c.T.size(); ++k)
    if (c.T[k] >= r.impact && c.T[k] <= r.impact + kPeakWindow)
      r.peak = std::isnan(r.peak) ? c.P[k] : std::max(r.peak, c.P[k]);
  double area = 0, span = 0;
  for (std::size_t k = 1; k < c.T.size(); ++k) {
    const double a = std::max(c.T[k - 1], kPlateauFrom), b = std::min(c.T[k], kPlateauTo);
    if (b <= a) continue;
    area += 0.5 * (c.P[k - 1] + c.P[k]) * (b - a), span += b - a;
  }
  // A window the run did not reach (the quick study's) has no plateau.
  if (span > 0.9 * (kPlateauTo - kPlateauFrom)) r.plateau = area / span;
  return r;
}

// The index of the scene's probe named `name`; InputError when the scene has none.
std::size_t probe_index(const sim::Scene& scene, const std::string& name) {
  for (std::size_t k = 0; k < scene.probes.size(); ++k)
    if (scene.probes[k].name == name) return k;
  throw InputError(scene.source + ": probes: the study needs a probe named " + name);
}

double relative(double sim, double exp) {
  return (sim - exp) / exp;
}

} // namespace

std::vector<std::string> spheric_test2(const StudySettings& settings, const SolverPlan& plan) {
  const fs::path scene_path =
      fs::path(settings.source_dir) / "data" / "scenes" / "spheric_test2.json";
  const std::string text = read_text(scene_path.string());
  const fs::path ref = fs::path(settings.source_dir) / "data" / "reference";
  const Curve exp_p1 = read_curve((ref / "kleefsman_2005_p1.csv").string());
  const Curve exp_p3 = read_curve((ref / "kleefsman_2005_p3.csv").string());
  const Reading ref1 = read_of(exp_p1), ref3 = read_of(exp_p3);
  const double time_scale = std::sqrt(kGravity / kColumnHeight); // T = t time_scale
  const double pressure_scale = kRho * kGravity * kColumnHeight;

  // The scene's sensors: each measured one as the fluid's Shepard average (pressure) and as the
  // wall's load (wall_pressure), against the same measured curve.
  struct Sensor {
    std::string probe;
    const Curve* measured;
    const Reading* reference;
  };
  const std::vector<Sensor> sensors = {{"P1", &exp_p1, &ref1},
                                       {"P3", &exp_p3, &ref3},
                                       {"P1_wall", &exp_p1, &ref1},
                                       {"P3_wall", &exp_p3, &ref3}};
  CsvTable summary{{"solver", "spacing", "fluid", "boundary", "wall_seconds", "simulated", "steps"},
                   {}};
  for (const Sensor& sensor : sensors)
    for (const char* what : {"impact", "peak", "plateau"})
      for (const char* suffix : {"", "_exp", "_error"})
        summary.columns.push_back(sensor.probe + "_" + what + suffix);
  for (const Sensor& sensor : sensors)
    if (sensor.measured == &exp_p1) // the targets are P1's
      for (const char* what : {"impact", "peak", "plateau"})
        summary.columns.push_back(sensor.probe + "_" + what + "_met");
  summary.columns.push_back("default");
  CsvTable series{{"solver", "spacing", "T"}, {}};
  const json shipped = json::parse(text);
  for (const json& probe : shipped.at("probes"))
    series.columns.push_back(probe.at("name").get<std::string>());
  // One case: its row of `table` and its samples in `samples_table`.
  auto run_case = [&](const std::string& solver, double spacing, bool wall_law, CsvTable& table,
                      CsvTable& samples_table) {
    json doc = shipped;
    doc["particle_spacing"] = spacing;
    doc["time"]["duration"] = plan.spheric_duration;
    PressureSolverChoice choice;
    choice.solver = solver;
    apply_pressure_solver(doc, choice);
    if (wall_law) doc["effects"].push_back("wall_law");
    // Parsed as the shipped file, so its mesh path resolves from data/scenes.
    const sim::Scene scene = sim::parse_scene(doc.dump(), scene_path.string());
    sim::Solver run(scene);
    std::vector<sim::ProbeSample> samples = run.start_probes();
    const auto start = Clock::now();
    const sim::AdvanceReport report = run.advance_to(plan.spheric_duration);
    const double wall = seconds_since(start);
    samples.insert(samples.end(), report.probe_samples.begin(), report.probe_samples.end());
    std::vector<Curve> curves(sensors.size());
    for (const sim::ProbeSample& s : samples) {
      const double T = s.time * time_scale;
      std::vector<std::string> row = {solver, cell(spacing), cell(T)};
      for (std::size_t k = 0; k < s.values.size(); ++k) {
        const bool pressure = scene.probes[k].type == sim::ProbeSpec::Type::pressure ||
                              scene.probes[k].type == sim::ProbeSpec::Type::wall_pressure;
        // Pressures as p / (rho g H), heights and fronts in m.
        row.push_back(cell(pressure ? s.values[k] / pressure_scale : s.values[k]));
      }
      samples_table.rows.push_back(row);
      for (std::size_t c = 0; c < sensors.size(); ++c) {
        const std::size_t k = probe_index(scene, sensors[c].probe);
        curves[c].T.push_back(T), curves[c].P.push_back(s.values[k] / pressure_scale);
      }
    }
    std::vector<std::string> row = {solver,
                                    cell(spacing),
                                    std::to_string(run.fluid_count()),
                                    std::to_string(run.boundary_count()),
                                    cell(wall),
                                    cell(plan.spheric_duration),
                                    std::to_string(report.steps)};
    std::vector<std::string> met;
    std::string line = "spheric_test2: " + solver + (wall_law ? " with wall_law" : "") + " at " +
                       cell(spacing) + " m, " + std::to_string(run.fluid_count()) + " particles, " +
                       fixed(wall, 1) + " s:";
    for (std::size_t c = 0; c < sensors.size(); ++c) {
      const Reading r = read_of(curves[c]), &e = *sensors[c].reference;
      const double errors[3] = {relative(r.impact, e.impact), relative(r.peak, e.peak),
                                relative(r.plateau, e.plateau)};
      const double values[3] = {r.impact, r.peak, r.plateau},
                   measured[3] = {e.impact, e.peak, e.plateau};
      const double targets[3] = {kImpactTarget, kPeakTarget, kPlateauTarget};
      for (int q = 0; q < 3; ++q) {
        row.push_back(cell(values[q]));
        row.push_back(cell(measured[q]));
        row.push_back(cell(errors[q]));
        if (sensors[c].measured == &exp_p1)
          met.push_back(yes_no(std::abs(errors[q]) <= targets[q]));
      }
      line += " " + sensors[c].probe + " impact " + fixed(r.impact, 3) + " peak " +
              fixed(r.peak, 2) + " plateau " + fixed(r.plateau, 3) + ";";
    }
    row.insert(row.end(), met.begin(), met.end());
    row.push_back(
        yes_no(!wall_law && solver == "wcsph" && same(spacing, shipped["particle_spacing"])));
    table.rows.push_back(row);
    log_line(settings, line + " measured P1 impact " + fixed(ref1.impact, 3) + " peak " +
                           fixed(ref1.peak, 2) + " plateau " + fixed(ref1.plateau, 3));
  };
  for (const std::string solver : {"wcsph", "dfsph"})
    for (double spacing : plan.spheric_spacings)
      run_case(solver, spacing, false, summary, series);
  // The law of the wall on the tank and the obstacle: the bed friction the column's front
  // measures (dam_break_front_wall_law.csv), on the flow that reaches the sensors.
  CsvTable wall_law = summary, wall_law_series = series;
  wall_law.rows.clear(), wall_law_series.rows.clear();
  for (const std::string solver : {"wcsph", "dfsph"})
    for (double spacing : plan.spheric_wall_law_spacings)
      run_case(solver, spacing, true, wall_law, wall_law_series);
  const std::string a = out_path(settings, "spheric_test2.csv");
  const std::string b = out_path(settings, "spheric_test2_series.csv");
  const std::string c = out_path(settings, "spheric_test2_wall_law.csv");
  const std::string d = out_path(settings, "spheric_test2_wall_law_series.csv");
  write_csv(a, summary);
  write_csv(b, series);
  write_csv(c, wall_law);
  write_csv(d, wall_law_series);
  return {a, b, c, d};
}

} // namespace tait::study::internal
