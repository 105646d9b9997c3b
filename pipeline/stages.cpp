#include "stages.h"

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "tait/atomic_file.h"
#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/sim/probes.h"

#include <unistd.h>

namespace tait::cli {

namespace fs = std::filesystem;

namespace {
// A fault-injection count from the environment (-1 when unset).
long fault_count(const char* name) {
  const char* value = std::getenv(name);
  return value ? std::strtol(value, nullptr, 10) : -1;
}
} // namespace

int frames_to_simulate(const sim::Scene& scene, int max_frames) {
  const int all = scene.time.frame_count();
  return max_frames > 0 ? std::min(all, max_frames) : all;
}

sim::RunResult simulate_to_cache(const sim::Scene& scene, const std::string& out, int max_frames,
                                 const CommonOptions& common, Progress& progress,
                                 const std::function<void(int, const std::string&)>& on_written,
                                 bool resume, double time_budget) {
  const auto start = std::chrono::steady_clock::now();
  const int threads = active_threads();
  const fs::path cache_dir = fs::path(out) / "cache";
  std::error_code ec;
  fs::create_directories(cache_dir, ec);
  if (ec) throw RunError(cache_dir.string() + ": cannot create the output folder: " + ec.message());

  sim::RunSettings settings;
  settings.max_frames = frames_to_simulate(scene, max_frames);
  sim::RunResult partial; // frames so far, for run.json after every frame
  const std::string run_json = (cache_dir / "run.json").string();
  std::size_t fluid = 0;
  // Fault injection for the kill-and-resume tests: SIGKILL (no clean-up at all) right after
  // the N-th frame file is published (before its checkpoint), or right after the N-th
  // checkpoint.
  const long kill_after_frames = fault_count("TAIT_FAULT_KILL_AFTER_FRAMES");
  const long kill_after_checkpoints = fault_count("TAIT_FAULT_KILL_AFTER_CHECKPOINTS");
  long frames_published = 0, checkpoints_published = 0;
  settings.on_frame = [&](const cache::ParticleFrame& frame, const sim::FrameRecord& record) {
    const auto write_start = std::chrono::steady_clock::now();
    const std::string path = (cache_dir / cache::frame_file_name(record.frame)).string();
    cache::write_frame(path, frame);
    sim::FrameRecord written = record;
    written.wall_seconds += seconds_since(write_start);
    partial.frames.push_back(written);
    fluid = frame.size();
    std::ostringstream phase;
    phase << "frame " << record.frame << " t=" << record.time << " s, " << record.steps
          << " steps, rho err " << 100 * record.stats.density_error_mean << "%";
    progress.phase(phase.str());
    progress.advance();
    if (on_written) on_written(record.frame, path);
    if (++frames_published == kill_after_frames) ::kill(::getpid(), SIGKILL);
  };
  // The run's fixed facts (effects, particle counts, mass, stiffness) as soon as they are known,
  // so a run.json written after a failure still has them.
  bool started = false; // the scene was sampled: from here on a failure leaves a record
  settings.on_start = [&](const sim::RunResult& header) {
    started = true;
    const std::vector<sim::FrameRecord> done = partial.frames;
    partial = header;
    partial.frames = done;
  };
  const std::string checkpoint = (cache_dir / kCheckpointFile).string();
  settings.on_checkpoint = [&](const sim::FrameRecord& record, const std::vector<char>& state,
                               const std::vector<sim::FrameRecord>& /*solver_records*/) {
    // The checkpoint keeps the records with the frames' write time included (partial, as
    // run.json has them), not the solver's own.
    sim::write_checkpoint_file(checkpoint, record, state, partial.frames);
    if (++checkpoints_published == kill_after_checkpoints) ::kill(::getpid(), SIGKILL);
  };
  // OUT/probes.csv (scene "probes"): rewritten whole and atomically with each frame's samples,
  // before the frame's checkpoint, so after a kill it holds at least the checkpoint's rows; a
  // resume keeps exactly those (FrameRecord::probe_samples) and the file ends as an
  // uninterrupted run's, byte for byte.
  const std::string probe_file = (fs::path(out) / "probes.csv").string();
  const std::string probe_header = sim::probe_csv_header(scene);
  std::string probe_csv = probe_header;
  if (!scene.probes.empty())
    settings.on_probe_samples = [&](const std::vector<sim::ProbeSample>& samples,
                                    const sim::FrameRecord&) {
      probe_csv += sim::probe_csv_rows(samples);
      write_file_atomically(probe_file, probe_csv);
    };
  int resumed_from = -1;
  if (resume && fs::exists(checkpoint)) {
    sim::ResumePoint point = sim::read_checkpoint_file(checkpoint);
    // Every frame up to the checkpoint's must still be there, or the cache is not whole.
    for (int f = 0; f <= point.frame; ++f) {
      const fs::path frame_path = cache_dir / cache::frame_file_name(f);
      if (!fs::exists(frame_path))
        throw InputError(checkpoint + ": frame " + std::to_string(f) + " (" + frame_path.string() +
                         ") is missing; rerun without --resume");
    }
    partial.frames = point.records;
    resumed_from = point.frame;
    if (!scene.probes.empty()) {
      std::ifstream in(probe_file, std::ios::binary);
      if (!in)
        throw InputError(probe_file + ": missing, the checkpoint took " +
                         std::to_string(point.records.back().probe_samples) +
                         " probe samples; rerun without --resume");
      std::ostringstream text;
      text << in.rdbuf();
      probe_csv = sim::keep_probe_rows(text.str(), probe_header,
                                       std::size_t(point.records.back().probe_samples), probe_file);
    }
    for (int f = 0; f <= std::min(point.frame, settings.max_frames - 1); ++f)
      progress.advance();
    settings.resume = std::move(point);
  }
  if (time_budget > 0) {
    // A frame's cost is the time between two stop checks: the solver's steps and the frame
    // and checkpoint writes. The next frame is expected to cost up to kBudgetSafety times the
    // most of the last kBudgetWindow (frames slow down when a splash starts); stop before it
    // when that would overrun the budget. The frame just written has its checkpoint already.
    std::vector<double> recent;
    double last_check = 0.0;
    settings.stop_after = [&, recent, last_check](const sim::FrameRecord&) mutable {
      constexpr std::size_t kBudgetWindow = 3;
      constexpr double kBudgetSafety = 1.5;
      const double now = seconds_since(start);
      recent.push_back(now - last_check);
      last_check = now;
      if (recent.size() > kBudgetWindow) recent.erase(recent.begin());
      const double next = kBudgetSafety * *std::max_element(recent.begin(), recent.end());
      return now + next > time_budget;
    };
  }
  settings.on_warning = [&](const std::string& message) {
    if (!common.quiet)
      std::cerr << (progress.interactive() ? "\n" : "") << "tait: warning: " << scene.name << ": "
                << message << "\n";
  };

  sim::RunResult result;
  try {
    try {
      result = sim::run_simulation(scene, settings);
    } catch (const InputError& e) {
      // A checkpoint that does not fit the scene: name the file.
      if (resumed_from >= 0) throw InputError(checkpoint + ": " + e.what());
      throw;
    }
  } catch (...) {
    // A scene refused before it was sampled (bad input) leaves no record, so an earlier run's
    // run.json is not overwritten.
    if (!started) throw;
    // Keep a record of the frames that were written before the failure.
    if (partial.effects.empty()) partial.effects = scene.effects.names();
    if (partial.fluid_particles == 0) partial.fluid_particles = fluid;
    partial.wall_seconds = seconds_since(start);
    nlohmann::json doc = sim::run_report(scene, partial, threads);
    doc["failed"] = true;
    doc["finished"] = false;
    write_json_atomically(run_json, doc);
    throw;
  }
  result.frames = partial.frames; // with the write time included
  result.wall_seconds = seconds_since(start);
  nlohmann::json doc = sim::run_report(scene, result, threads);
  if (resumed_from >= 0) doc["resumed_after_frame"] = resumed_from;
  if (!result.finished) doc["stopped_for_time_budget"] = true;
  write_json_atomically(run_json, doc);
  return result;
}

nlohmann::json mesh_frame_entry(const reconstruct::FrameOutcome& o) {
  nlohmann::json j;
  j["frame"] = o.job.frame;
  j["input"] = o.job.input;
  j["output"] = o.job.output;
  j["particles"] = o.particles;
  j["active_voxels"] = o.skipped ? nlohmann::json() : nlohmann::json(o.active_voxels);
  if (!o.skipped) {
    j["voxel_size"] = o.voxel_size; // m, after thin-feature refinement
    j["refinement"] = o.refinement;
    j["thin_feature_particles"] = o.thin_feature_particles;
    j["thinnest_band"] = o.thinnest_band; // spacings
  }
  j["vertices"] = o.metrics.vertices;
  j["triangles"] = o.metrics.triangles;
  j["closed"] = o.metrics.closed;
  j["manifold"] = o.metrics.manifold;
  j["components"] = o.metrics.components;
  j["area"] = o.metrics.area;
  j["volume"] = o.metrics.volume;
  j["wall_seconds"] = o.wall_seconds;
  j["skipped"] = o.skipped;
  if (!o.skipped) {
    j["seconds"] = {{"read", o.read_seconds},
                    {"neighbours", o.seconds.neighbours},
                    {"anisotropy", o.seconds.anisotropy},
                    {"field", o.seconds.field},
                    {"mesh", o.seconds.mesh},
                    {"attributes", o.seconds.attributes},
                    {"cleanup", o.seconds.cleanup},
                    {"write", o.write_seconds}};
  }
  if (!o.job.field_output.empty()) j["field"] = o.job.field_output;
  if (!o.warnings.empty()) j["warnings"] = o.warnings;
  return j;
}

std::string host_name() {
  char name[256] = {};
  return gethostname(name, sizeof name - 1) == 0 ? std::string(name) : std::string();
}

nlohmann::json mesh_report(const reconstruct::ReconstructionSettings& settings,
                           reconstruct::MeshFormat format, int threads, double wall_seconds,
                           double spacing, const std::vector<reconstruct::FrameOutcome>& outcomes) {
  nlohmann::json report;
  report["kernel"] = reconstruct::to_string(settings.kernel);
  const double voxel_spacings = reconstruct::effective_voxel_size(settings);
  report["voxel_size_spacings"] = voxel_spacings;
  report["support_radius_spacings"] = reconstruct::effective_support_radius(settings);
  report["voxel_size"] = spacing > 0 ? nlohmann::json(voxel_spacings * spacing) : nullptr; // m
  report["threads"] = threads;
  report["host"] = host_name();
  report["format"] = reconstruct::to_string(format);
  report["volume"] = reconstruct::to_string(settings.volume);
  report["thin_features"] = reconstruct::to_string(settings.thin_features);
  report["wall_seconds"] = wall_seconds;
  report["frames"] = nlohmann::json::array();
  for (const auto& o : outcomes)
    report["frames"].push_back(mesh_frame_entry(o));
  return report;
}

} // namespace tait::cli
