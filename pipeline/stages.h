// The two stages as the batch commands drive them: simulate a scene into a cache folder, and the
// report of a meshing batch. `simulate` and `run` share the first, `reconstruct` and `run` the
// second, so the files and reports they write are the same.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common.h"
#include "tait/reconstruct/frame_job.h"
#include "tait/sim/run.h"
#include "tait/sim/scene.h"

namespace tait::cli {

/// Simulates `scene`, publishing OUT/cache/frame_%05d.vdb (atomically) and OUT/cache/run.json
/// (rewritten after every frame, so a killed run still has its record). `max_frames` 0 = the
/// scene's frames. `on_written(frame, path)` is called after each frame file is in place.
/// Progress advances once per frame. Returns the run's result (run.json's contents).
/// After every frame the solver state goes to OUT/cache/checkpoint.tait (atomically, after the
/// frame file); with `resume`, a run finds it there and continues after its frame, so a killed
/// run's rerun writes the same bytes an uninterrupted run would have (frames it finds already
/// written are not delivered to on_written again). With `time_budget` > 0 (seconds from the
/// call) the run stops cleanly at the first frame boundary after which the next frame is not
/// expected to finish within the budget (checkpoint written, RunResult::finished false, run.json
/// "finished": false and "stopped_for_time_budget": true); it always computes at least one frame.
sim::RunResult simulate_to_cache(const sim::Scene& scene, const std::string& out, int max_frames,
                                 const CommonOptions& common, Progress& progress,
                                 const std::function<void(int, const std::string&)>& on_written,
                                 bool resume = false, double time_budget = 0.0);

/// Exit status of `tait simulate --time-budget` when it stopped before the last frame: not
/// finished, resume me (sysexits' EX_TEMPFAIL, "try again later").
inline constexpr int kExitNotFinished = 75;

/// File name of the simulation checkpoint inside a cache folder.
inline constexpr const char* kCheckpointFile = "checkpoint.tait";

/// Frames `simulate_to_cache` will produce for `max_frames` (0 = all of the scene's).
int frames_to_simulate(const sim::Scene& scene, int max_frames);

/// One report.json "frames" entry (the keys of docs/reconstruction.md, "report.json", plus seconds
/// per phase).
nlohmann::json mesh_frame_entry(const reconstruct::FrameOutcome& outcome);

/// This machine's host name ("" when it cannot be read), for the reports.
std::string host_name();

/// The whole DIR/report.json of a meshing batch; `spacing` (m, 0 = unknown) gives the voxel
/// size in metres.
nlohmann::json mesh_report(const reconstruct::ReconstructionSettings& settings,
                           reconstruct::MeshFormat format, int threads, double wall_seconds,
                           double spacing, const std::vector<reconstruct::FrameOutcome>& outcomes);

} // namespace tait::cli
