// Batch work beyond one machine, without a scheduler: `tait simulate --time-budget` as a chain of
// invocations, the job scripts `tait submit --dry-run` writes, and `tait merge-reports`. The real
// Slurm test is test_slurm.py (ctest label slurm).
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <regex>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "run_command.h"
#include "tait/atomic_file.h"
#include "tait/cache/frame.h"
#include "test_support.h"
#include "tiny_scene.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
using test::files_in;
using test::kTinyFrames;
using test::kTinyScene;
using test::run_tait;

class Cluster : public ::testing::Test {
protected:
  void SetUp() override {
    dir_ = std::make_unique<test::ScratchDir>("cluster");
    scene_ = dir_->file("tiny.json");
    write_file_atomically(scene_, kTinyScene);
  }
  std::unique_ptr<test::ScratchDir> dir_;
  std::string scene_;
};

TEST_F(Cluster, TimeBudgetedSimulationsChainToBitIdenticalCaches) {
  const std::string whole = dir_->file("whole"), chained = dir_->file("chained");
  auto result =
      run_tait("simulate '" + scene_ + "' -o '" + whole + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  // A budget far below one frame's time: every invocation computes one frame (at least one, so
  // the chain always advances), checkpoints it and exits 75, until the last frame exits 0.
  int invocations = 0, status = 75;
  while (status == 75 && invocations < 2 * kTinyFrames) {
    result = run_tait("simulate '" + scene_ + "' -o '" + chained + "' --resume --time-budget 1e-6",
                      dir_->path().string());
    status = result.status;
    ++invocations;
    if (status == 75) {
      EXPECT_NE(result.err.find("--resume"), std::string::npos) << result.err;
      const auto report = nlohmann::json::parse(test::slurp(chained + "/cache/run.json"));
      EXPECT_FALSE(report["finished"].get<bool>());
      EXPECT_TRUE(report["stopped_for_time_budget"].get<bool>());
      EXPECT_EQ(report["frames"].size(), static_cast<std::size_t>(invocations));
    }
  }
  ASSERT_EQ(status, 0) << result.err;
  EXPECT_EQ(invocations, kTinyFrames);
  const auto report = nlohmann::json::parse(test::slurp(chained + "/cache/run.json"));
  EXPECT_TRUE(report["finished"].get<bool>());
  EXPECT_FALSE(report.contains("stopped_for_time_budget"));
  ASSERT_EQ(files_in(chained + "/cache", ".vdb"), files_in(whole + "/cache", ".vdb"));
  for (const auto& name : files_in(whole + "/cache", ".vdb"))
    EXPECT_EQ(test::slurp(whole + "/cache/" + name), test::slurp(chained + "/cache/" + name))
        << name;
  // A budget the whole run fits in finishes in one go.
  result = run_tait("simulate '" + scene_ + "' -o '" + dir_->file("roomy") +
                        "' --time-budget 3600 --quiet",
                    dir_->path().string());
  EXPECT_EQ(result.status, 0) << result.err;
  result = run_tait("simulate '" + scene_ + "' -o '" + whole + "' --time-budget -1",
                    dir_->path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find("--time-budget"), std::string::npos) << result.err;
}

// The frame ranges of the meshing array in a dry run's mesh.sh, as (first, last) pairs.
std::vector<std::pair<int, int>> mesh_ranges(const std::string& scripts) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(scripts, m, std::regex(R"(RANGES=\(([^)]*)\))"))) << scripts;
  std::vector<std::pair<int, int>> out;
  const std::string list = m[1].str();
  const std::regex range(R"((\d+):(\d+))");
  for (auto it = std::sregex_iterator(list.begin(), list.end(), range);
       it != std::sregex_iterator(); ++it)
    out.emplace_back(std::stoi((*it)[1].str()), std::stoi((*it)[2].str()));
  return out;
}

TEST_F(Cluster, SubmitDryRunShardsEveryFrameOnceAndBudgetsWithinTheLimit) {
  for (int tasks : {1, 3, 7, 50}) {
    const auto result = run_tait("submit '" + scene_ + "' -o '" + dir_->file("out") + "' --tasks " +
                                     std::to_string(tasks) + " --dry-run",
                                 dir_->path().string());
    ASSERT_EQ(result.status, 0) << result.err;
    const auto ranges = mesh_ranges(result.out);
    ASSERT_EQ(ranges.size(), static_cast<std::size_t>(std::min(tasks, kTinyFrames))) << tasks;
    int next = 0; // contiguous, in order, covering 0..frames-1 exactly once
    for (const auto& [first, last] : ranges) {
      EXPECT_EQ(first, next) << tasks;
      EXPECT_GE(last, first) << tasks;
      next = last + 1;
    }
    EXPECT_EQ(next, kTinyFrames) << tasks;
    EXPECT_NE(result.out.find("#SBATCH --array=0-" + std::to_string(ranges.size() - 1)),
              std::string::npos);
    EXPECT_NE(result.out.find("merge-reports"), std::string::npos);
    EXPECT_NE(result.out.find("simulate '" + scene_ + "'"), std::string::npos);
    EXPECT_FALSE(fs::exists(dir_->file("out"))) << "a dry run writes nothing";
  }
  // The simulation's budget: a 10-minute limit less 10% (60 s, above the 30 s minimum margin).
  auto result = run_tait("submit '" + scene_ + "' -o '" + dir_->file("out") +
                             "' --time-limit 10 --partition short --dry-run",
                         dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_NE(result.out.find("--time-budget 540 &\n"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("#SBATCH --time=10\n"), std::string::npos);
  EXPECT_NE(result.out.find("#SBATCH --partition=short\n"), std::string::npos);
  result = run_tait("submit '" + scene_ + "' -o '" + dir_->file("out") +
                        "' --time-limit 1-02:00 --dry-run",
                    dir_->path().string());
  EXPECT_NE(result.out.find("--time-budget 84240 &\n"), std::string::npos)
      << result.out; // 26 h - 10%
  // Errors: a time that is not Slurm's, a limit too short for the margin (exit 2); no sbatch on
  // PATH (exit 1, naming it).
  for (const char* bad : {"soon", "0", "0:20"}) {
    result = run_tait("submit '" + scene_ + "' -o '" + dir_->file("out") + "' --time-limit " +
                          std::string(bad),
                      dir_->path().string());
    EXPECT_EQ(result.status, 2) << bad;
    EXPECT_NE(result.err.find("--time-limit"), std::string::npos) << result.err;
  }
  result = run_tait("submit '" + scene_ + "' -o '" + dir_->file("out") + "'", dir_->path().string(),
                    "PATH=/nonexistent");
  EXPECT_EQ(result.status, 1);
  EXPECT_NE(result.err.find("'sbatch'"), std::string::npos) << result.err;
}

// Runs a bash command line in `dir` (stdin from /dev/null); returns its exit status.
int run_shell(const std::string& command, const fs::path& dir) {
  const std::string line = "cd '" + dir.string() + "' && " + command + " < /dev/null > '" +
                           (dir / ".shell.log").string() + "' 2>&1";
  const int raw = std::system(line.c_str());
  return WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
}

// Stand-ins for sbatch, scontrol, scancel and squeue: each appends its arguments to `calls`;
// sbatch prints the next job id (from 101), squeue prints the file `live` when there is one.
void write_stub_slurm(const fs::path& bin) {
  fs::create_directories(bin);
  const std::string log = "echo \"$(basename \"$0\") $*\" >> \"$(dirname \"$0\")/calls\"\n";
  write_file_atomically((bin / "sbatch").string(),
                        "#!/bin/bash\nd=$(dirname \"$0\")\nn=$(( $(cat \"$d/next\" 2>/dev/null "
                        "|| echo 100) + 1 ))\necho $n > \"$d/next\"\n" +
                            log + "echo $n\n");
  for (const char* name : {"scontrol", "scancel"})
    write_file_atomically((bin / name).string(), "#!/bin/bash\n" + log);
  write_file_atomically((bin / "squeue").string(),
                        "#!/bin/bash\ncat \"$(dirname \"$0\")/live\" 2>/dev/null\ntrue\n");
  for (const char* name : {"sbatch", "scontrol", "scancel", "squeue"})
    fs::permissions(bin / name, fs::perms::owner_all);
}

std::vector<std::string> lines_of(const std::string& path) {
  std::vector<std::string> out;
  std::istringstream in(test::slurp(path));
  for (std::string line; std::getline(in, line);)
    out.push_back(line);
  return out;
}

TEST_F(Cluster, SubmittedScriptsRunTheChainAgainstStandInSlurmCommands) {
  // The job scripts run as Slurm would run them, one after another, with stand-ins for the Slurm
  // commands: the chain advances one frame per job, each meshing chunk is released exactly once
  // when its frames exist, and the outputs equal tait run's. OUT has a space and a quote in it.
  const fs::path bin = dir_->path() / "bin";
  write_stub_slurm(bin);
  const std::string path = "PATH='" + bin.string() + "':\"$PATH\"";
  const std::string out = dir_->file("run one's");
  auto quoted = [](const std::string& p) { // bash single quotes
    std::string q = "'";
    for (char c : p)
      q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  ASSERT_EQ(run_shell(path + " " + TAIT_BINARY_DIR + "/bin/tait submit " + quoted(scene_) + " -o " +
                          quoted(out) + " --tasks 3 --sim-time-budget 1e-6 --quiet",
                      dir_->path()),
            0)
      << test::slurp((dir_->path() / ".shell.log").string());
  // mesh array 101 (held), merge 102, simulation 103
  auto calls = lines_of((bin / "calls").string());
  ASSERT_EQ(calls.size(), 3u);
  EXPECT_NE(calls[0].find("--hold"), std::string::npos) << calls[0];
  EXPECT_NE(calls[1].find("--dependency=afterok:101"), std::string::npos) << calls[1];
  EXPECT_NE(calls[2].find("TAIT_MESH_JOB=101"), std::string::npos) << calls[2];
  for (const char* script : {"mesh.sh", "merge.sh", "simulate.sh"})
    EXPECT_EQ(run_shell("bash -n " + quoted(out + "/slurm/" + script), dir_->path()), 0) << script;

  const std::string job_env = "TAIT_MESH_JOB=101 SLURM_CPUS_PER_TASK=1 " + path;
  int jobs = 0;
  for (std::size_t submitted = 1; jobs < 3 * kTinyFrames; ++jobs) {
    ASSERT_EQ(run_shell(job_env + " bash " + quoted(out + "/slurm/simulate.sh"), dir_->path()), 0)
        << test::slurp((dir_->path() / ".shell.log").string());
    std::size_t now = 0;
    for (const auto& line : lines_of((bin / "calls").string()))
      now += line.rfind("sbatch", 0) == 0 && line.find("simulate.sh") != std::string::npos;
    if (now == submitted) break; // no next job: the chain is done
    submitted = now;
  }
  EXPECT_EQ(jobs + 1, kTinyFrames) << "one frame per job";
  std::vector<std::string> releases;
  for (const auto& line : lines_of((bin / "calls").string())) {
    EXPECT_EQ(line.rfind("scancel", 0), std::string::npos) << line;
    if (line.rfind("scontrol", 0) == 0) releases.push_back(line);
  }
  EXPECT_EQ(releases, (std::vector<std::string>{"scontrol release 101_0", "scontrol release 101_1",
                                                "scontrol release 101_2"}));
  EXPECT_EQ(lines_of(out + "/slurm/simulation-jobs").size(), static_cast<std::size_t>(kTinyFrames));
  for (int task = 0; task < 3; ++task)
    ASSERT_EQ(run_shell("SLURM_ARRAY_TASK_ID=" + std::to_string(task) + " bash " +
                            quoted(out + "/slurm/mesh.sh"),
                        dir_->path()),
              0)
        << test::slurp((dir_->path() / ".shell.log").string());
  ASSERT_EQ(run_shell("bash " + quoted(out + "/slurm/merge.sh"), dir_->path()), 0);
  const auto merged = nlohmann::json::parse(test::slurp(out + "/mesh/report.json"));
  EXPECT_EQ(merged["frames"].size(), static_cast<std::size_t>(kTinyFrames));
  EXPECT_EQ(merged["tasks"].size(), 3u);
  const std::string local = dir_->file("local");
  auto result = run_tait("run '" + scene_ + "' -o '" + local + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  for (const char* sub : {"cache", "mesh"})
    for (const auto& entry : fs::directory_iterator(local + "/" + sub)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind("frame_", 0) != 0) continue;
      EXPECT_EQ(test::slurp(entry.path().string()), test::slurp(out + "/" + sub + "/" + name))
          << sub << "/" << name;
    }

  // A simulation that fails (a damaged checkpoint) cancels the meshing array, releases nothing.
  const std::string broken = dir_->file("broken");
  fs::remove(bin / "calls");
  ASSERT_EQ(run_shell(path + " " + TAIT_BINARY_DIR + "/bin/tait submit " + quoted(scene_) + " -o " +
                          quoted(broken) + " --tasks 2 --quiet",
                      dir_->path()),
            0);
  fs::create_directories(broken + "/cache");
  write_file_atomically(broken + "/cache/checkpoint.tait", "not a checkpoint\n");
  EXPECT_EQ(
      run_shell("TAIT_MESH_JOB=104 " + path + " bash " + quoted(broken + "/slurm/simulate.sh"),
                dir_->path()),
      2);
  calls = lines_of((bin / "calls").string());
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.back(), "scancel 104");
  for (const auto& line : calls)
    EXPECT_EQ(line.rfind("scontrol", 0), std::string::npos) << line;
  // Submitting again into an OUT whose jobs are still queued is refused, naming them.
  write_file_atomically((bin / "live").string(), "106\n");
  ASSERT_EQ(run_shell(path + " " + TAIT_BINARY_DIR + "/bin/tait submit " + quoted(scene_) + " -o " +
                          quoted(broken) + " --tasks 2",
                      dir_->path()),
            2);
  EXPECT_NE(test::slurp((dir_->path() / ".shell.log").string()).find("still queued or running"),
            std::string::npos);
}

TEST_F(Cluster, AJobWarnedBeforeItsLimitContinuesInTheNextJob) {
  // Slurm's warning before the time limit (--signal=B:TERM) arrives while a frame is running:
  // the job stops the solver, releases what is written, submits the next job and exits 0; the
  // next job resumes from the checkpoint and the cache equals an uninterrupted run's.
  const fs::path bin = dir_->path() / "bin";
  write_stub_slurm(bin);
  const std::string path = "PATH='" + bin.string() + "':\"$PATH\"";
  const std::string scene =
      std::string(TAIT_SOURCE_DIR) + "/data/scenes/corner_dam_break_preview.json";
  const std::string out = dir_->file("warned"), whole = dir_->file("whole");
  ASSERT_EQ(run_shell(path + " " + TAIT_BINARY_DIR + "/bin/tait submit '" + scene + "' -o '" + out +
                          "' --tasks 2 --frames 5 --time-limit 10 --quiet",
                      dir_->path()),
            0);
  EXPECT_NE(test::slurp(out + "/slurm/simulate.sh").find("#SBATCH --signal=B:TERM@"),
            std::string::npos);
  const std::string pid_file = dir_->file("job.pid");
  ASSERT_EQ(run_shell("(TAIT_MESH_JOB=101 SLURM_CPUS_PER_TASK=2 " + path + " bash '" + out +
                          "/slurm/simulate.sh' > '" + dir_->file("job.log") +
                          "' 2>&1 & echo $! > '" + pid_file + "')",
                      dir_->path()),
            0);
  const pid_t job = std::stoi(test::slurp(pid_file));
  // Warned once frame 2 is written (the preview scene takes about a second a frame here).
  for (int i = 0; i < 600 && !fs::exists(out + "/cache/frame_00002.vdb"); ++i)
    ::usleep(100000);
  ASSERT_TRUE(fs::exists(out + "/cache/frame_00002.vdb"));
  ASSERT_EQ(::kill(job, SIGTERM), 0);
  for (int i = 0; i < 600 && fs::exists("/proc/" + std::to_string(job)); ++i)
    ::usleep(100000);
  ASSERT_FALSE(fs::exists("/proc/" + std::to_string(job))) << "the warned job did not end";
  EXPECT_EQ(test::slurp(dir_->file("job.log")).find("meshing cancelled"), std::string::npos)
      << test::slurp(dir_->file("job.log"));
  const auto calls = lines_of((bin / "calls").string());
  ASSERT_FALSE(calls.empty());
  EXPECT_EQ(calls.back().rfind("sbatch", 0), 0u) << calls.back();
  EXPECT_NE(calls.back().find("simulate.sh"), std::string::npos) << "no next job: " << calls.back();
  EXPECT_LT(cache::list_frames(out + "/cache").size(), 5u) << "the warning came too late to test";
  // Frames 0..2 (the first chunk) were written before the warning: released on the way out.
  EXPECT_NE(std::find(calls.begin(), calls.end(), "scontrol release 101_0"), calls.end());
  // The next job of the chain finishes the run.
  ASSERT_EQ(run_shell("TAIT_MESH_JOB=101 SLURM_CPUS_PER_TASK=2 " + path + " bash '" + out +
                          "/slurm/simulate.sh'",
                      dir_->path()),
            0)
      << test::slurp((dir_->path() / ".shell.log").string());
  auto result = run_tait("simulate '" + scene + "' -o '" + whole + "' --frames 5 --quiet",
                         dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  ASSERT_EQ(files_in(out + "/cache", ".vdb"), files_in(whole + "/cache", ".vdb"));
  for (const auto& name : files_in(whole + "/cache", ".vdb"))
    EXPECT_EQ(test::slurp(whole + "/cache/" + name), test::slurp(out + "/cache/" + name)) << name;
}

TEST_F(Cluster, MergedReportsEqualOneBatchAndRefuseMismatches) {
  auto result = run_tait("simulate '" + scene_ + "' -o '" + dir_->file("run") + "' --quiet",
                         dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const std::string cache = dir_->file("run/cache"), common = " --kernel iso --format ply --quiet";
  result = run_tait("reconstruct '" + cache + "' -o '" + dir_->file("one") + "'" + common,
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  // Three shards into one folder, each with its own report, merged out of order.
  const char* shards[] = {"4:6", "0:1", "2:3"};
  std::string reports;
  for (int i = 0; i < 3; ++i) {
    const std::string report = dir_->file("shard" + std::to_string(i) + ".json");
    result = run_tait("reconstruct '" + cache + "' -o '" + dir_->file("many") + "' --frames " +
                          shards[i] + " --report '" + report + "'" + common,
                      dir_->path().string());
    ASSERT_EQ(result.status, 0) << result.err;
    reports += " '" + report + "'";
  }
  EXPECT_FALSE(fs::exists(dir_->file("many/report.json")));
  const std::string merged = dir_->file("many/report.json");
  result =
      run_tait("merge-reports" + reports + " -o '" + merged + "' --quiet", dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  auto one = nlohmann::json::parse(test::slurp(dir_->file("one/report.json")));
  auto many = nlohmann::json::parse(test::slurp(merged));
  EXPECT_EQ(many["tasks"].size(), 3u);
  // Equal apart from timings, thread counts, hosts, the tasks list and the output folder.
  auto strip = [](nlohmann::json doc, const std::string& folder) {
    for (const char* key : {"wall_seconds", "threads", "host", "tasks"})
      doc.erase(key);
    for (auto& frame : doc["frames"]) {
      for (const char* key : {"wall_seconds", "seconds"})
        frame.erase(key);
      std::string output = frame["output"];
      frame["output"] = output.substr(output.find(folder) + folder.size());
    }
    return doc;
  };
  EXPECT_EQ(strip(one, "/one/"), strip(many, "/many/"));
  for (int f = 0; f < kTinyFrames; ++f) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.ply", f);
    EXPECT_EQ(test::slurp(dir_->file(std::string("one/") + name)),
              test::slurp(dir_->file(std::string("many/") + name)))
        << name;
  }
  // A shard with another kernel, or a frame twice, is refused naming the report and the key.
  const std::string other = dir_->file("other.json");
  result = run_tait("reconstruct '" + cache + "' -o '" + dir_->file("aniso") +
                        "' --frames 0 --kernel aniso --format ply --quiet --report '" + other + "'",
                    dir_->path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  result =
      run_tait("merge-reports" + reports + " '" + other + "' -o '" + dir_->file("x.json") + "'",
               dir_->path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find("other.json"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("\"kernel\""), std::string::npos) << result.err;
  result = run_tait("merge-reports" + reports + reports + " -o '" + dir_->file("x.json") + "'",
                    dir_->path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find("frame 4 is also in"), std::string::npos) << result.err;
}

} // namespace
} // namespace tait
