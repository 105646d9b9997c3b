// tait study [--quick] -o DIR [--only PREFIX] [--threads N] [--quiet] [--no-report]
//            [--source-dir DIR] [--report-script PATH]
// The accuracy-versus-cost study (issue 6, docs/accuracy.md): runs the solver sweeps, then the
// reconstruction sweeps (pipeline/study), one CSV per sweep into DIR, writes DIR/study.json (what
// ran, wall seconds per sweep, date, machine, commit) and runs scripts/study/report.py, which
// draws the plots and writes DIR/accuracy.md.
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "common.h"
#include "study/study.h"
#include "tait/errors.h"

namespace tait::cli {

namespace {

namespace fs = std::filesystem;

// Files that identify the source tree (the sweeps read the scenes and the reference data).
constexpr const char* kSceneMarker = "data/scenes/dam_break_2d_column.json";
constexpr const char* kReportScript = "scripts/study/report.py";

struct StudyOptions {
  bool quick = false;
  std::string out;
  std::string only;
  std::string source_dir;
  std::string report_script;
  bool no_report = false;
  CommonOptions common;
};

bool is_source_tree(const fs::path& dir) {
  std::error_code ec;
  return !dir.empty() && fs::exists(dir / kSceneMarker, ec);
}

// The source tree of this binary's build: CMAKE_HOME_DIRECTORY of the CMakeCache.txt next to
// bin/ (a binary in BUILD/bin/tait), else an ancestor of the binary that holds the scenes.
std::string source_dir_of_build() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  const fs::path build = exe.parent_path().parent_path();
  std::ifstream cache(build / "CMakeCache.txt");
  std::string line;
  const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
  while (std::getline(cache, line))
    if (line.compare(0, key.size(), key) == 0 && is_source_tree(line.substr(key.size())))
      return line.substr(key.size());
  for (fs::path dir = exe.parent_path(); !dir.empty() && dir != dir.root_path();
       dir = dir.parent_path())
    if (is_source_tree(dir)) return dir.string();
  return {};
}

// --source-dir, else $TAIT_SOURCE_DIR, else the tree the binary was configured from
// (TAIT_SOURCE_DIR compile definition, when the build gives it), else found from the binary.
std::string find_source_dir(const StudyOptions& options) {
  if (!options.source_dir.empty()) {
    if (!is_source_tree(options.source_dir))
      throw InputError("--source-dir: " + options.source_dir + " holds no " + kSceneMarker);
    return options.source_dir;
  }
  if (const char* env = std::getenv("TAIT_SOURCE_DIR"); env && *env) {
    if (!is_source_tree(env))
      throw InputError(std::string("TAIT_SOURCE_DIR: ") + env + " holds no " + kSceneMarker);
    return env;
  }
#ifdef TAIT_SOURCE_DIR
  if (is_source_tree(TAIT_SOURCE_DIR)) return TAIT_SOURCE_DIR;
#endif
  const std::string found = source_dir_of_build();
  if (found.empty())
    throw InputError("study: cannot find the source tree (its data/scenes and "
                     "data/reference); give --source-dir DIR or set TAIT_SOURCE_DIR");
  return found;
}

std::string trim(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' '))
    s.pop_back();
  return s;
}

// The commit the study ran from: $TAIT_GIT_COMMIT, else git rev-parse HEAD of the source tree
// (null when neither is available), and whether tracked files differ from it.
nlohmann::json commit_of(const std::string& source_dir) {
  nlohmann::json commit;
  if (const char* env = std::getenv("TAIT_GIT_COMMIT"); env && *env) {
    commit["hash"] = env;
    commit["source"] = "TAIT_GIT_COMMIT";
    return commit;
  }
  std::string hash, changes;
  if (run_program({"/usr/bin/env", "git", "-C", source_dir, "rev-parse", "HEAD"}, "", &hash) != 0)
    return nullptr;
  commit["hash"] = trim(hash);
  commit["source"] = "git";
  if (run_program({"/usr/bin/env", "git", "-C", source_dir, "status", "--porcelain",
                   "--untracked-files=no"},
                  "", &changes) == 0)
    commit["modified"] = !trim(changes).empty();
  return commit;
}

nlohmann::json machine() {
  nlohmann::json m;
  m["nproc"] = std::thread::hardware_concurrency();
  std::ifstream cpuinfo("/proc/cpuinfo");
  std::string line;
  while (std::getline(cpuinfo, line))
    if (line.compare(0, 10, "model name") == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) m["cpu"] = trim(line.substr(colon + 2));
      break;
    }
  std::ifstream meminfo("/proc/meminfo");
  while (std::getline(meminfo, line))
    if (line.compare(0, 9, "MemTotal:") == 0) {
      m["memory_gib"] = std::stod(line.substr(9)) / (1024.0 * 1024.0);
      break;
    }
  return m;
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

std::string last_line_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!trim(line).empty()) last = trim(line);
  return last;
}

int run_study(const StudyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::string source_dir = find_source_dir(options);
  std::string script = options.report_script;
  if (script.empty()) script = (fs::path(source_dir) / kReportScript).string();
  const std::string python = python_interpreter();
  if (!options.no_report) { // checked before hours of sweeps, not after
    std::error_code ec;
    if (!fs::is_regular_file(script, ec))
      throw InputError("--report-script: " + script + ": no such file (or give --no-report)");
    if (access(python.c_str(), X_OK) != 0)
      throw InputError("study: " + python + " not found; the report needs Debian's python3 with " +
                       "python3-matplotlib (set TAIT_PYTHON, or give --no-report)");
  }
  std::error_code ec;
  fs::create_directories(options.out, ec);
  if (ec || !fs::is_directory(options.out))
    throw InputError("-o: " + options.out + ": cannot create the folder (" + ec.message() + ")");

  const auto threads_guard = limit_threads(options.common);
  const int threads = active_threads();

  std::vector<std::string> solver_sweeps;
  study::StudySettings base;
  base.quick = options.quick;
  base.out_dir = options.out;
  base.source_dir = source_dir;
  base.only = options.only;
  for (const std::string& name : study::solver_sweep_names())
    if (study::selected(base, name)) solver_sweeps.push_back(name);

  Progress progress(std::string("study") + (options.quick ? " --quick" : ""),
                    solver_sweeps.size() + 1, options.common.quiet);
  base.log = [&](const std::string& line) {
    if (options.common.quiet) return;
    std::cerr << (progress.interactive() ? "\r\033[K" : "") << "study: " << line << std::endl;
  };

  nlohmann::json sweeps = nlohmann::json::array();
  auto record = [&](const std::string& name, const std::vector<std::string>& files,
                    double seconds) {
    nlohmann::json csv = nlohmann::json::array();
    for (const std::string& f : files)
      csv.push_back(fs::path(f).filename().string());
    sweeps.push_back({{"name", name}, {"csv", csv}, {"wall_seconds", seconds}});
  };
  // Each solver sweep on its own (settings.only = its name), so each gets its wall time.
  for (const std::string& name : solver_sweeps) {
    progress.phase(name);
    study::StudySettings settings = base;
    settings.only = name;
    const auto sweep_start = std::chrono::steady_clock::now();
    const std::vector<std::string> files = study::run_solver_sweeps(settings);
    record(name, files, seconds_since(sweep_start));
    progress.advance();
  }
  {
    progress.phase("reconstruction");
    const auto sweep_start = std::chrono::steady_clock::now();
    const std::vector<std::string> files = study::run_reconstruction_sweeps(base);
    if (!files.empty()) record("reconstruction", files, seconds_since(sweep_start));
    progress.advance();
  }

  const study::SolverPlan plan = study::solver_plan(options.quick);
  nlohmann::json doc;
  doc["quick"] = options.quick;
  doc["only"] = options.only;
  doc["date"] = utc_now();
  doc["machine"] = machine();
  doc["threads"] = threads;
  doc["commit"] = commit_of(source_dir);
  doc["source_dir"] = fs::absolute(source_dir).string();
  doc["build"] = "Release"; // timings are meant for an optimised build (CMAKE_BUILD_TYPE)
#ifndef NDEBUG
  doc["build"] = "assertions on (not Release): timings are not representative";
#endif
  doc["sweeps"] = sweeps;
  doc["wall_seconds"] = seconds_since(start);
  doc["plan"] = {
      {"dam_spacings", plan.dam_spacings},     {"sweep_spacing", plan.sweep_spacing},
      {"density_errors", plan.density_errors}, {"cfl_numbers", plan.cfl_numbers},
      {"hydro_spacings", plan.hydro_spacings}, {"hydro_settle", plan.hydro_settle},
      {"wcsph_etas", plan.wcsph_etas},         {"dfsph_tolerances", plan.dfsph_tolerances},
      {"corner_scene", plan.corner_scene},     {"corner_spacing_scale", plan.corner_spacing_scale},
      {"corner_window", plan.corner_window}};
  const std::string study_json = (fs::path(options.out) / "study.json").string();
  write_json_atomically(study_json, doc);

  std::string result = study_json;
  if (!options.no_report) {
    progress.phase("report");
    const std::string log = (fs::path(options.out) / "report.log").string();
    const int status = run_program({python, script, options.out}, log, nullptr);
    if (status != 0) {
      const std::string last = last_line_of(log);
      throw RunError(script + " failed (exit status " + std::to_string(status) + ")" +
                     (last.empty() ? "" : ": " + last) + "; its output is in " + log);
    }
    result = (fs::path(options.out) / "accuracy.md").string();
  }
  progress.finish(std::to_string(sweeps.size()) + " sweeps, " + std::to_string(threads) +
                  " threads -> " + options.out);
  std::cout << result << "\n";
  return 0;
}

} // namespace

Command add_study_command(CLI::App& root) {
  auto options = std::make_shared<StudyOptions>();
  auto* app = root.add_subcommand(
      "study", "Accuracy-versus-cost study: solver and reconstruction sweeps, one CSV each, "
               "plots and DIR/accuracy.md (docs/accuracy.md)");
  app->add_flag("--quick", options->quick,
                "the quick subset (coarse resolutions and short runs: under two minutes on 2 "
                "cores, against more than ten for the full study)");
  app->add_option("-o,--output", options->out, "output folder for the CSVs, plots and report")
      ->required();
  app->add_option("--only", options->only,
                  "run only the sweeps whose name starts with PREFIX (dam_break_front, "
                  "compressibility, cfl, kernels_forms, hydrostatic, pressure_solvers, "
                  "reconstruction...)");
  app->add_flag("--no-report", options->no_report,
                "write the CSVs and study.json only (no plots, no accuracy.md)");
  app->add_option("--source-dir", options->source_dir,
                  "the tait source tree (scenes, reference data, report script); default: "
                  "$TAIT_SOURCE_DIR or the tree this binary was built from");
  app->add_option("--report-script", options->report_script,
                  "report generator (default SOURCE/scripts/study/report.py), run with "
                  "/usr/bin/python3 (or $TAIT_PYTHON) as SCRIPT DIR");
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_study(*options); }};
}

} // namespace tait::cli
