// tait reconstruct IN -o DIR [--kernel iso|aniso] [--voxel-size V] [--format ply|obj|glb|stl]
//                  [--frames A:B[:S]] [--particle-spacing DX] [--threads N] [--quiet] ...
// IN is a cache folder, one cache frame or a PLY/VTK/XYZ point file. Writes DIR/frame_%05d.EXT
// per cache frame (DIR/STEM.EXT for a point file), atomically, and DIR/report.json
// (docs/reconstruction.md, "report.json"). A frame whose output exists and is newer than
// its input is skipped unless --force. Frames run as a pipeline (read in order, mesh in parallel,
// record as they finish) with at most --max-frames-in-flight frames in memory.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <signal.h>

#include <cstdlib>
#include <optional>

#include "batch.h"
#include "common.h"
#include "frames.h"
#include "stages.h"

#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/reconstruct/frame_job.h"
#include "tait/reconstruct/mesh_info.h"
#include "tait/reconstruct/settings.h"
#include "tait/sim/scene.h"

namespace tait::cli {

namespace {

namespace fs = std::filesystem;
using namespace tait::reconstruct;

struct ReconstructOptions {
  std::string input;
  std::string out;
  // Overrides of the starting settings (the library's defaults, or --scene's block); an empty
  // string or a negative number means "not given".
  std::string scene;
  std::string kernel;
  double voxel_size = -1.0; // spacings
  double support_radius = -1.0;
  std::string thin_features;
  std::string format;
  std::string frames;
  std::string report; // report path; "" = DIR/report.json
  double particle_spacing = 0.0;
  double rest_density = 0.0;
  std::string volume;
  bool write_field = false;
  bool force = false;
  std::size_t max_in_flight = BatchSettings{}.max_in_flight;
  bool no_cleanup = false;
  int smooth = -1;
  double decimate = -1.0;
  double decimate_error = -1.0;
  CommonOptions common;
};

int run_reconstruct(const ReconstructOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const auto threads_guard = limit_threads(options.common);
  const int threads = active_threads();

  // The library's defaults, then the scene's block, then what the command line gives.
  MeshingSettings start_from;
  if (!options.scene.empty())
    start_from =
        parse_meshing_settings(sim::load_scene(options.scene).reconstruction, options.scene);
  ReconstructionSettings settings = start_from.surface;
  if (!options.kernel.empty()) settings.kernel = parse_kernel(options.kernel, "--kernel");
  if (options.voxel_size > 0.0) settings.voxel_size = options.voxel_size;
  if (options.support_radius > 0.0) settings.support_radius = options.support_radius;
  if (!options.thin_features.empty())
    settings.thin_features = parse_thin_features(options.thin_features, "--thin-features");
  if (!options.volume.empty()) settings.volume = parse_volume(options.volume, "--volume");
  if (options.no_cleanup) settings.cleanup = false;
  if (options.smooth >= 0) settings.smoothing_iterations = options.smooth;
  if (options.decimate >= 0.0) settings.decimation_ratio = options.decimate;
  if (options.decimate_error >= 0.0) settings.decimation_error = options.decimate_error;
  settings.particle_spacing = options.particle_spacing;
  validate_settings(settings);
  const MeshFormat format =
      options.format.empty() ? start_from.format : parse_mesh_format(options.format);
  const std::string ext = mesh_format_extension(format);
  PointFileDefaults defaults;
  defaults.particle_spacing = options.particle_spacing;
  defaults.rest_density = options.rest_density;
  if (options.particle_spacing < 0.0) throw InputError("--particle-spacing: must be positive");
  if (options.rest_density < 0.0) throw InputError("--rest-density: must be positive");

  // Jobs.
  std::vector<FrameJob> jobs;
  const fs::path out_dir(options.out);
  std::error_code ec;
  if (!fs::exists(options.input, ec))
    throw InputError(options.input + ": no such cache folder, frame or point file");
  auto make_job = [&](int frame, const std::string& input, const std::string& stem) {
    FrameJob job;
    job.frame = frame;
    job.input = input;
    job.output = (out_dir / (stem + "." + ext)).string();
    if (options.write_field) job.field_output = (out_dir / (stem + "_field.vdb")).string();
    job.format = format;
    return job;
  };
  std::optional<FrameRange> range;
  if (!options.frames.empty()) range = parse_frame_range(options.frames);
  if (fs::is_directory(options.input)) {
    for (const auto& [index, path] :
         select_frames(cache::list_frames(options.input), range, options.input)) {
      char stem[32];
      std::snprintf(stem, sizeof stem, "frame_%05d", index);
      jobs.push_back(make_job(index, path, stem));
    }
  } else if (is_point_file(options.input)) {
    jobs.push_back(make_job(0, options.input, fs::path(options.input).stem().string()));
  } else {
    const auto header = cache::read_frame_header(options.input); // InputError if not a cache
    if (range && !range->contains(header.first.frame))
      throw InputError(options.input + ": frame " + std::to_string(header.first.frame) +
                       " is not in --frames " + options.frames);
    char stem[32];
    std::snprintf(stem, sizeof stem, "frame_%05d", header.first.frame);
    jobs.push_back(make_job(header.first.frame, options.input, stem));
  }

  // Every selected cache frame's header (magic, metadata, sizes against the file size) is read
  // before anything is written: a damaged frame in the middle of a folder is an input error
  // that leaves the output folder untouched, not a failure after half the batch. (Faults only
  // a full read finds, such as a missing attribute or a NaN, stop the batch at that frame; the
  // frames finished before it are kept and recorded in report.json.)
  if (fs::is_directory(options.input))
    for (const FrameJob& job : jobs)
      cache::read_frame_header(job.input);

  // The output folder (and any missing parents). An unwritable destination is a failure while
  // running (exit 1), not bad input. Folders created here are removed again if the command fails
  // before writing anything into them, so a failed run leaves no trace.
  std::vector<fs::path> created;
  for (fs::path p = out_dir; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created.push_back(p);
    if (p == p.parent_path()) break;
  }
  fs::create_directories(out_dir, ec);
  if (ec || !fs::is_directory(out_dir))
    throw RunError(options.out + ": cannot create the output folder" +
                   (ec ? ": " + ec.message() : std::string(": not a folder")));
  struct RemoveIfEmpty {
    const std::vector<fs::path>& folders;
    bool keep = false;
    ~RemoveIfEmpty() {
      std::error_code ignored;
      if (!keep)
        for (const fs::path& f : folders) // deepest first; fs::remove leaves non-empty ones
          if (fs::is_directory(f, ignored) && fs::is_empty(f, ignored)) fs::remove(f, ignored);
    }
  } cleanup{created};

  const std::string report_path =
      options.report.empty() ? (out_dir / "report.json").string() : options.report;
  // Spacing for the report's voxel size in metres: the command line's, else the first cache's.
  double spacing = options.particle_spacing;
  if (!(spacing > 0) && !is_point_file(jobs.front().input))
    spacing = cache::read_frame_header(jobs.front().input).first.particle_spacing;

  // Outcomes by job; the report lists the finished ones in frame order and is rewritten after
  // every frame, so a killed batch still has a record of what it finished.
  std::vector<std::optional<FrameOutcome>> outcomes(jobs.size());
  auto write_report = [&] {
    std::vector<FrameOutcome> finished;
    for (const auto& o : outcomes)
      if (o) finished.push_back(*o);
    write_json_atomically(report_path, mesh_report(settings, format, threads, seconds_since(start),
                                                   spacing, finished));
  };

  // Fault injection for the kill-and-resume tests: SIGKILL (no clean-up at all) once N frames
  // have been published.
  const char* kill_after = std::getenv("TAIT_FAULT_KILL_AFTER_FRAMES");
  const long kill_after_frames = kill_after ? std::strtol(kill_after, nullptr, 10) : -1;
  long published = 0;

  Progress progress("reconstruct", jobs.size(), options.common.quiet);
  std::size_t done = 0, skipped = 0, total_particles = 0, total_triangles = 0;
  auto record = [&](std::size_t i, FrameOutcome outcome) {
    if (!options.common.quiet)
      for (const auto& w : outcome.warnings)
        std::cerr << (progress.interactive() ? "\n" : "") << "tait: warning: " << outcome.job.input
                  << ": " << w << "\n";
    total_particles += outcome.particles;
    total_triangles += outcome.metrics.triangles;
    (outcome.skipped ? skipped : done) += 1;
    outcomes[i] = std::move(outcome);
    write_report();
    progress.advance();
    if (!outcomes[i]->skipped && ++published == kill_after_frames) raise(SIGKILL);
  };

  // Up-to-date frames are recorded from their files; the rest go through the pipeline.
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    const FrameJob& job = jobs[i];
    if (options.force || !output_is_current(job)) {
      pending.push_back(i);
      continue;
    }
    FrameOutcome outcome;
    outcome.job = job;
    outcome.skipped = true;
    if (!is_point_file(job.input)) outcome.particles = cache::read_frame_header(job.input).second;
    const MeshSummary m = summarize_mesh_file(job.output);
    outcome.metrics = {m.vertices,   m.triangles, m.closed, m.manifold,
                       m.components, m.area,      m.volume};
    record(i, std::move(outcome));
  }

  struct Loaded {
    cache::ParticleFrame frame;
    double read_seconds = 0;
  };
  run_batch<Loaded, FrameOutcome>(
      pending.size(), BatchSettings{options.max_in_flight},
      [&](std::size_t k) {
        const auto t = std::chrono::steady_clock::now();
        Loaded loaded{load_particles(jobs[pending[k]].input, defaults), 0.0};
        loaded.read_seconds = seconds_since(t);
        return loaded;
      },
      [&](std::size_t k, Loaded& loaded) {
        return mesh_particles(jobs[pending[k]], loaded.frame, settings, loaded.read_seconds);
      },
      [&](std::size_t k, FrameOutcome& outcome) {
        progress.phase("meshed frame " + std::to_string(outcome.job.frame));
        record(pending[k], std::move(outcome));
      });
  write_report();
  cleanup.keep = true;

  std::ostringstream extra;
  const double wall = seconds_since(start);
  extra << done << " meshed, " << skipped << " skipped (up to date), " << to_string(settings.kernel)
        << " kernel, " << total_triangles << " triangles, "
        << (wall > 0 ? double(total_particles) / wall / 1e3 : 0.0) << "k particles/s, " << threads
        << " threads -> " << out_dir.string();
  progress.finish(extra.str());
  return 0;
}

} // namespace

Command add_reconstruct_command(CLI::App& root) {
  auto options = std::make_shared<ReconstructOptions>();
  auto* app = root.add_subcommand(
      "reconstruct",
      "Mesh particle frames: colour field (iso or Yu-Turk aniso kernels), c = 1/2 surface; "
      "writes DIR/frame_%05d.EXT and DIR/report.json");
  app->add_option("input", options->input,
                  "a cache folder, one cache frame (.vdb) or a point file (.ply, .vtk, .xyz)")
      ->required();
  app->add_option("-o,--output", options->out, "output folder")->required();
  app->add_option("--scene", options->scene,
                  "start from this scene's \"reconstruction\" block (then the options below)");
  app->add_option("--kernel", options->kernel, "aniso (Yu & Turk 2010, default) or iso (radial)")
      ->check(CLI::IsMember(names(Kernel{})));
  app->add_option("--voxel-size", options->voxel_size,
                  "voxel edge in particle spacings (default: aniso 0.75, iso 1; the coarsest "
                  "with --thin-features refine)")
      ->check(CLI::PositiveNumber);
  app->add_option("--thin-features", options->thin_features,
                  "refine (default: a finer voxel where thin sheets and filaments need it) or off")
      ->check(CLI::IsMember(names(ThinFeatures{})));
  app->add_option("--support-radius", options->support_radius,
                  "kernel support in particle spacings (default: iso 2, aniso 4)")
      ->check(CLI::PositiveNumber);
  app->add_option("--format", options->format, "mesh format: glb (default), ply, obj or stl")
      ->check(CLI::IsMember(names(MeshFormat{})));
  app->add_option("--frames", options->frames,
                  "frames A:B[:S], inclusive at both ends (0:5 is six frames)");
  app->add_option("--particle-spacing", options->particle_spacing,
                  "particle spacing in m (required for point files; overrides cache metadata)");
  app->add_option("--rest-density", options->rest_density,
                  "rest density in kg/m^3 for point files (with --volume summation)");
  app->add_option("--volume", options->volume,
                  "particle volume: rest (m/rho0) or summation (m/rho)")
      ->check(CLI::IsMember(names(ParticleVolume{})));
  app->add_flag("--write-field", options->write_field,
                "also write the colour field as DIR/STEM_field.vdb (FloatGrid \"density\")");
  app->add_option("--report", options->report,
                  "write the report here instead of DIR/report.json (one per task when several "
                  "tasks share DIR; tait merge-reports joins them)");
  app->add_flag("--force", options->force, "redo frames whose output is already up to date");
  app->add_flag("--no-cleanup", options->no_cleanup, "skip the mesh clean-up");
  app->add_option("--smooth", options->smooth, "CGAL tangential smoothing iterations (0 = off)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--decimate", options->decimate,
                  "keep this fraction of the triangles, in (0, 1] (CGAL edge collapse)")
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--decimate-error", options->decimate_error,
                  "decimation error bound in particle spacings (CGAL bounded-distance placement)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--max-frames-in-flight", options->max_in_flight,
                  "frames held in memory at once (read, meshing, waiting); bounds memory")
      ->check(CLI::PositiveNumber);
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_reconstruct(*options); }};
}

} // namespace tait::cli
