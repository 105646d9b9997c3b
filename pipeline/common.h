// What every tait command shares: the common options, the exit-status rule, progress on a
// terminal and JSON reports.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include "tait/timing.h"

namespace tait::cli {

/// Options every command takes.
struct CommonOptions {
  int threads = 0;    ///< worker threads; 0 = all cores
  bool quiet = false; ///< no progress and no summary line
};

/// A registered subcommand: its CLI11 app and what runs when it is chosen (returns exit status).
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Adds --threads and --quiet to a subcommand.
void add_common_options(CLI::App* app, CommonOptions& options);

/// Limits TBB to options.threads workers for the lifetime of the returned object.
std::unique_ptr<tbb::global_control> limit_threads(const CommonOptions& options);
/// The number of worker threads TBB will use now.
int active_threads();

/// Runs `body`, mapping exceptions to the exit-status rule: InputError -> 2, anything else -> 1,
/// with the message as one line on stderr prefixed "tait: error: ".
int run_guarded(const std::function<int()>& body);

/// Runs argv (argv[0] a path, not searched on PATH) with stdin from /dev/null and stdout+stderr
/// to the file `log` ("" = stdout captured into `output`, stderr discarded). Returns the exit
/// status, -1 when it could not start or was killed.
int run_program(const std::vector<std::string>& argv, const std::string& log, std::string* output);

/// `name` itself when it is a path (holds a '/') to an executable file, else the executable file
/// of that name in a folder of $PATH; "" when there is none.
std::string find_program(const std::string& name);

/// The interpreter of tait's Python scripts (the study's report, the probes' plot): $TAIT_PYTHON
/// when set, else Debian's /usr/bin/python3, which has python3-matplotlib and python3-numpy from
/// scripts/install-deps (a python earlier on PATH, pyenv or a virtualenv, usually lacks them).
std::string python_interpreter();

/// A script tait ships: the build's copy beside the binary (BUILD/share/tait/NAME, where the build
/// puts it, so a build is usable on its own), else the source tree's scripts/SOURCE_FOLDER/NAME;
/// "" when neither exists.
std::string find_shipped_script(const std::string& name, const std::string& source_folder);

/// Writes a JSON document atomically, pretty-printed.
void write_json_atomically(const std::string& path, const nlohmann::json& document);

/// Seconds since a point on the steady clock (tait/timing.h, shared by every stage).
using tait::seconds_since;

/// Progress of a long command. On a terminal (stderr is a TTY) it redraws one line with items
/// done of total, rate, ETA and the current phase; otherwise it prints nothing until finish(),
/// which prints one summary line. With quiet it prints nothing at all. Thread-safe: `tait run`'s
/// solver and mesher report to one line.
class Progress {
public:
  Progress(std::string label, std::size_t total, bool quiet);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  /// Sets the phase shown on the terminal line (e.g. "meshing frame 12").
  void phase(const std::string& name);
  /// Marks n more items done.
  void advance(std::size_t n = 1);
  /// Prints the summary line (once); `extra` is appended to it.
  void finish(const std::string& extra = {});

  /// True when progress lines are drawn (stderr is a terminal and not quiet).
  bool interactive() const { return interactive_; }

private:
  void redraw(bool force); // with mutex_ held
  std::mutex mutex_;

  std::string label_;
  std::size_t total_;
  std::size_t done_ = 0;
  bool quiet_;
  bool interactive_;
  bool finished_ = false;
  std::string phase_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
};

// Registration functions, one per command file.
Command add_info_command(CLI::App& root);
Command add_study_command(CLI::App& root);
Command add_export_particles_command(CLI::App& root);
Command add_simulate_command(CLI::App& root);
Command add_reconstruct_command(CLI::App& root);
Command add_run_command(CLI::App& root);
Command add_compare_command(CLI::App& root);
Command add_blender_command(CLI::App& root);
Command add_merge_reports_command(CLI::App& root);
Command add_submit_command(CLI::App& root);
Command add_probes_command(CLI::App& root);

} // namespace tait::cli
