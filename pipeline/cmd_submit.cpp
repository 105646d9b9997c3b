// tait submit SCENE.json -o OUT [--tasks N] [--partition P] [--time-limit T] [--frames N]
//             [--sim-cpus C] [--mesh-cpus C] [--sim-time-budget S] [--dry-run]
// Writes and submits with sbatch the Slurm job chain of a whole run (docs/pipeline.md, "On a
// Slurm cluster"): a job array of N meshing tasks over contiguous frame ranges, submitted held;
// the simulation, a chain of jobs each `tait simulate --resume --time-budget` within the time
// limit, which releases each meshing task once its frames are all in the cache (a dependency per
// chunk, so meshing starts while the solver runs on); and a merge job, after the whole array,
// that joins the tasks' reports into OUT/mesh/report.json. Slurm does all the scheduling.
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <regex>
#include <sstream>

#include "common.h"
#include "stages.h"
#include "tait/atomic_file.h"
#include "tait/cache/frame.h"
#include "tait/errors.h"
#include "tait/reconstruct/settings.h"
#include "tait/sim/scene.h"

namespace tait::cli {

namespace {

namespace fs = std::filesystem;

// The simulation's budget inside a job of limit L: L minus kBudgetMargin of it, and at least
// kBudgetMinimumMargin seconds, for start-up, the last checkpoint and Slurm's own slack.
constexpr double kBudgetMargin = 0.1;
constexpr double kBudgetMinimumMargin = 30.0; // s
// How often the simulation job looks for finished chunks to release (the watcher's poll).
constexpr int kReleasePollSeconds = 5;
// How long a meshing task waits for its frames to become visible on its node (shared file
// systems cache directory listings).
constexpr int kFrameVisibleSeconds = 300;

struct SubmitOptions {
  CommonOptions common;
  std::string scene;
  std::string out;
  int tasks = 4;
  std::string partition;
  std::string time_limit;
  int frames = 0;
  int sim_cpus = 2;
  int mesh_cpus = 1;
  double sim_time_budget = 0.0;
  bool dry_run = false;
};

// Slurm's time formats: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S. Returns seconds; throws InputError.
double parse_time_limit(const std::string& text) {
  static const std::regex days(R"((\d+)-(\d+)(?::(\d+))?(?::(\d+))?)");
  static const std::regex clock(R"((\d+)(?::(\d+))?(?::(\d+))?)");
  std::smatch m;
  auto num = [&](int i) { return m[i].matched ? std::stod(m[i].str()) : 0.0; };
  double seconds = -1;
  if (std::regex_match(text, m, days)) {
    seconds = num(1) * 86400 + num(2) * 3600 + num(3) * 60 + num(4);
  } else if (std::regex_match(text, m, clock)) {
    if (!m[2].matched)
      seconds = num(1) * 60; // M
    else if (!m[3].matched)
      seconds = num(1) * 60 + num(2); // M:S
    else
      seconds = num(1) * 3600 + num(2) * 60 + num(3); // H:M:S
  }
  if (!(seconds > 0))
    throw InputError("--time-limit: '" + text +
                     "' is not a Slurm time (M, M:S, H:M:S, D-H, D-H:M or D-H:M:S)");
  return seconds;
}

// A word for bash, single-quoted.
std::string quote(const std::string& word) {
  std::string out = "'";
  for (char c : word)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

struct Chunk {
  int first = 0;
  int last = 0;
};

// N contiguous ranges covering 0..total-1, the first ones one frame longer when N does not
// divide it.
std::vector<Chunk> chunks(int total, int tasks) {
  std::vector<Chunk> out;
  const int n = std::max(1, std::min(tasks, total));
  int next = 0;
  for (int i = 0; i < n; ++i) {
    const int size = total / n + (i < total % n ? 1 : 0);
    out.push_back({next, next + size - 1});
    next += size;
  }
  return out;
}

std::string sbatch_header(const std::string& name, int cpus, const SubmitOptions& options) {
  std::ostringstream h;
  h << "#!/bin/bash\n"
    << "#SBATCH --job-name=" << name << "\n"
    << "#SBATCH --cpus-per-task=" << cpus << "\n";
  if (!options.time_limit.empty()) h << "#SBATCH --time=" << options.time_limit << "\n";
  if (!options.partition.empty()) h << "#SBATCH --partition=" << options.partition << "\n";
  return h.str();
}

// Text safe inside a bash comment: printable ASCII only (a scene name is free text).
std::string comment_text(const std::string& text) {
  std::string out;
  for (char c : text)
    out += (c >= ' ' && c <= '~') ? c : '?';
  return out;
}

// A number as bash and tait read it back exactly (17 significant digits when needed).
std::string exact(double value) {
  std::ostringstream o;
  o << std::setprecision(17) << value;
  return o.str();
}

// The slack the simulation job keeps for Slurm's warning signal: killed mid-frame there, it
// still has a whole checkpoint, and releases and resubmits within these seconds.
constexpr int kTermLeadSeconds = 15;

struct Programs {
  std::string sbatch, scontrol, scancel, squeue;
};

struct Scripts {
  std::string simulate, mesh, merge;
};

// What the three job scripts are written from.
struct ScriptContext {
  const SubmitOptions& options;
  const sim::Scene& scene;
  const std::vector<Chunk>& ranges;
  const Programs& slurm_bin;
  std::string tait, scene_path;
  double budget;
  fs::path out, slurm;
  std::string cache;
};

// The meshing array: task i meshes RANGES[i] once its frames are visible.
std::string mesh_script(const ScriptContext& c) {
  std::ostringstream mesh;
  mesh << sbatch_header("tait-mesh", c.options.mesh_cpus, c.options) << "#SBATCH --array=0-"
       << c.ranges.size() - 1 << "\n"
       << "# Meshing task i of " << c.ranges.size() << " (tait submit): submitted held; the "
       << "simulation job releases it once frames RANGES[i] are all in the cache.\n"
       << "set -u\nCACHE=" << quote(c.cache) << "\nRANGES=(";
  for (const Chunk& c : c.ranges)
    mesh << " " << c.first << ":" << c.last;
  mesh << " )\n"
       << "range=${RANGES[$SLURM_ARRAY_TASK_ID]}\n"
       << "# On a shared file system this node may see the frames a little later than the\n"
       << "# simulation's node did: wait for them, up to " << kFrameVisibleSeconds << " s.\n"
       << "for ((waited = 0; ; waited += 2)); do\n"
       << "  missing=\n"
       << "  for ((f = ${range%:*}; f <= ${range#*:}; f++)); do\n"
       << "    [ -e \"$CACHE/$(printf frame_%05d.vdb \"$f\")\" ] || { missing=$f; break; }\n"
       << "  done\n"
       << "  [ -z \"$missing\" ] && break\n"
       << "  if [ \"$waited\" -ge " << kFrameVisibleSeconds << " ]; then\n"
       << "    echo \"tait: frame $missing of $range is not in $CACHE\" >&2; exit 1\n"
       << "  fi\n"
       << "  sleep 2\n"
       << "done\n"
       << "exec " << quote(c.tait) << " reconstruct \"$CACHE\" -o "
       << quote((c.out / "mesh").string()) << " --frames \"$range\" --scene " << quote(c.scene_path)
       << " --report " << quote((c.slurm / "mesh-report-").string())
       << "\"$SLURM_ARRAY_TASK_ID\".json --threads \"${SLURM_CPUS_PER_TASK:-" << c.options.mesh_cpus
       << "}\" --quiet\n";
  return mesh.str();
}

// The merge: the tasks' reports into OUT/mesh/report.json.
std::string merge_script(const ScriptContext& c) {
  std::ostringstream merge;
  merge << sbatch_header("tait-merge", 1, c.options)
        << "# Joins the meshing tasks' reports into OUT/mesh/report.json (tait submit).\n"
        << "set -u\nexec " << quote(c.tait) << " merge-reports";
  for (std::size_t i = 0; i < c.ranges.size(); ++i)
    merge << " " << quote((c.slurm / ("mesh-report-" + std::to_string(i) + ".json")).string());
  merge << " -o " << quote((c.out / "mesh" / "report.json").string()) << " --quiet\n";
  return merge.str();
}

// One job of the simulation chain, with the watcher that releases the meshing chunks.
std::string simulate_script(const ScriptContext& c) {
  std::ostringstream sim;
  sim << sbatch_header("tait-sim", c.options.sim_cpus, c.options);
  if (!c.options.time_limit.empty()) sim << "#SBATCH --signal=B:TERM@" << kTermLeadSeconds << "\n";
  sim << "# The simulation of " << comment_text(c.scene.name)
      << " (tait submit): one job of a chain.\n"
      << "# Each job continues from the checkpoint (--resume), stops at a frame boundary within\n"
      << "# its budget (exit " << kExitNotFinished << ") and submits the next; a watcher "
      << "releases each held meshing\n# task (array $TAIT_MESH_JOB) once its frames are all "
      << "written. If the simulation fails, or\n# cannot go on, the meshing array is cancelled "
      << "(and with it the merge).\n"
      << "set -u\n"
      << "SLURM_DIR=" << quote(c.slurm.string()) << "\nCACHE=" << quote(c.cache) << "\n"
      << "SBATCH=" << quote(c.slurm_bin.sbatch) << "\nSCONTROL=" << quote(c.slurm_bin.scontrol)
      << "\nSCANCEL=" << quote(c.slurm_bin.scancel) << "\nFIRST=(";
  for (const Chunk& c : c.ranges)
    sim << " " << c.first;
  sim << " )\nLAST=(";
  for (const Chunk& c : c.ranges)
    sim << " " << c.last;
  sim << " )\n"
      << "marker() { echo \"$SLURM_DIR/released-$TAIT_MESH_JOB-$1\"; }\n"
      << "chunk_written() {\n"
      << "  for ((f = FIRST[$1]; f <= LAST[$1]; f++)); do\n"
      << "    [ -e \"$CACHE/$(printf frame_%05d.vdb \"$f\")\" ] || return 1\n"
      << "  done\n"
      << "}\n"
      << "release_ready() {  # fails when a written chunk could not be released\n"
      << "  local failed=0\n"
      << "  for i in \"${!FIRST[@]}\"; do\n"
      << "    [ -e \"$(marker \"$i\")\" ] && continue\n"
      << "    chunk_written \"$i\" || continue\n"
      << "    for try in 1 2 3; do\n"
      << "      \"$SCONTROL\" release \"${TAIT_MESH_JOB}_$i\" && { touch \"$(marker \"$i\")\"; "
         "break; }\n"
      << "      sleep 2\n"
      << "    done\n"
      << "    [ -e \"$(marker \"$i\")\" ] || failed=1\n"
      << "  done\n"
      << "  return $failed\n"
      << "}\n"
      << "next_job() {\n"
      << "  local next\n"
      << "  next=$(\"$SBATCH\" --parsable --output=\"$SLURM_DIR/simulate-%j.log\" "
      << "--export=ALL,TAIT_MESH_JOB=\"$TAIT_MESH_JOB\" \"$SLURM_DIR/simulate.sh\") || return 1\n"
      << "  echo \"$next\" >> \"$SLURM_DIR/simulation-jobs\"\n"
      << "}\n"
      << "give_up() { \"$SCANCEL\" \"$TAIT_MESH_JOB\"; echo \"tait: $1; meshing cancelled\" >&2; "
         "exit 1; }\n"
      << "stamp() { stat -c %Y \"$CACHE/checkpoint.tait\" 2>/dev/null || echo none; }\n"
      << "started=$(stamp)\n"
      << "go_on() {  # after a clean stop: release what is written, continue in the next job\n"
      << "  release_ready || give_up \"scontrol could not release a meshing task\"\n"
      << "  next_job || give_up \"sbatch could not submit the next simulation job\"\n"
      << "  exit 0\n"
      << "}\n"
      << "on_term() {  # Slurm's warning before the time limit: a frame overran the budget\n"
      << "  kill -TERM \"$sim\" \"$watcher\" 2>/dev/null\n"
      << "  wait \"$sim\" 2>/dev/null\n"
      << "  [ \"$(stamp)\" != \"$started\" ] || give_up \"no frame finished within the job's "
         "time limit\"\n"
      << "  go_on\n"
      << "}\n"
      << "( while sleep " << kReleasePollSeconds << "; do release_ready; done ) &\n"
      << "watcher=$!\n"
      << quote(c.tait) << " simulate " << quote(c.scene_path) << " -o " << quote(c.out.string())
      << " --resume --threads \"${SLURM_CPUS_PER_TASK:-" << c.options.sim_cpus << "}\" --quiet";
  if (c.options.frames > 0) sim << " --frames " << c.options.frames;
  if (c.budget > 0) sim << " --time-budget " << exact(c.budget);
  sim << " &\nsim=$!\ntrap on_term TERM\n"
      << "wait \"$sim\"\nstatus=$?\n"
      << "kill \"$watcher\" 2>/dev/null\nwait \"$watcher\" 2>/dev/null\n"
      << "case $status in\n"
      << "  0) release_ready || give_up \"scontrol could not release a meshing task\"; exit 0 ;;\n"
      << "  " << kExitNotFinished << ") go_on ;;  # not finished: the next job resumes it\n"
      << "  *) \"$SCANCEL\" \"$TAIT_MESH_JOB\"; exit $status ;;  # failed: no meshing, no merge\n"
      << "esac\n";
  return sim.str();
}

Scripts write_scripts(const ScriptContext& c) {
  return {simulate_script(c), mesh_script(c), merge_script(c)};
}

void write_script(const fs::path& path, const std::string& text) {
  write_file_atomically(path.string(), text);
  ::chmod(path.c_str(), 0755);
}

// sbatch --parsable ARGS...; returns the job id (the part before any ";cluster"). sbatch's own
// words (stdout and stderr) go to `log` and into the error.
std::string sbatch(const std::string& program, std::vector<std::string> args,
                   const std::string& log) {
  args.insert(args.begin(), {program, "--parsable"});
  const int status = run_program(args, log, nullptr);
  std::ifstream in(log);
  std::string output((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!output.empty() && (output.back() == '\n' || output.back() == ' '))
    output.pop_back();
  const std::string id = output.substr(0, output.find_first_of(";\n"));
  if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw RunError("submit: sbatch failed (status " + std::to_string(status) + ") for " +
                   args.back() + (output.empty() ? "" : ": " + output));
  return id;
}

// Job ids of an earlier submission into OUT (its submit.json and simulation chain).
std::vector<std::string> earlier_jobs(const fs::path& slurm) {
  std::vector<std::string> ids;
  std::ifstream report(slurm / "submit.json");
  if (report) {
    try {
      const nlohmann::json doc = nlohmann::json::parse(report);
      for (const char* key : {"simulate", "mesh", "merge"})
        if (doc.contains("jobs") && doc["jobs"].contains(key)) ids.push_back(doc["jobs"][key]);
    } catch (const nlohmann::json::exception&) {
    }
  }
  std::ifstream chain(slurm / "simulation-jobs");
  for (std::string id; chain >> id;)
    ids.push_back(id);
  return ids;
}

// Options that become #SBATCH lines or bash words: no room for a newline or a quote there.
void check_script_safe(const SubmitOptions& options, const fs::path& out) {
  static const std::regex partition(R"([A-Za-z0-9_.,\-]+)");
  if (!options.partition.empty() && !std::regex_match(options.partition, partition))
    throw InputError("--partition: '" + options.partition + "' is not a Slurm partition name");
  const std::string path = out.string();
  if (path.find_first_of("\n\r%") != std::string::npos)
    throw InputError("-o: " + path + " holds a newline or '%' (Slurm reads % in log names)");
}

int run_submit(const SubmitOptions& options) {
  const sim::Scene scene = sim::load_scene(options.scene);
  reconstruct::parse_meshing_settings(scene.reconstruction, options.scene); // checked up front
  if (options.tasks < 1) throw InputError("--tasks: must be at least 1");
  if (options.frames < 0) throw InputError("--frames: must not be negative");
  if (options.sim_cpus < 1 || options.mesh_cpus < 1)
    throw InputError("--sim-cpus and --mesh-cpus: must be at least 1");
  double budget = options.sim_time_budget;
  if (!std::isfinite(budget) || budget < 0)
    throw InputError("--sim-time-budget: must be a number of seconds, not negative");
  if (!options.time_limit.empty()) {
    const double limit = parse_time_limit(options.time_limit);
    if (budget == 0) budget = limit - std::max(kBudgetMargin * limit, kBudgetMinimumMargin);
    if (budget <= 0 || budget >= limit)
      throw InputError("--time-limit " + options.time_limit +
                       ": too short for the simulation's margin; give --sim-time-budget SECONDS");
  }
  const fs::path out = fs::absolute(options.out);
  check_script_safe(options, out);
  const fs::path cache_dir = out / "cache";
  // Frames already in OUT/cache are only this run's when a checkpoint of it is there (a
  // resubmission resumes it; the solver refuses a checkpoint of another scene).
  if (fs::is_directory(cache_dir) && !cache::list_frames(cache_dir.string()).empty() &&
      !fs::exists(cache_dir / kCheckpointFile))
    throw InputError(cache_dir.string() +
                     ": holds frames but no checkpoint; choose an empty OUT or remove them");
  const int total = frames_to_simulate(scene, options.frames);
  const std::vector<Chunk> ranges = chunks(total, options.tasks);
  std::error_code ec;
  const std::string tait = fs::read_symlink("/proc/self/exe", ec).string();
  const std::string scene_path = fs::absolute(options.scene).string();
  const fs::path slurm = out / "slurm";
  // Slurm's programs by path. A dry run needs none installed here: its scripts then name them as
  // the nodes' PATH finds them.
  auto locate = [&](const char* name) {
    std::string path = find_program(name);
    if (path.empty() && !options.dry_run)
      throw RunError(std::string("submit: the program '") + name +
                     "' is not installed (not on PATH); install Slurm's client (Debian's "
                     "slurm-wlm; scripts/install-deps does)");
    return path.empty() ? std::string(name) : path;
  };
  const Programs bin{locate("sbatch"), locate("scontrol"), locate("scancel"), locate("squeue")};
  const ScriptContext context{options,    scene,  ranges, bin,           tait,
                              scene_path, budget, out,    out / "slurm", (out / "cache").string()};

  if (options.dry_run) {
    const Scripts scripts = write_scripts(context);
    std::cout << "# " << (slurm / "mesh.sh").string() << "\n"
              << scripts.mesh << "\n# " << (slurm / "merge.sh").string() << "\n"
              << scripts.merge << "\n# " << (slurm / "simulate.sh").string() << "\n"
              << scripts.simulate;
    return 0;
  }
  // An earlier submission into OUT that is still queued or running would write the same cache.
  if (const auto ids = earlier_jobs(slurm); !ids.empty()) {
    std::string list;
    for (const auto& id : ids)
      list += (list.empty() ? "" : ",") + id;
    std::string live;
    run_program({bin.squeue, "-h", "-o", "%A", "-j", list}, "", &live);
    if (live.find_first_of("0123456789") != std::string::npos)
      throw InputError(out.string() +
                       ": an earlier submission's jobs are still queued or "
                       "running (" +
                       list + "); wait for them or scancel them");
  }
  const Scripts scripts = write_scripts(context);
  fs::create_directories(slurm);
  fs::create_directories(out / "mesh");
  write_script(slurm / "mesh.sh", scripts.mesh);
  write_script(slurm / "merge.sh", scripts.merge);
  write_script(slurm / "simulate.sh", scripts.simulate);
  const std::string log = (slurm / "sbatch.log").string();

  // Submitted in this order so the simulation knows the array it releases; if a later sbatch
  // fails, the jobs already queued are cancelled (nothing is left held forever).
  std::vector<std::string> submitted;
  auto submit = [&](std::vector<std::string> args) {
    try {
      submitted.push_back(sbatch(bin.sbatch, std::move(args), log));
    } catch (...) {
      for (const std::string& id : submitted)
        run_program({bin.scancel, id}, "", nullptr);
      throw;
    }
    return submitted.back();
  };
  const std::string mesh_job = submit(
      {"--hold", "--output=" + (slurm / "mesh-%a.log").string(), (slurm / "mesh.sh").string()});
  const std::string merge_job =
      submit({"--dependency=afterok:" + mesh_job, "--kill-on-invalid-dep=yes",
              "--output=" + (slurm / "merge.log").string(), (slurm / "merge.sh").string()});
  const std::string sim_job = submit({"--export=ALL,TAIT_MESH_JOB=" + mesh_job,
                                      "--output=" + (slurm / "simulate-%j.log").string(),
                                      (slurm / "simulate.sh").string()});
  write_file_atomically((slurm / "simulation-jobs").string(), sim_job + "\n");

  nlohmann::json report;
  report["scene"] = scene.name;
  report["scene_file"] = scene_path;
  report["frames"] = total;
  report["tasks"] = nlohmann::json::array();
  for (const Chunk& c : ranges)
    report["tasks"].push_back({{"first", c.first}, {"last", c.last}});
  report["jobs"] = {{"simulate", sim_job}, {"mesh", mesh_job}, {"merge", merge_job}};
  report["sim_time_budget"] = budget;
  report["time_limit"] = options.time_limit;
  report["partition"] = options.partition;
  write_json_atomically((slurm / "submit.json").string(), report);
  if (!options.common.quiet)
    std::cerr << "submit: " << scene.name << ", " << total << " frames, " << ranges.size()
              << " meshing tasks: simulation job " << sim_job << ", meshing array " << mesh_job
              << ", merge " << merge_job << "\n";
  std::cout << sim_job << " " << mesh_job << " " << merge_job << "\n";
  return 0;
}

} // namespace

Command add_submit_command(CLI::App& root) {
  auto options = std::make_shared<SubmitOptions>();
  auto* app = root.add_subcommand(
      "submit", "Submit a whole run to Slurm: simulation chain, meshing array, report merge");
  app->add_option("scene", options->scene, "scene file (JSON)")->required();
  app->add_option("-o,--output", options->out, "output folder (shared by every job)")->required();
  app->add_option("--tasks", options->tasks, "meshing tasks (default 4)");
  app->add_option("--partition", options->partition, "Slurm partition (default: Slurm's)");
  app->add_option("--time-limit", options->time_limit,
                  "each job's limit, in Slurm's format (e.g. 30, 1:00:00); the simulation stops "
                  "within it and continues in the next job of its chain");
  app->add_option("--frames", options->frames, "stop after N frames (as tait simulate)");
  app->add_option("--sim-cpus", options->sim_cpus, "CPUs of the simulation job (default 2)");
  app->add_option("--mesh-cpus", options->mesh_cpus, "CPUs of each meshing task (default 1)");
  app->add_option("--sim-time-budget", options->sim_time_budget,
                  "seconds each simulation job may run (default: the time limit less 10%, at "
                  "least 30 s less)");
  app->add_flag("--dry-run", options->dry_run, "print the job scripts; submit nothing");
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_submit(*options); }};
}

} // namespace tait::cli
