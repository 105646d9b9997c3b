// Shared checks of the bad-input suite: one-line errors, and snapshots of output folders to show
// that a failed command created, changed or left nothing.
#pragma once

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <initializer_list>
#include <map>
#include <string>

#include "run_command.h"
#include "test_support.h"

namespace tait::test {

/// Every entry under a folder (hidden files included): path -> size, mtime (ns) and contents.
/// An absent folder gives an empty snapshot with `exists` false.
struct FolderSnapshot {
  bool exists = false;
  std::map<std::string, std::string> entries;

  static FolderSnapshot of(const std::filesystem::path& folder) {
    namespace fs = std::filesystem;
    FolderSnapshot snap;
    std::error_code ec;
    snap.exists = fs::exists(folder, ec);
    if (!snap.exists) return snap;
    for (const auto& entry : fs::recursive_directory_iterator(folder)) {
      struct stat st {};
      ::lstat(entry.path().c_str(), &st);
      std::string value = std::to_string(st.st_size) + " " + std::to_string(st.st_mtim.tv_sec) +
                          "." + std::to_string(st.st_mtim.tv_nsec);
      if (entry.is_regular_file()) value += " " + slurp(entry.path().string());
      snap.entries[fs::relative(entry.path(), folder).string()] = value;
    }
    return snap;
  }
  bool operator==(const FolderSnapshot& o) const {
    return exists == o.exists && entries == o.entries;
  }
  /// The names, for failure messages.
  std::string listing() const {
    std::string out = exists ? "" : "(absent)";
    for (const auto& [name, value] : entries)
      out += name + " ";
    return out;
  }
};

/// Checks the error contract: exit status `status`, exactly one line on stderr, starting
/// "tait: error: ", containing every one of `needles` (the file and the field, line or frame).
inline void expect_error(const CommandResult& r, int status,
                         std::initializer_list<std::string> needles, const std::string& what) {
  EXPECT_EQ(r.status, status) << what << ": " << r.err;
  EXPECT_EQ(line_count(r.err), 1) << what << ": " << r.err;
  EXPECT_EQ(r.err.rfind("tait: error: ", 0), 0u) << what << ": " << r.err;
  for (const std::string& needle : needles)
    EXPECT_NE(r.err.find(needle), std::string::npos)
        << what << ": message lacks '" << needle << "': " << r.err;
}

/// Shell-quotes a path for run_tait.
inline std::string q(const std::string& path) {
  return "'" + path + "'";
}

} // namespace tait::test
