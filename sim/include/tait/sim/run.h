// The simulation run: advances a scene frame by frame, hands each whole frame to a callback and
// records what ran (run.json, docs/pipeline.md "Reports"). The `tait simulate` command is a thin
// shell around run_simulation; tests and benchmarks call it directly.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tait/cache/frame.h"
#include "tait/sim/scene.h"
#include "tait/sim/solver.h"

namespace tait::sim {

/// One frame's record (a run.json "frames" entry).
struct FrameRecord {
  int frame = 0;
  double time = 0;               ///< s
  std::uint64_t steps = 0;       ///< steps taken since the previous frame
  double dt_min = 0, dt_max = 0; ///< s, over those steps (0 for frame 0)
  StateStats stats;
  std::uint64_t wall_clamps = 0;   ///< cumulative
  std::uint64_t removed = 0;       ///< cumulative: left through an open face and removed
  std::uint64_t emitted = 0;       ///< cumulative: added by the emitters
  std::uint64_t dt_floor_hits = 0; ///< in this frame
  std::string dt_limit;            ///< what limited most of this frame's steps
  /// The largest speed (m/s) and max(rho/rho0 - 1) of any particle after any step of this
  /// frame (stats holds the frame's own state; frame 0: its state).
  double peak_speed = 0, peak_density_error = 0;
  /// DFSPH's solves in this frame's steps (0 with WCSPH): velocity corrections per step, mean
  /// and most, of the constant-density and the divergence-free solve; the largest mean predicted
  /// compression a density solve ended with; the solves that stopped at their iteration cap.
  double density_iterations_mean = 0;
  std::uint64_t density_iterations_max = 0;
  double divergence_iterations_mean = 0;
  std::uint64_t divergence_iterations_max = 0;
  double solver_density_error = 0;
  std::uint64_t iteration_cap_hits = 0;
  double wall_seconds = 0; ///< s spent simulating this frame (not writing it)
  /// Probe samples taken up to and including this frame (cumulative; the rows of probes.csv a
  /// resume keeps), 0 without probes.
  std::uint64_t probe_samples = 0;
};

struct RunResult;

/// Where a resumed run starts: the state after frame `frame` and the records of frames
/// 0..frame (read from a checkpoint file).
struct ResumePoint {
  int frame = -1;                   ///< last whole frame; -1 = start from the scene
  std::vector<char> state;          ///< Solver::checkpoint() bytes taken after that frame
  std::vector<FrameRecord> records; ///< frames 0..frame
};

/// How a run proceeds.
struct RunSettings {
  /// Frames to produce including frame 0 (the initial state); 0 = all of the scene's frames.
  int max_frames = 0;
  /// Called with each whole frame (ordered by id) and its record; write it from here.
  std::function<void(const cache::ParticleFrame& frame, const FrameRecord& record)> on_frame;
  /// Called before on_frame with the probe samples taken since the previous frame (frame 0:
  /// the sample at time 0); not called when the scene has no probes.
  std::function<void(const std::vector<ProbeSample>& samples, const FrameRecord& record)>
      on_probe_samples;
  /// Called with warnings (time step at its floor).
  std::function<void(const std::string& message)> on_warning;
  /// Called once the scene is sampled, before frame 0, with the run's fixed facts (particle
  /// counts, mass, stiffness, memory; no frames yet).
  std::function<void(const RunResult& header)> on_start;
  /// Called after on_frame with the solver state after that frame (Solver::checkpoint()) and
  /// the records so far: what a resumed run needs. Unset = no checkpoints taken.
  std::function<void(const FrameRecord& record, const std::vector<char>& state,
                     const std::vector<FrameRecord>& records)>
      on_checkpoint;
  /// Continue after resume.frame instead of starting at frame 0 (the frames up to it are not
  /// delivered again; their records are taken from resume.records).
  ResumePoint resume;
  /// Asked after each frame (after its checkpoint) whether to stop there; true ends the run
  /// cleanly with RunResult::finished false (tait simulate --time-budget). Unset = never.
  std::function<bool(const FrameRecord& record)> stop_after;
};

/// The outcome of a run.
struct RunResult {
  std::vector<std::string> effects; ///< names of the effects that ran
  std::size_t fluid_particles = 0;  ///< sampled at the start
  std::size_t boundary_particles = 0;
  double particle_mass = 0;         ///< kg
  double stiffness = 0;             ///< Tait k, Pa
  double speed_of_sound = 0;        ///< m/s
  std::string pressure_solver;      ///< "wcsph" or "dfsph"
  double surface_tension_sigma = 0; ///< N/m, 0 without surface tension (surface_tension_sigma())
  double surface_tension_coefficient = 0; ///< the model coefficient used (0 without)
  std::size_t memory_bytes = 0;
  WorkCounters counters;
  std::vector<FrameRecord> frames;
  double wall_seconds = 0;
  bool finished = true; ///< false when RunSettings::stop_after stopped it before its last frame
};

/// Runs the scene. Throws RunError (numerical blow-up: step, particle and quantity named) after
/// the last good frame was delivered; never delivers a frame with a non-finite value.
RunResult run_simulation(const Scene& scene, const RunSettings& settings);

/// A run.json "frames" entry, and back (for checkpoints).
nlohmann::json frame_record_json(const FrameRecord& record);
FrameRecord frame_record_from_json(const nlohmann::json& entry);

/// Writes a checkpoint file atomically: a one-line JSON header (format, frame, records, byte
/// count) followed by the state bytes.
void write_checkpoint_file(const std::string& path, const FrameRecord& record,
                           const std::vector<char>& state, const std::vector<FrameRecord>& records);
/// Reads a checkpoint file; throws InputError naming the file if it is damaged.
ResumePoint read_checkpoint_file(const std::string& path);

/// The run.json document (the keys of docs/pipeline.md, "Reports"); `threads` as used.
nlohmann::json run_report(const Scene& scene, const RunResult& result, int threads);

} // namespace tait::sim
