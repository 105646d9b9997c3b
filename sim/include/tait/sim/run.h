// The simulation run: advances a scene frame by frame, hands each whole frame to a callback and
// records what ran (the run.json of DESIGN.md). The `tait simulate` command is a thin shell
// around run_simulation; tests and benchmarks call it directly.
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
  double time = 0;        ///< s
  std::uint64_t steps = 0; ///< steps taken since the previous frame
  double dt_min = 0, dt_max = 0; ///< s, over those steps (0 for frame 0)
  StateStats stats;
  std::uint64_t wall_clamps = 0;   ///< cumulative
  std::uint64_t dt_floor_hits = 0; ///< in this frame
  std::string dt_limit;            ///< what limited most of this frame's steps
  double wall_seconds = 0;         ///< s spent simulating this frame (not writing it)
};

struct RunResult;

/// How a run proceeds.
struct RunSettings {
  /// Frames to produce including frame 0 (the initial state); 0 = all of the scene's frames.
  int max_frames = 0;
  /// Called with each whole frame (ordered by id) and its record; write it from here.
  std::function<void(const cache::ParticleFrame& frame, const FrameRecord& record)> on_frame;
  /// Called with warnings (time step at its floor).
  std::function<void(const std::string& message)> on_warning;
  /// Called once the scene is sampled, before frame 0, with the run's fixed facts (particle
  /// counts, mass, stiffness, memory; no frames yet).
  std::function<void(const RunResult& header)> on_start;
};

/// The outcome of a run.
struct RunResult {
  std::vector<std::string> effects; ///< names of the effects that ran
  std::size_t fluid_particles = 0;
  std::size_t boundary_particles = 0;
  double particle_mass = 0;   ///< kg
  double stiffness = 0;       ///< Tait k, Pa
  double speed_of_sound = 0;  ///< m/s
  std::size_t memory_bytes = 0;
  WorkCounters counters;
  std::vector<FrameRecord> frames;
  double wall_seconds = 0;
};

/// Runs the scene. Throws RunError (numerical blow-up: step, particle and quantity named) after
/// the last good frame was delivered; never delivers a frame with a non-finite value.
RunResult run_simulation(const Scene& scene, const RunSettings& settings);

/// The run.json document (DESIGN.md keys plus solver details); `threads` as used.
nlohmann::json run_report(const Scene& scene, const RunResult& result, int threads);

} // namespace tait::sim
