// Runs the tait executable as a user would, capturing exit status, stdout and stderr.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

namespace tait::test {

struct CommandResult {
  int status = -1; ///< exit status (or -1 when killed by a signal)
  std::string out;
  std::string err;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `build/bin/tait ARGS` (ARGS already shell-quoted as needed), stdin from /dev/null, with
/// extra environment assignments `env` ("NAME=value ...") when given.
inline CommandResult run_tait(const std::string& args, const std::string& scratch,
                              const std::string& env = {}) {
  const std::string out = scratch + "/.stdout", err = scratch + "/.stderr";
  // exec: the shell becomes tait, so a signal that kills tait shows in the status.
  const std::string command = "exec " + (env.empty() ? std::string() : "env " + env + " ") +
                              std::string(TAIT_BINARY_DIR) + "/bin/tait " + args +
                              " < /dev/null > '" + out + "' 2> '" + err + "'";
  const int raw = std::system(command.c_str());
  CommandResult result;
  result.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  result.out = slurp(out);
  result.err = slurp(err);
  std::remove(out.c_str());
  std::remove(err.c_str());
  return result;
}

/// Names of the files in `dir` whose extension is `extension` (".vdb"); none when `dir` is absent.
inline std::set<std::string> files_in(const std::filesystem::path& dir, const std::string& extension) {
  std::set<std::string> names;
  if (!std::filesystem::is_directory(dir)) return names;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == extension) names.insert(entry.path().filename().string());
  return names;
}

/// Number of lines in a text.
inline int line_count(const std::string& text) {
  int n = 0;
  for (char c : text)
    n += c == '\n';
  return n;
}

} // namespace tait::test
