// End to end on a tiny scene: simulate -> reconstruct -> compare, `tait run`, kill-and-resume of
// a reconstruction batch, frame selection. Reports are checked against the files they describe.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <nlohmann/json.hpp>

#include "run_command.h"
#include "tait/atomic_file.h"
#include "tait/cache/frame.h"
#include "tait/reconstruct/mesh_info.h"
#include "test_support.h"
#include "tiny_scene.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::kTinyFrames;
using test::kTinyScene;
using test::run_tait;

nlohmann::json read_json(const std::string& path) {
  return nlohmann::json::parse(test::slurp(path));
}

// Simulates the tiny scene once per test binary run into a shared folder.
class EndToEnd : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    dir_ = new test::ScratchDir("end_to_end");
    scene_ = dir_->file("tiny.json");
    write_file_atomically(scene_, kTinyScene);
    const auto result = run_tait("simulate '" + scene_ + "' -o '" + dir_->file("sim") + "' --quiet",
                                 dir_->path().string());
    ASSERT_EQ(result.status, 0) << result.err;
    cache_ = dir_->file("sim/cache");
  }
  static void TearDownTestSuite() { delete dir_; }

  static test::ScratchDir* dir_;
  static std::string scene_, cache_;
};
test::ScratchDir* EndToEnd::dir_ = nullptr;
std::string EndToEnd::scene_, EndToEnd::cache_;

TEST_F(EndToEnd, SimulateWritesEveryFrameAndARunReportThatAgrees) {
  const auto frames = cache::list_frames(cache_);
  ASSERT_EQ(frames.size(), static_cast<std::size_t>(kTinyFrames));
  const auto report = read_json(cache_ + "/run.json");
  ASSERT_EQ(report["frames"].size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(report["frames"][i]["frame"].get<int>(), frames[i].first);
    const auto [meta, count] = cache::read_frame_header(frames[i].second);
    EXPECT_EQ(count, report["fluid_particles"].get<std::size_t>());
    EXPECT_NEAR(meta.time, report["frames"][i]["time"].get<double>(), 1e-12);
  }
  for (const char* key :
       {"scene", "effects", "fluid_particles", "boundary_particles", "threads", "wall_seconds"})
    EXPECT_TRUE(report.contains(key)) << key;
}

TEST_F(EndToEnd, ReconstructAndCompareProduceEveryFileTheirReportsName) {
  const std::string mesh = dir_->file("mesh");
  auto result =
      run_tait("reconstruct '" + cache_ + "' -o '" + mesh + "' --kernel aniso --format ply --quiet",
               dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto report = read_json(mesh + "/report.json");
  ASSERT_EQ(report["frames"].size(), static_cast<std::size_t>(kTinyFrames));
  EXPECT_EQ(files_in(mesh, ".ply").size(), static_cast<std::size_t>(kTinyFrames));
  for (const auto& frame : report["frames"]) {
    const std::string output = frame["output"].get<std::string>();
    ASSERT_TRUE(fs::exists(output)) << output;
    const auto summary = reconstruct::summarize_mesh_file(output);
    EXPECT_EQ(summary.triangles, frame["triangles"].get<std::size_t>()) << output;
    EXPECT_TRUE(frame["closed"].get<bool>()) << output;
    EXPECT_GT(frame["volume"].get<double>(), 0.0) << output;
  }

  const std::string compare = dir_->file("compare");
  result = run_tait("compare '" + cache_ + "/frame_00006.vdb' -o '" + compare + "' --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto metrics = read_json(compare + "/metrics.json");
  for (const char* method : {"iso", "aniso", "openvdb"}) {
    ASSERT_TRUE(metrics.contains(method)) << method;
    const auto& m = metrics[method];
    const std::string file = compare + "/" + m["mesh"].get<std::string>();
    ASSERT_TRUE(fs::exists(file)) << file;
    EXPECT_EQ(reconstruct::summarize_mesh_file(file).triangles, m["triangles"].get<std::size_t>());
    for (const char* key :
         {"seconds", "area", "volume", "volume_error", "smoothness", "closed", "manifold"})
      EXPECT_TRUE(m.contains(key)) << method << "." << key;
  }
  EXPECT_EQ(metrics["distances"].size(), 3u);
  EXPECT_TRUE(fs::exists(compare + "/preview.png"));
  EXPECT_GT(fs::file_size(compare + "/preview.png"), 1000u);
}

TEST_F(EndToEnd, FrameRangesSelectExactlyTheFramesAskedFor) {
  const std::string mesh = dir_->file("range");
  auto result = run_tait("reconstruct '" + cache_ + "' -o '" + mesh +
                             "' --kernel iso --format ply --frames 1:5:2 --quiet",
                         dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(files_in(mesh, ".ply"),
            (std::set<std::string>{"frame_00001.ply", "frame_00003.ply", "frame_00005.ply"}));
  for (const char* bad : {"5:1", "2:4:0", "50:60", "x"}) {
    result = run_tait("reconstruct '" + cache_ + "' -o '" + dir_->file("bad") + "' --frames " + bad,
                      dir_->path().string());
    EXPECT_EQ(result.status, 2) << bad << ": " << result.err;
    EXPECT_EQ(test::line_count(result.err), 1) << bad << ": " << result.err;
  }
}

TEST_F(EndToEnd, KilledBatchResumesToExactlyTheUninterruptedOutputs) {
  const std::string whole = dir_->file("whole"), resumed = dir_->file("resumed");
  auto result =
      run_tait("reconstruct '" + cache_ + "' -o '" + whole + "' --kernel iso --format ply --quiet",
               dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  // Killed with SIGKILL (no clean-up of any kind) right after its third mesh is published.
  result = run_tait("reconstruct '" + cache_ + "' -o '" + resumed +
                        "' --kernel iso --format ply --quiet",
                    dir_->path().string(), "TAIT_FAULT_KILL_AFTER_FRAMES=3");
  EXPECT_EQ(result.status, -1) << "the batch was not killed: " << result.err;
  const auto partial = files_in(resumed, ".ply");
  EXPECT_GE(partial.size(), 3u);
  EXPECT_LT(partial.size(), static_cast<std::size_t>(kTinyFrames));
  result = run_tait("reconstruct '" + cache_ + "' -o '" + resumed +
                        "' --kernel iso --format ply --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto report = read_json(resumed + "/report.json");
  std::size_t skipped = 0;
  for (const auto& frame : report["frames"])
    skipped += frame["skipped"].get<bool>();
  EXPECT_EQ(skipped, partial.size());
  ASSERT_EQ(files_in(resumed, ".ply"), files_in(whole, ".ply"));
  for (const auto& name : files_in(whole, ".ply"))
    EXPECT_EQ(test::slurp(whole + "/" + name), test::slurp(resumed + "/" + name)) << name;
  // Nothing else is left behind (no temporary files from the killed run become outputs).
  for (const auto& entry : fs::directory_iterator(resumed)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name.rfind('.', 0) == 0 || name == "report.json" ||
                entry.path().extension() == ".ply")
        << name;
  }
}

TEST_F(EndToEnd, KilledSimulationResumesToBitIdenticalCaches) {
  // Killed twice with SIGKILL: once right after frame 2's file was published but before its
  // checkpoint (the rerun must redo frame 2), once right after a checkpoint; then resumed to
  // the end. Every frame file must equal the uninterrupted run's byte for byte.
  const std::string out = dir_->file("killed_sim");
  auto result = run_tait("simulate '" + scene_ + "' -o '" + out + "' --quiet",
                         dir_->path().string(), "TAIT_FAULT_KILL_AFTER_FRAMES=3");
  ASSERT_EQ(result.status, -1) << "the run was not killed: " << result.err;
  const std::string cache = out + "/cache";
  EXPECT_EQ(files_in(cache, ".vdb").size(), 3u);
  result = run_tait("simulate '" + scene_ + "' -o '" + out + "' --resume --quiet",
                    dir_->path().string(), "TAIT_FAULT_KILL_AFTER_CHECKPOINTS=2");
  ASSERT_EQ(result.status, -1) << "the resumed run was not killed: " << result.err;
  // Resumed after frame 1 (the last checkpoint), so two more checkpoints: frames 2 and 3.
  EXPECT_EQ(files_in(cache, ".vdb").size(), 4u);
  result = run_tait("simulate '" + scene_ + "' -o '" + out + "' --resume --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  ASSERT_EQ(files_in(cache, ".vdb"), files_in(cache_, ".vdb"));
  for (const auto& name : files_in(cache_, ".vdb"))
    EXPECT_EQ(test::slurp(cache_ + "/" + name), test::slurp(cache + "/" + name)) << name;
  const auto whole = read_json(cache_ + "/run.json"), resumed = read_json(cache + "/run.json");
  EXPECT_EQ(resumed["resumed_after_frame"].get<int>(), 3);
  EXPECT_EQ(resumed["steps"], whole["steps"]);
  EXPECT_EQ(resumed["counters"]["steps"], whole["counters"]["steps"]);
  ASSERT_EQ(resumed["frames"].size(), whole["frames"].size());
  for (std::size_t f = 0; f < whole["frames"].size(); ++f) {
    EXPECT_EQ(resumed["frames"][f]["steps"], whole["frames"][f]["steps"]) << f;
    EXPECT_EQ(resumed["frames"][f]["kinetic_energy"], whole["frames"][f]["kinetic_energy"]) << f;
  }
  // Nothing but frames, run.json and the checkpoint is left (no temporary files).
  for (const auto& entry : fs::directory_iterator(cache)) {
    const std::string name = entry.path().filename().string();
    EXPECT_TRUE(name == "run.json" || name == "checkpoint.tait" ||
                entry.path().extension() == ".vdb")
        << name;
  }
  // A checkpoint of another scene is refused, naming the checkpoint file.
  std::string other = kTinyScene;
  const std::string from = "\"viscosity\": 0.01";
  other.replace(other.find(from), from.size(), "\"viscosity\": 0.02");
  const std::string other_scene = dir_->file("other.json");
  write_file_atomically(other_scene, other);
  result = run_tait("simulate '" + other_scene + "' -o '" + out + "' --resume --quiet",
                    dir_->path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find("checkpoint.tait"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("scene"), std::string::npos) << result.err;
}

TEST_F(EndToEnd, KilledDfsphSimulationResumesToBitIdenticalCachesForAnyThreadCount) {
  // The tiny scene with DFSPH: the warm-start pressures and the frames' pressure average are in
  // the checkpoint, so a run killed after frame 2 and resumed writes the bytes of an
  // uninterrupted run, and one thread writes the bytes of two.
  std::string text = kTinyScene;
  const std::string eos = R"(, "density_error": 0.01, "exponent": 7})";
  text.replace(text.find(eos), eos.size(), "}");
  const std::string gravity = R"("gravity": [0, -9.81, 0],)";
  text.replace(text.find(gravity), gravity.size(),
               gravity + R"( "solver": {"pressure_solver": "dfsph"},)");
  const std::string scene = dir_->file("tiny_dfsph.json");
  write_file_atomically(scene, text);
  const std::string whole = dir_->file("dfsph_whole"), one = dir_->file("dfsph_one_thread");
  const std::string killed = dir_->file("dfsph_killed");
  auto result =
      run_tait("simulate '" + scene + "' -o '" + whole + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(read_json(whole + "/cache/run.json")["pressure_solver"], "dfsph");
  result = run_tait("simulate '" + scene + "' -o '" + one + "' --threads 1 --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --quiet", dir_->path().string(),
                    "TAIT_FAULT_KILL_AFTER_FRAMES=3");
  ASSERT_EQ(result.status, -1) << "the run was not killed: " << result.err;
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --resume --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto frames = files_in(whole + "/cache", ".vdb");
  ASSERT_EQ(frames.size(), std::size_t(kTinyFrames));
  ASSERT_EQ(files_in(killed + "/cache", ".vdb"), frames);
  ASSERT_EQ(files_in(one + "/cache", ".vdb"), frames);
  for (const auto& name : frames) {
    const std::string bytes = test::slurp(whole + "/cache/" + name);
    EXPECT_EQ(bytes, test::slurp(killed + "/cache/" + name)) << name;
    EXPECT_EQ(bytes, test::slurp(one + "/cache/" + name)) << name;
  }
}

// A checkpoint written by the build before the solver-core redesign (tests/data/checkpoints:
// the memcpy'd format "tait-checkpoint-2") is refused by --resume with one line naming its format
// and what to do, exit 2, and nothing in the output folder is touched.
TEST_F(EndToEnd, ResumeRefusesACheckpointOfAnOlderFormatByName) {
  const std::string data = std::string(TAIT_SOURCE_DIR) + "/tests/data/checkpoints";
  const fs::path out = dir_->file("old_checkpoint");
  fs::create_directories(out / "cache");
  fs::copy_file(data + "/format2.tait", out / "cache" / "checkpoint.tait");
  const auto result =
      run_tait("simulate '" + data + "/tiny_scene.json' -o '" + out.string() + "' --resume --quiet",
               dir_->path().string());
  EXPECT_EQ(result.status, 2) << result.err;
  EXPECT_NE(result.err.find("checkpoint.tait"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("tait-checkpoint-2"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("rerun without --resume"), std::string::npos) << result.err;
  EXPECT_EQ(std::count(result.err.begin(), result.err.end(), '\n'), 1) << result.err;
  EXPECT_TRUE(files_in(out / "cache", ".vdb").empty());
}

TEST_F(EndToEnd, RunSimulatesAndReconstructsAsTheSceneSays) {
  const std::string out = dir_->file("run");
  const auto result =
      run_tait("run '" + scene_ + "' -o '" + out + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(cache::list_frames(out + "/cache").size(), static_cast<std::size_t>(kTinyFrames));
  EXPECT_EQ(files_in(out + "/mesh", ".ply").size(), static_cast<std::size_t>(kTinyFrames));
  const auto report = read_json(out + "/mesh/report.json");
  EXPECT_EQ(report["kernel"].get<std::string>(), "aniso");
  EXPECT_EQ(report["frames"].size(), static_cast<std::size_t>(kTinyFrames));
  // The cache of `run` is the cache of `simulate`: same scene, same bytes.
  for (const auto& [index, path] : cache::list_frames(cache_))
    EXPECT_EQ(test::slurp(path), test::slurp(out + "/cache/" + cache::frame_file_name(index)));
}

// One set of meshing settings: the scene's block overrides the library's defaults field by
// field, for `tait run` and for `tait reconstruct --scene`, and the command line overrides both;
// what is not given stays the default (here the kernel, aniso).
TEST_F(EndToEnd, EveryCommandMeshesWithTheScenesBlockOverTheDefaults) {
  std::string text = test::slurp(scene_);
  const std::string block =
      R"("reconstruction": {"kernel": "aniso", "voxel_size": 0.5, "format": "ply"})";
  ASSERT_NE(text.find(block), std::string::npos);
  text.replace(text.find(block), block.size(),
               R"("reconstruction": {"format": "obj", "thin_features": "off", "voxel_size": 0.9})");
  const std::string scene = dir_->file("block.json");
  write_file_atomically(scene, text);

  const std::string out = dir_->file("block_run");
  auto result =
      run_tait("run '" + scene + "' -o '" + out + "' --frames 2 --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(files_in(out + "/mesh", ".obj").size(), 2u);
  auto report = read_json(out + "/mesh/report.json");
  EXPECT_EQ(report["kernel"].get<std::string>(), "aniso"); // the default: not in the block
  EXPECT_EQ(report["thin_features"].get<std::string>(), "off");
  EXPECT_DOUBLE_EQ(report["voxel_size_spacings"].get<double>(), 0.9);

  const std::string mesh = dir_->file("block_mesh");
  result = run_tait("reconstruct '" + out + "/cache' -o '" + mesh + "' --scene '" + scene +
                        "' --kernel iso --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(files_in(mesh, ".obj").size(), 2u);
  report = read_json(mesh + "/report.json");
  EXPECT_EQ(report["kernel"].get<std::string>(), "iso"); // the command line over the block
  EXPECT_EQ(report["thin_features"].get<std::string>(), "off");
  EXPECT_DOUBLE_EQ(report["voxel_size_spacings"].get<double>(), 0.9);
  for (const auto& frame : report["frames"]) {
    EXPECT_EQ(frame["refinement"].get<int>(), 1);
    EXPECT_GT(frame["voxel_size"].get<double>(), 0.0);
  }

  // A bad key in the block stops the run before anything is simulated, naming the key.
  text.replace(text.find("\"thin_features\""), 15, "\"thin_feature\"");
  write_file_atomically(scene, text);
  result = run_tait("simulate '" + scene + "' -o '" + dir_->file("bad_block") + "' --quiet",
                    dir_->path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find("reconstruction.thin_feature: unknown key (did you mean "
                            "\"thin_features\"?)"),
            std::string::npos)
      << result.err;
}

// Particle counts that change per frame: an emitter adds fluid (fresh ids) while an open face
// removes what leaves. The caches must carry it, a killed run must resume to the same bytes
// (the emitters' state is in the checkpoint), and reconstruction must mesh every frame.
constexpr const char* kChangingScene = R"({
  "name": "jet_through_opening",
  "container": {"min": [0, 0, 0], "max": [0.4, 0.3, 0.2], "open": ["x_max"]},
  "particle_spacing": 0.02,
  "fluid": [{"box": {"min": [0, 0, 0], "max": [0.16, 0.1, 0.2]}}],
  "emitters": [{"shape": "circle", "center": [0.06, 0.22, 0.1], "radius": 0.03,
                "velocity": [2, 0, 0], "start": 0, "end": 0.25}],
  "material": {"rest_density": 1000, "viscosity": 0.01, "density_error": 0.01},
  "gravity": [0, -9.81, 0],
  "effects": ["gravity", "pressure", "viscosity", "walls"],
  "time": {"duration": 0.4, "fps": 20},
  "reconstruction": {"kernel": "iso", "voxel_size": 0.75, "format": "ply"}
})";

TEST_F(EndToEnd, ChangingParticleCountsAreCachedResumedAndMeshed) {
  const std::string scene = dir_->file("changing.json");
  write_file_atomically(scene, kChangingScene);
  const std::string whole = dir_->file("changing_whole"), killed = dir_->file("changing_killed");
  auto result =
      run_tait("simulate '" + scene + "' -o '" + whole + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto report = read_json(whole + "/cache/run.json");
  EXPECT_GT(report["particles_emitted"].get<std::uint64_t>(), 0u);
  EXPECT_GT(report["particles_removed"].get<std::uint64_t>(), 0u);
  std::set<std::uint64_t> counts;
  for (const auto& f : report["frames"]) {
    counts.insert(f["particles"].get<std::uint64_t>());
    // Conservation of particles: present = sampled + emitted - removed, at every frame.
    EXPECT_EQ(f["particles"].get<std::uint64_t>(), report["fluid_particles"].get<std::uint64_t>() +
                                                       f["emitted"].get<std::uint64_t>() -
                                                       f["removed"].get<std::uint64_t>());
  }
  EXPECT_GE(counts.size(), 4u) << "the count should change from frame to frame";
  // Killed after 4 frames, resumed: the same bytes.
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --quiet", dir_->path().string(),
                    "TAIT_FAULT_KILL_AFTER_FRAMES=4");
  ASSERT_EQ(result.status, -1) << "the run was not killed: " << result.err;
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --resume --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  ASSERT_EQ(files_in(killed + "/cache", ".vdb"), files_in(whole + "/cache", ".vdb"));
  for (const auto& name : files_in(whole + "/cache", ".vdb"))
    EXPECT_EQ(test::slurp(whole + "/cache/" + name), test::slurp(killed + "/cache/" + name))
        << name;
  // Every frame meshes, with the frame's own particle count.
  const std::string mesh = dir_->file("changing_mesh");
  result = run_tait("reconstruct '" + whole + "/cache' -o '" + mesh + "' --quiet",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const auto meshed = read_json(mesh + "/report.json");
  ASSERT_EQ(meshed["frames"].size(), report["frames"].size());
  for (std::size_t f = 0; f < report["frames"].size(); ++f) {
    EXPECT_EQ(meshed["frames"][f]["particles"], report["frames"][f]["particles"]) << f;
    EXPECT_GT(meshed["frames"][f]["triangles"].get<std::uint64_t>(), 0u) << f;
  }
}

} // namespace
} // namespace tait
