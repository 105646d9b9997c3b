// Reconstruction sweeps of the study (issue 6, "Reconstruction sweeps"): voxel size x kernel
// (isotropic, Yu & Turk anisotropic, OpenVDB's particle surfacer) x anisotropic smoothing on/off
// on three inputs, written to reconstruction_voxel.csv:
//   sphere     a cubic-lattice ball of particles: signed volume error against the particles'
//              volume N m / rho0 = N dx^3, RMS distance of the vertices from the sphere of that
//              volume (the equivalent sphere, as tests/reconstruct/test_accuracy.cpp measures it);
//   box        a jittered block of lattice particles: volume error against the box the
//              particles fill, RMS distance of the vertices from that box's surface, and the
//              bumpiness of its flat top (RMS distance of the top-face vertices from their
//              least-squares plane);
//   dam_break  a mid-collapse frame of data/scenes/corner_dam_break_preview.json, simulated once
//              and cached in the output folder: volume error against N m / rho0, topology.
// Every case also records triangles, wall seconds of the reconstruction call (the fastest of
// repeated calls, more of them when one call is short) and the peak resident memory during the
// case (VmHWM, reset before each case).
//
// Lengths in the CSV are in particle spacings dx; volume_error is a signed fraction.
#include "study/study.h"

#include <malloc.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include "tait/cache/frame.h"
#include "tait/cache/lattice.h"
#include "tait/errors.h"
#include "tait/numbers.h"
#include "tait/reconstruct/openvdb_surfacer.h"
#include "tait/reconstruct/reconstruct.h"
#include "tait/sim/run.h"
#include "tait/sim/scene.h"
#include "tait/timing.h"

namespace tait::study {
namespace {

namespace fs = std::filesystem;
using cache::ParticleFrame;
using reconstruct::Kernel;
using reconstruct::ReconstructionSettings;
using reconstruct::SurfaceResult;
using reconstruct::TriangleMesh;

/// Name of the sweep (for settings.only) and stem of its CSV file.
constexpr const char* kSweepName = "reconstruction_voxel";

// --- the sweep ---------------------------------------------------------------------------------

/// Voxel edges swept, in spacings, coarse to fine: from the isotropic default (1) to a quarter
/// spacing, where the grid resolves the particles' own bumps and the cost grows ~ 1/voxel^3.
constexpr double kVoxelSizesFull[] = {1.0, 0.75, 0.5, 0.35, 0.25};
/// The quick study's voxel edges: the two ends of the shipped range; the shipped defaults (0.75
/// for aniso) are added to either list at run time, so every default is always measured.
constexpr double kVoxelSizesQuick[] = {1.0, 0.5};

/// Particle spacing of the analytic shapes, m. Any value gives the same results in spacings
/// (every reconstruction length is relative to dx); 2 cm is the scenes' own.
constexpr double kSpacing = 0.02;
/// Rest density of the analytic shapes, kg/m^3 (water; mass = rho0 dx^3, so N m / rho0 = N dx^3).
constexpr double kRho0 = 1000.0;

/// Sphere radius, spacings. Full: 20 (33,000 particles, enough work that seconds mean something
/// and a curvature radius well above the 4-spacing aniso support). Quick: 12, the radius of the
/// reconstruction tests (7,200 particles).
constexpr double kSphereRadiusFull = 20.0;
constexpr double kSphereRadiusQuick = 12.0;
/// Sphere centre off the lattice, in spacings (as the tests do), so the particle lattice and the
/// voxel lattice are not aligned and no voxel size is favoured by symmetry.
constexpr std::array<double, 3> kSphereCentre{3.1, -1.7, 2.3};

/// Jittered box, particles per axis (x, y, z). Full: 40 x 20 x 40 (32,000 particles, a top face
/// 30 x 30 spacings inside the margins). Quick: the tests' 24 x 16 x 24 (9,216 particles).
constexpr std::array<int, 3> kBoxFull{40, 20, 40};
constexpr std::array<int, 3> kBoxQuick{24, 16, 24};
/// Uniform jitter of each coordinate, +- spacings (the reconstruction tests' noise level: about
/// what a settled WCSPH surface shows).
constexpr double kBoxJitter = 0.25;
/// Seed of the jitter (fixed: the same box in every run).
constexpr unsigned kBoxSeed = 7;
/// Top-face vertices are those at least this far (spacings) from every side wall: beyond the
/// 4-spacing aniso support, so the rounded edges do not count as bumps.
constexpr double kTopFaceMargin = 5.0;
/// ... and within this band (spacings) below the particles' top, which excludes the sides and
/// bottom but keeps any vertex of the top however bumpy.
constexpr double kTopFaceBand = 4.0;

/// The dam-break frame's scene (looked up under data/scenes/) and the time of the frame, s:
/// 0.3 s into the corner dam break the column is half down and a surge front runs along the
/// floor towards the far walls (thin sheets, splash and a steep front: what a real frame asks).
constexpr const char* kDamBreakScene = "corner_dam_break_preview.json";
constexpr double kDamBreakTime = 0.3;
/// Particle spacing of the dam-break frame, m. Quick: the preview scene's own 2 cm (16,400
/// particles, ~20 s to simulate). Full: 1.25 cm (72,000 particles, a few minutes to simulate
/// once; later runs reuse the cached frame).
constexpr double kDamBreakSpacingQuick = 0.02;
constexpr double kDamBreakSpacingFull = 0.0125;

/// Repeat a case until its calls add up to this many seconds, and report the fastest call:
/// calls of tens of milliseconds are dominated by scheduling noise (and by other work on a
/// shared machine), while one call of a second or more is stable to a few percent.
constexpr double kRepeatBudgetSeconds = 1.0;
/// Most calls per case (the minimum of 7 short calls is stable to ~10% on a busy machine).
constexpr int kMaxRepeats = 7;

/// The columns of reconstruction_voxel.csv. The first ten are a contract (the study's tests and
/// report read them); the rest are extra detail.
const std::vector<std::string> kColumns = {"shape",
                                           "kernel",
                                           "smoothing",
                                           "voxel_size",
                                           "volume_error",
                                           "rms_distance",
                                           "bumpiness",
                                           "triangles",
                                           "seconds",
                                           "peak_memory_mb",
                                           "particles",
                                           "vertices",
                                           "closed",
                                           "manifold",
                                           "components",
                                           "mean_offset",
                                           "repeats",
                                           "seconds_median",
                                           "particles_per_second",
                                           "rss_before_mb",
                                           "peak_increase_mb",
                                           "memory_scope",
                                           "threads",
                                           "shipped_default",
                                           "detail"};

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// --- inputs --------------------------------------------------------------------------------------

/// An empty frame with the metadata of spacing dx (mass rho0 dx^3).
/// Looks for data/scenes/NAME: in the source tree when the settings name one, else in every
/// folder above the executable and above the working directory (a build tree inside the
/// repository, or the repository itself). Throws RunError when it is nowhere.
std::string find_scene_file(const std::string& source_dir, const std::string& name) {
  if (!source_dir.empty()) {
    const fs::path p = fs::path(source_dir) / "data" / "scenes" / name;
    if (fs::exists(p)) return p.string();
    throw RunError("study: " + p.string() + " not found");
  }
  std::vector<fs::path> starts;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) starts.push_back(exe.parent_path());
  starts.push_back(fs::current_path());
  for (fs::path dir : starts)
    for (; !dir.empty(); dir = dir.parent_path()) {
      const fs::path p = dir / "data" / "scenes" / name;
      if (fs::exists(p)) return p.string();
      if (dir == dir.parent_path()) break;
    }
  throw RunError("study: scene " + name +
                 " not found under data/scenes/ above the executable or the working directory "
                 "(name the source tree in StudySettings::source_dir)");
}

/// The dam-break frame at kDamBreakTime, at the given spacing: read from `cache_dir` when a
/// frame of the same scene (same hash) is there, else simulated and written there.
ParticleFrame dam_break_frame(const StudySettings& settings, double spacing) {
  const std::string& cache_dir = settings.out_dir;
  const auto& log = settings.log;
  const std::string path = find_scene_file(settings.source_dir, kDamBreakScene);
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in);
  doc["particle_spacing"] = spacing;
  const double fps = doc["time"].value("fps", 30.0);
  const int frame_index = static_cast<int>(std::lround(kDamBreakTime * fps));
  doc["time"]["duration"] = frame_index / fps; // the run ends at the frame we want
  const sim::Scene scene = sim::parse_scene(doc.dump(), path);

  std::ostringstream name;
  name << "reconstruction_dam_break_" << scene.name << "_dx" << spacing * 1000.0 << "mm_"
       << cache::frame_file_name(frame_index);
  const std::string frame_path = (fs::path(cache_dir) / name.str()).string();
  if (fs::exists(frame_path)) {
    try {
      const auto [meta, count] = cache::read_frame_header(frame_path);
      if (meta.scene_hash == scene.hash && meta.frame == frame_index && count > 0)
        return cache::read_frame(frame_path);
    } catch (const std::exception&) {
      // A damaged or foreign file: simulate again and replace it.
    }
  }
  sim::RunSettings run;
  run.max_frames = frame_index + 1;
  std::optional<ParticleFrame> wanted;
  run.on_frame = [&](const ParticleFrame& frame, const sim::FrameRecord& record) {
    if (record.frame == frame_index) wanted = frame;
  };
  const auto start = Clock::now();
  const sim::RunResult result = sim::run_simulation(scene, run);
  if (!wanted)
    throw RunError("study: " + path + ": the run ended before frame " +
                   std::to_string(frame_index));
  cache::write_frame(frame_path, *wanted);
  if (log) {
    std::ostringstream s;
    s << "reconstruction: simulated the dam-break frame " << frame_index << " ("
      << result.fluid_particles << " particles, t = " << wanted->meta.time << " s) in "
      << seconds_since(start) << " s -> " << frame_path;
    log(s.str());
  }
  return std::move(*wanted);
}

// --- error measures ------------------------------------------------------------------------------

/// RMS and mean of (|x - centre| - radius) over the vertices, m; NaN for an empty mesh.
std::pair<double, double> sphere_distance(const TriangleMesh& mesh,
                                          const std::array<double, 3>& centre, double radius) {
  if (mesh.positions.empty()) return {kNaN, kNaN};
  double sum = 0.0, sum2 = 0.0;
  for (const auto& p : mesh.positions) {
    const double d = std::hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]) - radius;
    sum += d;
    sum2 += d * d;
  }
  return {std::sqrt(sum2 / mesh.positions.size()), sum / mesh.positions.size()};
}

/// Unsigned distance of p from the surface of the box [lo, hi], m.
double box_surface_distance(const std::array<double, 3>& p, const std::array<double, 3>& lo,
                            const std::array<double, 3>& hi) {
  double outside = 0.0, inside = -std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double q = std::max(lo[a] - p[a], p[a] - hi[a]); // > 0 outside this slab
    if (q > 0) outside += q * q;
    inside = std::max(inside, q);
  }
  return outside > 0 ? std::sqrt(outside) : -inside;
}

/// RMS distance of the vertices from the surface of the box [lo, hi], m; NaN for an empty mesh.
double rms_box_distance(const TriangleMesh& mesh, const std::array<double, 3>& lo,
                        const std::array<double, 3>& hi) {
  if (mesh.positions.empty()) return kNaN;
  double sum = 0.0;
  for (const auto& p : mesh.positions) {
    const double d = box_surface_distance(p, lo, hi);
    sum += d * d;
  }
  return std::sqrt(sum / mesh.positions.size());
}

/// Flatness of a box's top face.
struct TopFace {
  double bumpiness = kNaN; ///< RMS distance of the top vertices from their best-fit plane, m
  double offset = kNaN;    ///< mean height of the top vertices above the box top, m
  std::size_t vertices = 0;
};

/// The top face of the box [lo, hi]: vertices within kTopFaceBand spacings below hi.y (or above
/// it) and at least kTopFaceMargin spacings inside every side wall; a least-squares plane
/// y = a x + b z + c through them, and the RMS of their vertical residuals (the plane is within a
/// few degrees of horizontal, so vertical and normal distances agree to well under 1%).
TopFace top_face(const TriangleMesh& mesh, const std::array<double, 3>& lo,
                 const std::array<double, 3>& hi, double dx) {
  std::vector<std::array<double, 3>> pts;
  for (const auto& p : mesh.positions)
    if (p[1] > hi[1] - kTopFaceBand * dx && p[0] > lo[0] + kTopFaceMargin * dx &&
        p[0] < hi[0] - kTopFaceMargin * dx && p[2] > lo[2] + kTopFaceMargin * dx &&
        p[2] < hi[2] - kTopFaceMargin * dx)
      pts.push_back(p);
  TopFace t;
  t.vertices = pts.size();
  if (pts.size() < 3) return t;
  // Centre the coordinates, then solve the 2x2 normal equations for the slopes (a, b).
  double mx = 0, my = 0, mz = 0;
  for (const auto& p : pts) {
    mx += p[0];
    my += p[1];
    mz += p[2];
  }
  mx /= pts.size();
  my /= pts.size();
  mz /= pts.size();
  double sxx = 0, sxz = 0, szz = 0, sxy = 0, szy = 0;
  for (const auto& p : pts) {
    const double x = p[0] - mx, y = p[1] - my, z = p[2] - mz;
    sxx += x * x;
    sxz += x * z;
    szz += z * z;
    sxy += x * y;
    szy += z * y;
  }
  const double det = sxx * szz - sxz * sxz;
  const double a = det > 0 ? (sxy * szz - szy * sxz) / det : 0.0;
  const double b = det > 0 ? (szy * sxx - sxy * sxz) / det : 0.0;
  double sum = 0;
  for (const auto& p : pts) {
    const double r = (p[1] - my) - a * (p[0] - mx) - b * (p[2] - mz);
    sum += r * r;
  }
  t.bumpiness = std::sqrt(sum / pts.size());
  t.offset = my - hi[1];
  return t;
}

// --- cost measures -------------------------------------------------------------------------------

/// A /proc/self/status field (kB) in MB; NaN when unreadable.
double status_mb(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() &&
        line[key.size()] == ':')
      return std::strtod(line.c_str() + key.size() + 1, nullptr) / 1024.0;
  return kNaN;
}

/// Resets the peak resident set (VmHWM) to the current one (Linux: "5" to clear_refs).
bool reset_peak_memory() {
  std::ofstream out("/proc/self/clear_refs");
  if (!out) return false;
  out << "5";
  out.flush();
  return static_cast<bool>(out);
}

/// One method at one voxel size.
struct Method {
  std::string kernel;    ///< "iso", "aniso" or "openvdb"
  std::string smoothing; ///< "on", "off" or "n/a"
};

/// The methods of the sweep, in table order.
const std::vector<Method> kMethods = {
    {"iso", "n/a"}, {"aniso", "on"}, {"aniso", "off"}, {"openvdb", "n/a"}};

/// What one case measured (errors in spacings, volume error a signed fraction).
struct Measured {
  reconstruct::MeshMetrics metrics;
  double volume_error = kNaN, rms = kNaN, bumpiness = kNaN, mean_offset = kNaN;
  double seconds = 0;        ///< fastest call, s
  double seconds_median = 0; ///< median call, s (its distance from the fastest: timing noise)
  int repeats = 0;
  double peak_mb = kNaN, before_mb = kNaN;
  bool memory_reset = false;
};

/// Which shipped default a method and voxel size are, "none" otherwise: "default" (the library's
/// defaults, which the scene block, `tait run` and `tait reconstruct` start from), "iso_default"
/// (`--kernel iso`). Read from the code, so the plots follow the defaults when they change.
std::string shipped_default(const Method& method, double voxel) {
  const ReconstructionSettings library;
  if (method.kernel == "openvdb") return "none";
  ReconstructionSettings s;
  s.kernel = reconstruct::parse_kernel(method.kernel);
  const bool smoothing_default =
      s.kernel != Kernel::aniso || (method.smoothing == "on") == (library.lambda > 0);
  if (!smoothing_default || voxel != reconstruct::effective_voxel_size(s)) return "none";
  if (s.kernel == library.kernel) return "default";
  return s.kernel == Kernel::iso ? "iso_default" : "none";
}

/// The voxel sizes of the sweep: the list for the mode plus every shipped default, coarse first.
std::vector<double> voxel_sizes(bool quick) {
  std::vector<double> v;
  if (quick)
    v.assign(std::begin(kVoxelSizesQuick), std::end(kVoxelSizesQuick));
  else
    v.assign(std::begin(kVoxelSizesFull), std::end(kVoxelSizesFull));
  for (Kernel kernel : {Kernel::iso, Kernel::aniso}) {
    ReconstructionSettings s;
    s.kernel = kernel;
    v.push_back(reconstruct::effective_voxel_size(s));
  }
  std::sort(v.begin(), v.end(), std::greater<double>());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

/// An input of the sweep and how its errors are measured.
struct Shape {
  std::string name;   ///< "sphere", "box", "dam_break"
  std::string detail; ///< size, for the report (no commas)
  ParticleFrame frame;
  double dx = 0;               ///< m
  double reference_volume = 0; ///< m^3
  /// Fills rms_distance, bumpiness and mean_offset (spacings) of a mesh; NaN when not defined:
  /// mean_offset is the mean signed radial distance from the sphere, or the mean height of the
  /// box's top-face vertices above the box top (how far the surface sits out, not its noise).
  std::function<void(const TriangleMesh&, double&, double&, double&)> errors;
};

Shape sphere_shape(bool quick) {
  Shape s;
  const double radius = quick ? kSphereRadiusQuick : kSphereRadiusFull;
  const double dx = kSpacing;
  const std::array<double, 3> centre{kSphereCentre[0] * dx, kSphereCentre[1] * dx,
                                     kSphereCentre[2] * dx};
  s.name = "sphere";
  s.frame = cache::lattice_sphere(dx, radius, centre, kRho0);
  s.frame.meta.scene_name = "study";
  s.dx = dx;
  s.reference_volume = s.frame.size() * dx * dx * dx; // N m / rho0
  // The sphere of the particles' volume (for a lattice ball its radius is within ~1% of R).
  const double equivalent = std::cbrt(3.0 * s.reference_volume / (4.0 * kPi));
  std::ostringstream d;
  d << "lattice ball of radius " << radius << " dx; reference sphere radius " << equivalent / dx
    << " dx";
  s.detail = d.str();
  s.errors = [centre, equivalent, dx](const TriangleMesh& mesh, double& rms, double& bumpiness,
                                      double& offset) {
    const auto [r, mean] = sphere_distance(mesh, centre, equivalent);
    rms = r / dx;
    offset = mean / dx; // the bias part of the RMS: > 0 outside the reference sphere
    bumpiness = kNaN;
  };
  return s;
}

Shape box_shape(bool quick) {
  Shape s;
  const std::array<int, 3> n = quick ? kBoxQuick : kBoxFull;
  const double dx = kSpacing;
  s.name = "box";
  s.frame = cache::jittered_box(dx, n, kBoxJitter, kBoxSeed, kRho0);
  s.frame.meta.scene_name = "study";
  s.dx = dx;
  const std::array<double, 3> lo{0.0, 0.0, 0.0};
  const std::array<double, 3> hi{n[0] * dx, n[1] * dx, n[2] * dx};
  s.reference_volume = hi[0] * hi[1] * hi[2];
  std::ostringstream d;
  d << n[0] << " x " << n[1] << " x " << n[2] << " particles jittered +-" << kBoxJitter
    << " dx; reference box [0 " << n[0] << "] x [0 " << n[1] << "] x [0 " << n[2]
    << "] dx; top face = vertices within " << kTopFaceBand << " dx of the top and "
    << kTopFaceMargin << " dx inside the side walls";
  s.detail = d.str();
  s.errors = [lo, hi, dx](const TriangleMesh& mesh, double& rms, double& bumpiness,
                          double& offset) {
    rms = rms_box_distance(mesh, lo, hi) / dx;
    const TopFace t = top_face(mesh, lo, hi, dx);
    bumpiness = t.bumpiness / dx;
    offset = t.offset / dx;
  };
  return s;
}

Shape dam_break_shape(const StudySettings& settings) {
  Shape s;
  s.name = "dam_break";
  const double spacing = settings.quick ? kDamBreakSpacingQuick : kDamBreakSpacingFull;
  s.frame = dam_break_frame(settings, spacing);
  s.dx = s.frame.meta.particle_spacing;
  const auto& m = s.frame.meta;
  s.reference_volume = s.frame.size() * m.particle_mass / m.rest_density; // N m / rho0
  // Where the fluid is (the front and the remaining column height) and how compressed it is:
  // N m / rho0 is the fluid's volume only up to its mean density error.
  double x_max = 0, y_max = 0, density = 0;
  for (std::size_t i = 0; i < s.frame.size(); ++i) {
    x_max = std::max(x_max, s.frame.position[i][0]);
    y_max = std::max(y_max, s.frame.position[i][1]);
    density += s.frame.density.empty() ? m.rest_density : s.frame.density[i];
  }
  const double compression = density / (s.frame.size() * m.rest_density) - 1.0;
  std::ostringstream d;
  d.precision(3);
  d << kDamBreakScene << " at dx " << s.dx * 1000 << " mm; frame " << m.frame << " (t " << m.time
    << " s; fluid up to x " << x_max << " m and y " << y_max
    << " m; mean rho/rho0 - 1 = " << 100 * compression << "%)";
  s.detail = d.str();
  s.errors = [](const TriangleMesh&, double& rms, double& bumpiness, double& offset) {
    rms = bumpiness = offset = kNaN; // no analytic surface
  };
  return s;
}

/// Reconstructs the shape's frame with `method` at `voxel` spacings: errors from the first call
/// (the mesh is then freed, so repeats do not count it twice in the peak), the fastest call's
/// wall time, and the peak resident memory over the calls.
Measured measure(const Shape& shape, const Method& method, double voxel) {
  Measured m;
  malloc_trim(0); // hand freed heap back, so the resident set before the case is the live data
  m.before_mb = status_mb("VmRSS");
  m.memory_reset = reset_peak_memory();
  double spent = 0.0;
  std::vector<double> times;
  for (int r = 0; r < kMaxRepeats; ++r) {
    const auto start = Clock::now();
    SurfaceResult result;
    if (method.kernel == "openvdb") {
      reconstruct::OpenVdbSurfacerSettings s;
      s.voxel_size = voxel;
      result = reconstruct::reconstruct_openvdb_surfacer(shape.frame, s);
    } else {
      ReconstructionSettings s;
      s.kernel = reconstruct::parse_kernel(method.kernel);
      s.voxel_size = voxel;
      if (method.smoothing == "off") s.lambda = 0.0; // no Laplacian smoothing of centres (eq. 6)
      result = reconstruct::reconstruct_surface(shape.frame, s);
    }
    const double seconds = seconds_since(start);
    ++m.repeats;
    if (r == 0) {
      m.seconds = seconds;
      m.metrics = result.metrics;
      m.volume_error = result.metrics.volume / shape.reference_volume - 1.0;
      shape.errors(result.mesh, m.rms, m.bumpiness, m.mean_offset);
    }
    m.seconds = std::min(m.seconds, seconds);
    times.push_back(seconds);
    spent += seconds;
    if (spent >= kRepeatBudgetSeconds) break;
  }
  m.peak_mb = status_mb("VmHWM");
  std::sort(times.begin(), times.end());
  m.seconds_median = times.size() % 2
                         ? times[times.size() / 2]
                         : 0.5 * (times[times.size() / 2 - 1] + times[times.size() / 2]);
  return m;
}

std::string yes_no(bool b) {
  return b ? "true" : "false";
}

} // namespace

std::vector<std::string> run_reconstruction_sweeps(const StudySettings& settings) {
  std::vector<std::string> files;
  if (selected(settings, "reconstruction_thin")) files.push_back(run_thin_feature_sweep(settings));
  if (!selected(settings, kSweepName)) return files;
  const std::vector<double> voxels = voxel_sizes(settings.quick);
  const int threads = tbb::this_task_arena::max_concurrency();
  CsvTable table;
  table.columns = kColumns;
  const std::string path =
      (fs::path(settings.out_dir) / (std::string(kSweepName) + ".csv")).string();

  // One shape at a time, so at most one input frame is alive while another is measured.
  const std::vector<std::function<Shape()>> shapes = {[&] { return sphere_shape(settings.quick); },
                                                      [&] { return box_shape(settings.quick); },
                                                      [&] { return dam_break_shape(settings); }};
  for (const auto& make : shapes) {
    Shape shape = make();
    for (const double voxel : voxels)
      for (const Method& method : kMethods) {
        const Measured m = measure(shape, method, voxel);
        const auto& metrics = m.metrics;
        table.rows.push_back({shape.name,
                              method.kernel,
                              method.smoothing,
                              cell(voxel),
                              cell(m.volume_error),
                              cell(m.rms),
                              cell(m.bumpiness),
                              std::to_string(metrics.triangles),
                              cell(m.seconds),
                              cell(m.peak_mb),
                              std::to_string(shape.frame.size()),
                              std::to_string(metrics.vertices),
                              yes_no(metrics.closed),
                              yes_no(metrics.manifold),
                              std::to_string(metrics.components),
                              cell(m.mean_offset),
                              std::to_string(m.repeats),
                              cell(m.seconds_median),
                              cell(shape.frame.size() / m.seconds),
                              cell(m.before_mb),
                              cell(m.peak_mb - m.before_mb),
                              m.memory_reset ? "case" : "process",
                              std::to_string(threads),
                              shipped_default(method, voxel),
                              shape.detail});
        // Written after every case, so an interrupted study keeps what it measured.
        write_csv(path, table);
        if (settings.log) {
          char line[256];
          std::snprintf(line, sizeof line,
                        "reconstruction %s %s smoothing %s voxel %g: volume %+.2f%%, rms %.3f dx, "
                        "bumps %.3f dx, %zu triangles, %.3f s, %.0f MB",
                        shape.name.c_str(), method.kernel.c_str(), method.smoothing.c_str(), voxel,
                        100 * m.volume_error, m.rms, m.bumpiness, metrics.triangles, m.seconds,
                        m.peak_mb);
          settings.log(line);
        }
      }
  }
  files.push_back(path);
  return files;
}

} // namespace tait::study
