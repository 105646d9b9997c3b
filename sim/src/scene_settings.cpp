// The scene's settings: time stepping, the numerical method, the memory check before anything is
// allocated, and the reconstruction block read by `tait run`.
#include "scene_reader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "tait/errors.h"
#include "tait/numbers.h"

namespace tait::sim::scene_parse {

// Peak memory of a run per particle, bytes, for the up-front check that a scene fits in memory
// (a typo in the spacing would otherwise fail late with bad_alloc, or be killed by the OOM
// killer, after minutes of sampling). Fluid: the solver's columns and grid (106 bytes in float,
// 167 in double, measured at 130k particles, docs/scene-format.md "Precision") plus the initial
// lattice sample (2 x 24 bytes) and one cache frame being written (48 bytes), rounded up.
constexpr double kFluidBytesFloat = 210;
constexpr double kFluidBytesDouble = 270;
// DFSPH's neighbour lists and stored gradient factors on top (neighbour_lists.h, dfsph_passes.h:
// 2 bytes of index and one Real of gradient per listed pair, ~32 pairs per particle, plus the
// factor, the solve's scratch and its four state columns), measured at 130k particles in
// run.json's memory_bytes: 328 against WCSPH's 106 B per particle in float, 535 against 167 in
// double; rounded up.
constexpr double kDfsphExtraBytesFloat = 230;
constexpr double kDfsphExtraBytesDouble = 370;
// Boundary (wall) particles: position and volume columns, their grid, and the initial sample.
constexpr double kBoundaryBytes = 64;
// Frame numbers are int; more than 10^7 frames (3.8 days at 30 fps) is surely a typo.
constexpr double kMaxFrames = 1e7;
// Support radius limits in spacings: below 1.5 a particle has too few neighbours for the kernel
// sums to mean anything; above 4 the cost grows with the cube for no accuracy a WCSPH step uses.
constexpr double kMinSupportSpacings = 1.5;
constexpr double kMaxSupportSpacings = 4.0;

void parse_time(const ObjectReader& top, Scene& s, const std::string& file) {
  if (s.solver.pressure_solver == PressureSolverKind::dfsph)
    s.time.force_factor = kDfsphForceFactor;
  if (!top.has("time")) return;
  const ObjectReader t =
      top.object("time", {"duration", "fps", "cfl", "force_factor", "viscous_factor",
                          "capillary_factor", "dt_min", "dt_max"});
  TimeSettings& ts = s.time;
  ts.duration = t.number("duration", ts.duration);
  require(ts.duration > 0, file, "time.duration", "must be positive (s)");
  ts.fps = t.number("fps", ts.fps);
  require(ts.fps > 0, file, "time.fps", "must be positive (frames per second)");
  require(ts.duration * ts.fps <= kMaxFrames, file, "time",
          "duration * fps = " + format_number(ts.duration * ts.fps) + " frames, more than " +
              format_number(kMaxFrames));
  require(ts.frame_count() >= 2, file, "time",
          "duration * fps must give at least one frame after frame 0");
  ts.cfl = t.number("cfl", ts.cfl);
  require(ts.cfl > 0 && ts.cfl <= 1, file, "time.cfl", "must lie in (0, 1]");
  ts.force_factor = t.number("force_factor", ts.force_factor);
  require(ts.force_factor > 0 && ts.force_factor <= 1, file, "time.force_factor",
          "must lie in (0, 1]");
  ts.viscous_factor = t.number("viscous_factor", ts.viscous_factor);
  require(ts.viscous_factor > 0 && ts.viscous_factor <= 1, file, "time.viscous_factor",
          "must lie in (0, 1]");
  ts.capillary_factor = t.number("capillary_factor", ts.capillary_factor);
  require(ts.capillary_factor > 0 && ts.capillary_factor <= 1, file, "time.capillary_factor",
          "must lie in (0, 1]");
  ts.dt_min = t.number("dt_min", ts.dt_min);
  require(ts.dt_min > 0, file, "time.dt_min", "must be positive (s)");
  ts.dt_max = t.number("dt_max", ts.dt_max);
  require(ts.dt_max >= ts.dt_min, file, "time.dt_max", "must be at least time.dt_min (s)");
}

namespace {

// DFSPH's keys: its tolerances and iteration caps, refused with WCSPH.
void parse_dfsph_settings(const ObjectReader& v, Scene& s, const std::string& file) {
  SolverSettings& ss = s.solver;
  const bool dfsph = ss.pressure_solver == PressureSolverKind::dfsph;
  for (const char* key : {"density_tolerance", "divergence_tolerance", "max_density_iterations",
                          "max_divergence_iterations"})
    require(dfsph || !v.has(key), file, std::string("solver.") + key,
            "belongs to solver.pressure_solver \"dfsph\"; WCSPH's accuracy is "
            "material.density_error");
  if (dfsph)
    require(ss.pressure_form == PressureForm::density_weighted, file, "solver.pressure_force",
            "DFSPH applies its pressure in the density-weighted form (Bender & Koschier 2017); "
            "\"average\" is WCSPH's");
  ss.density_tolerance = v.number("density_tolerance", ss.density_tolerance);
  require(ss.density_tolerance > 0 && ss.density_tolerance < 0.1, file, "solver.density_tolerance",
          "must lie in (0, 0.1) (a fraction, 0.001 = 0.1%)");
  ss.divergence_tolerance = v.number("divergence_tolerance", ss.divergence_tolerance);
  require(ss.divergence_tolerance > 0 && ss.divergence_tolerance < 0.1, file,
          "solver.divergence_tolerance", "must lie in (0, 0.1) (a fraction per step)");
  auto count = [&](const char* key, int fallback) {
    const double n = v.number(key, fallback);
    require(n >= 1 && n <= 10000 && n == std::floor(n), file, std::string("solver.") + key,
            "must be a whole number of iterations from 1 to 10000");
    return static_cast<int>(n);
  };
  ss.max_density_iterations = count("max_density_iterations", ss.max_density_iterations);
  ss.max_divergence_iterations = count("max_divergence_iterations", ss.max_divergence_iterations);
}

} // namespace

void parse_solver(const ObjectReader& top, Scene& s, const std::string& file) {
  if (!top.has("solver")) return;
  const ObjectReader v =
      top.object("solver", {"kernel", "pressure_force", "precision", "support_radius",
                            "pressure_solver", "density_tolerance", "divergence_tolerance",
                            "max_density_iterations", "max_divergence_iterations"});
  SolverSettings& ss = s.solver;
  ss.kernel = v.string("kernel", "cubic_spline", false, {"cubic_spline", "muller"}) == "muller"
                  ? KernelFamily::muller
                  : KernelFamily::cubic_spline;
  ss.pressure_form = v.string("pressure_force", "density_weighted", false,
                              {"average", "density_weighted"}) == "average"
                         ? PressureForm::average
                         : PressureForm::density_weighted;
  ss.precision = v.string("precision", "float", false, {"float", "double"}) == "double"
                     ? Precision::double_precision
                     : Precision::single_precision;
  ss.support_radius = v.number("support_radius", ss.support_radius);
  require(ss.support_radius >= kMinSupportSpacings && ss.support_radius <= kMaxSupportSpacings,
          file, "solver.support_radius",
          "must lie in [" + format_number(kMinSupportSpacings) + ", " +
              format_number(kMaxSupportSpacings) + "] particle spacings");
  ss.pressure_solver = v.string("pressure_solver", "wcsph", false, {"wcsph", "dfsph"}) == "dfsph"
                           ? PressureSolverKind::dfsph
                           : PressureSolverKind::wcsph;
  parse_dfsph_settings(v, s, file);
}

void check_memory(const Scene& s, double fluid_volume, const std::string& file) {
  const double dx = s.particle_spacing;
  double fluid = fluid_volume / (dx * dx * dx);
  for (const Emitter& em : s.emitters)
    fluid += double(em.max_particles);
  double boundary = 0;
  if (s.effects.has(Effect::walls)) {
    double n[3];
    for (int a = 0; a < 3; ++a)
      n[a] = (s.container_max[a] - s.container_min[a]) / dx + 1;
    boundary = 2 * (n[0] * n[1] + n[1] * n[2] + n[0] * n[2]);
  }
  const bool in_double = s.solver.precision == Precision::double_precision;
  double per_fluid = in_double ? kFluidBytesDouble : kFluidBytesFloat;
  if (s.solver.pressure_solver == PressureSolverKind::dfsph)
    per_fluid += in_double ? kDfsphExtraBytesDouble : kDfsphExtraBytesFloat;
  const double needed = fluid * per_fluid + boundary * kBoundaryBytes;
  const std::string count =
      "the fluid blocks would hold about " + format_number(fluid) + " particles" +
      (boundary > 0 ? " and the walls about " + format_number(boundary) : std::string());
  const double available = available_memory_bytes();
  require(available <= 0 || needed <= available, file, "particle_spacing",
          count + ", which needs about " + format_gigabytes(needed) + " GB of memory; " +
              format_gigabytes(available) + " GB are available");
  require(fluid <= kMaxParticles && boundary <= kMaxParticles, file, "particle_spacing",
          count + ", more than the " + format_number(kMaxParticles) +
              " that int32 particle ids can number");
}

void parse_reconstruction(const json& top, Scene& s, const std::string& file) {
  const auto it = top.find("reconstruction");
  if (it == top.end()) return;
  require(it->is_object(), file, "reconstruction", "expected an object, got " + type_name(*it));
  s.reconstruction = it->dump();
}

} // namespace tait::sim::scene_parse
