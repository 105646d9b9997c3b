#include "common.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <tbb/info.h>
#include <tbb/task_arena.h>

#include "tait/atomic_file.h"
#include "tait/errors.h"
#include "tait/timing.h"

extern char** environ;

namespace tait::cli {

int run_program(const std::vector<std::string>& argv, const std::string& log, std::string* output) {
  std::vector<char*> args;
  for (const std::string& a : argv)
    args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  int pipe_fds[2] = {-1, -1};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  } else {
    if (pipe(pipe_fds) != 0) {
      posix_spawn_file_actions_destroy(&actions);
      return -1;
    }
    posix_spawn_file_actions_adddup2(&actions, pipe_fds[1], 1);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[0]);
    posix_spawn_file_actions_addclose(&actions, pipe_fds[1]);
  }
  pid_t pid = -1;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (pipe_fds[1] >= 0) close(pipe_fds[1]);
  if (spawned == 0 && pipe_fds[0] >= 0 && output) {
    char buffer[4096];
    ssize_t n;
    while ((n = read(pipe_fds[0], buffer, sizeof buffer)) > 0)
      output->append(buffer, static_cast<std::size_t>(n));
  }
  if (pipe_fds[0] >= 0) close(pipe_fds[0]);
  if (spawned != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void add_common_options(CLI::App* app, CommonOptions& options) {
  app->add_option("--threads", options.threads, "worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app->add_flag("--quiet,-q", options.quiet, "no progress and no summary line");
}

std::unique_ptr<tbb::global_control> limit_threads(const CommonOptions& options) {
  if (options.threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<std::size_t>(options.threads));
}

int active_threads() {
  return static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

int run_guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "tait: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "tait: error: " << e.what() << "\n";
    return 1;
  }
}

std::string find_program(const std::string& name) {
  auto executable = [](const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_regular_file(path, ec) && access(path.c_str(), X_OK) == 0;
  };
  if (name.find('/') != std::string::npos) return executable(name) ? name : std::string();
  if (const char* path = std::getenv("PATH")) {
    std::stringstream dirs(path);
    for (std::string dir; std::getline(dirs, dir, ':');)
      if (!dir.empty() && executable(dir + "/" + name)) return dir + "/" + name;
  }
  return {};
}

std::string python_interpreter() {
  const char* env = std::getenv("TAIT_PYTHON");
  return env && *env ? env : "/usr/bin/python3";
}

std::string find_shipped_script(const std::string& name, const std::string& source_folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path beside = exe.parent_path() / ".." / "share" / "tait" / name;
  if (!ec && fs::is_regular_file(beside)) return fs::canonical(beside).string();
#ifdef TAIT_SOURCE_DIR
  const fs::path source = fs::path(TAIT_SOURCE_DIR) / "scripts" / source_folder / name;
  if (fs::is_regular_file(source)) return source.string();
#endif
  return {};
}

void write_json_atomically(const std::string& path, const nlohmann::json& document) {
  write_file_atomically(path, document.dump(2) + "\n");
}

namespace {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--";
  const long s = std::lround(seconds);
  char buffer[32];
  if (s >= 3600)
    std::snprintf(buffer, sizeof buffer, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60)
    std::snprintf(buffer, sizeof buffer, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buffer, sizeof buffer, "%lds", s);
  return buffer;
}

// How often the terminal line is redrawn at most: often enough to look alive, rarely enough
// that drawing costs nothing next to the work.
constexpr double kRedrawInterval = 0.2; // s

} // namespace

Progress::Progress(std::string label, std::size_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet),
      interactive_(!quiet && isatty(STDERR_FILENO) == 1), start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {
  redraw(true);
}

Progress::~Progress() {
  if (!finished_ && interactive_) std::cerr << "\n";
}

void Progress::phase(const std::string& name) {
  std::lock_guard<std::mutex> lock(mutex_);
  phase_ = name;
  redraw(false);
}

void Progress::advance(std::size_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += n;
  redraw(done_ == total_);
}

void Progress::redraw(bool force) {
  if (!interactive_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && std::chrono::duration<double>(now - last_draw_).count() < kRedrawInterval) return;
  last_draw_ = now;
  const double elapsed = seconds_since(start_);
  const double rate = elapsed > 0 ? done_ / elapsed : 0.0;
  const double eta = rate > 0 ? (total_ - done_) / rate : -1.0;
  std::ostringstream line;
  line << "\r\033[K" << label_ << " " << done_ << "/" << total_;
  if (total_ > 0) line << " (" << (100 * done_ / total_) << "%)";
  char rate_text[32];
  std::snprintf(rate_text, sizeof rate_text, "%.2f", rate);
  line << "  " << rate_text << "/s  ETA " << format_duration(eta);
  if (!phase_.empty()) line << "  " << phase_;
  std::cerr << line.str() << std::flush;
}

void Progress::finish(const std::string& extra) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_ || quiet_) {
    finished_ = true;
    return;
  }
  finished_ = true;
  const double elapsed = seconds_since(start_);
  if (interactive_) std::cerr << "\r\033[K";
  char rate_text[32];
  std::snprintf(rate_text, sizeof rate_text, "%.2f", elapsed > 0 ? done_ / elapsed : 0.0);
  std::cerr << label_ << ": " << done_ << "/" << total_ << " done in " << format_duration(elapsed)
            << " (" << rate_text << "/s)";
  if (!extra.empty()) std::cerr << ", " << extra;
  std::cerr << "\n";
}

} // namespace tait::cli
