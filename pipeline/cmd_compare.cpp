// tait compare FRAME -o DIR: one frame reconstructed with the isotropic kernel, the anisotropic
// kernel and OpenVDB's own particle surfacer at the same voxel size; the three meshes,
// DIR/metrics.json, a printed table and DIR/preview.png (docs/pipeline.md, "Reports").
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <optional>

#include "common.h"
#include "frames.h"
#include "preview.h"
#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/reconstruct/compare.h"
#include "tait/reconstruct/export.h"
#include "tait/reconstruct/frame_job.h"
#include "tait/reconstruct/openvdb_surfacer.h"

namespace tait::cli {
namespace {

namespace fs = std::filesystem;
using namespace tait::reconstruct;

struct CompareOptions {
  CommonOptions common;
  std::string input;
  std::string out;
  std::string frames;
  double voxel_size = 0.0; // spacings; 0 = the reconstruction default
  double particle_spacing = 0.0;
  double rest_density = 0.0;
  std::string format = "ply";
  bool no_preview = false;
};

// The methods compared, in table order.
constexpr const char* kMethods[] = {"iso", "aniso", "openvdb"};

struct MethodResult {
  SurfaceResult surface;
  Smoothness smoothness;
  double seconds = 0.0;
  std::string mesh_file;
};

// Volume the particles stand for: N m / rho0 when the frame knows its mass and rest density,
// otherwise N dx^3 (a lattice's volume).
double particle_volume(const cache::ParticleFrame& frame, double spacing) {
  const auto& m = frame.meta;
  if (m.particle_mass > 0 && m.rest_density > 0)
    return frame.size() * m.particle_mass / m.rest_density;
  return frame.size() * spacing * spacing * spacing;
}

std::string format_number(double value, const char* format) {
  if (!std::isfinite(value)) return "inf";
  char text[64];
  std::snprintf(text, sizeof text, format, value);
  return text;
}

nlohmann::json compare_frame(const cache::ParticleFrame& frame, const CompareOptions& options,
                             const std::string& dir, std::map<std::string, MethodResult>& results,
                             bool quiet) {
  fs::create_directories(dir);
  const double spacing =
      options.particle_spacing > 0 ? options.particle_spacing : frame.meta.particle_spacing;
  if (!(spacing > 0))
    throw InputError(options.input + ": particle spacing unknown (give --particle-spacing)");
  // The library's defaults, with one (coarsest) voxel size for all three methods: the user's,
  // else the anisotropic kernel's default (the finer of the two kernels' defaults).
  ReconstructionSettings settings;
  settings.particle_spacing = spacing;
  if (options.voxel_size > 0) {
    settings.voxel_size = options.voxel_size;
  } else {
    settings.kernel = Kernel::aniso;
    settings.voxel_size = effective_voxel_size(settings);
  }
  OpenVdbSurfacerSettings baseline;
  baseline.particle_spacing = spacing;
  baseline.voxel_size = settings.voxel_size;
  const MeshFormat format = parse_mesh_format(options.format);

  Progress progress("compare", 3, quiet);
  for (const char* method : kMethods) {
    progress.phase(std::string("reconstructing with ") + method);
    MethodResult r;
    const auto start = std::chrono::steady_clock::now();
    if (std::string(method) == "openvdb") {
      r.surface = reconstruct_openvdb_surfacer(frame, baseline);
    } else {
      settings.kernel = parse_kernel(method);
      r.surface = reconstruct_surface(frame, settings);
    }
    r.seconds = seconds_since(start);
    r.smoothness = surface_smoothness(r.surface.mesh);
    r.mesh_file = std::string(method) + "." + mesh_format_extension(format);
    export_mesh((fs::path(dir) / r.mesh_file).string(), r.surface.mesh, format);
    results[method] = std::move(r);
    progress.advance();
  }
  progress.finish();

  const double reference_volume = particle_volume(frame, spacing);
  nlohmann::json metrics;
  metrics["frame"] = frame.meta.frame;
  metrics["particles"] = frame.size();
  metrics["particle_spacing"] = spacing;
  metrics["voxel_size"] = settings.voxel_size * spacing;
  metrics["particle_volume"] = reference_volume;
  for (const char* method : kMethods) {
    const MethodResult& r = results[method];
    const MeshMetrics& m = r.surface.metrics;
    metrics[method] = {
        {"seconds", r.seconds},
        {"triangles", m.triangles},
        {"vertices", m.vertices},
        {"area", m.area},
        {"volume", m.volume},
        {"volume_error", reference_volume > 0 ? m.volume / reference_volume - 1.0 : 0.0},
        {"smoothness", r.smoothness.dihedral_rms_degrees},
        {"normal_change_per_metre", r.smoothness.normal_change_per_metre},
        {"closed", m.closed},
        {"manifold", m.manifold},
        {"components", m.components},
        {"mesh", r.mesh_file},
        {"warnings", r.surface.warnings}};
  }
  nlohmann::json distances;
  for (std::size_t a = 0; a < 3; ++a)
    for (std::size_t b = a + 1; b < 3; ++b) {
      const SurfaceDistances d =
          surface_distances(results[kMethods[a]].surface.mesh, results[kMethods[b]].surface.mesh);
      const auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; };
      distances[std::string(kMethods[a]) + "_" + kMethods[b]] = {{"hausdorff", finite(d.hausdorff)},
                                                                 {"mean", finite(d.mean)}};
    }
  metrics["distances"] = distances;
  return metrics;
}

void print_table(const nlohmann::json& metrics, std::ostream& out) {
  const double dx = metrics["particle_spacing"].get<double>();
  char line[256];
  std::snprintf(line, sizeof line, "%-8s %8s %10s %10s %10s %9s %10s %7s %9s\n", "method",
                "seconds", "triangles", "area m2", "volume m3", "vol err", "smooth deg", "closed",
                "manifold");
  out << line;
  for (const char* method : kMethods) {
    const auto& m = metrics[method];
    std::snprintf(line, sizeof line, "%-8s %8.3f %10zu %10.4g %10.4g %8.2f%% %10.2f %7s %9s\n",
                  method, m["seconds"].get<double>(), m["triangles"].get<std::size_t>(),
                  m["area"].get<double>(), m["volume"].get<double>(),
                  100.0 * m["volume_error"].get<double>(), m["smoothness"].get<double>(),
                  m["closed"].get<bool>() ? "yes" : "no", m["manifold"].get<bool>() ? "yes" : "no");
    out << line;
  }
  out << "distances (in particle spacings): ";
  bool first = true;
  for (const auto& [pair, d] : metrics["distances"].items()) {
    out << (first ? "" : ", ") << pair << " Hausdorff "
        << (d["hausdorff"].is_null() ? std::string("inf")
                                     : format_number(d["hausdorff"].get<double>() / dx, "%.2f"))
        << " mean "
        << (d["mean"].is_null() ? std::string("inf")
                                : format_number(d["mean"].get<double>() / dx, "%.3f"));
    first = false;
  }
  out << "\n";
}

void write_preview(const std::map<std::string, MethodResult>& results, const std::string& path) {
  std::vector<PreviewMesh> panels;
  for (const char* method : kMethods) {
    const MethodResult& r = results.at(method);
    PreviewMesh panel;
    panel.label =
        std::string(method) + ": " + std::to_string(r.surface.metrics.triangles) + " tris";
    panel.vertices.reserve(r.surface.mesh.positions.size());
    for (const auto& p : r.surface.mesh.positions)
      panel.vertices.push_back(
          {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])});
    panel.normals = r.surface.mesh.normals;
    panel.triangles = r.surface.mesh.triangles;
    panels.push_back(std::move(panel));
  }
  write_png(path, render_side_by_side(panels));
}

int run_compare(const CompareOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto threads_guard = limit_threads(options.common);
  PointFileDefaults defaults;
  defaults.particle_spacing = options.particle_spacing;
  defaults.rest_density = options.rest_density;
  parse_mesh_format(options.format); // bad --format is a usage error before any work

  // One frame (a cache frame or point file), or the --frames of a cache folder, each into
  // DIR/frame_NNNNN/.
  std::vector<std::pair<int, std::string>> inputs;
  const bool folder = fs::is_directory(options.input);
  if (folder) {
    std::optional<FrameRange> range;
    if (!options.frames.empty()) range = parse_frame_range(options.frames);
    inputs = select_frames(cache::list_frames(options.input), range, options.input);
  } else {
    if (!options.frames.empty())
      throw InputError("--frames: needs a cache folder as input, not the file " + options.input);
    inputs.emplace_back(0, options.input);
  }
  for (const auto& [index, path] : inputs) {
    const cache::ParticleFrame frame = load_particles(path, defaults);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d", index);
    const std::string dir = folder ? (fs::path(options.out) / name).string() : options.out;
    std::map<std::string, MethodResult> results;
    nlohmann::json metrics = compare_frame(frame, options, dir, results, options.common.quiet);
    metrics["input"] = path;
    const std::string preview = (fs::path(dir) / "preview.png").string();
    if (!options.no_preview) {
      write_preview(results, preview);
      metrics["preview"] = "preview.png";
    }
    metrics["wall_seconds"] = seconds_since(start);
    metrics["threads"] = active_threads();
    write_json_atomically((fs::path(dir) / "metrics.json").string(), metrics);
    if (!options.common.quiet) print_table(metrics, std::cout);
    std::cout << (fs::path(dir) / "metrics.json").string() << "\n";
    if (!options.no_preview) std::cout << preview << "\n";
  }
  return 0;
}

} // namespace

Command add_compare_command(CLI::App& root) {
  auto options = std::make_shared<CompareOptions>();
  auto* app = root.add_subcommand(
      "compare", "Isotropic, anisotropic and OpenVDB surfaces of one frame side by side");
  app->add_option("FRAME", options->input, "cache frame, point file, or cache folder (--frames)")
      ->required();
  app->add_option("-o,--output", options->out, "output folder")->required();
  app->add_option("--frames", options->frames, "frames A:B[:S] of a cache folder (inclusive)");
  app->add_option("--voxel-size", options->voxel_size, "voxel edge in particle spacings")
      ->check(CLI::PositiveNumber);
  app->add_option("--particle-spacing", options->particle_spacing,
                  "particle spacing, m (point files)")
      ->check(CLI::PositiveNumber);
  app->add_option("--rest-density", options->rest_density, "rest density, kg/m^3 (point files)")
      ->check(CLI::PositiveNumber);
  app->add_option("--format", options->format, "mesh format: ply (default), obj, glb or stl");
  app->add_flag("--no-preview", options->no_preview, "skip preview.png");
  add_common_options(app, options->common);
  return {app, [options]() { return run_compare(*options); }};
}

} // namespace tait::cli
