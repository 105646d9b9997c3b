#include "tait/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "tait/errors.h"

namespace tait {
namespace {

namespace fs = std::filesystem;

std::string temporary_name(const std::string& path) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  return (folder / ("." + target.filename().string() + ".tmp." + std::to_string(getpid())))
      .string();
}

// Flushes a file (or folder) to disk, so that the rename publishes complete contents even
// after a power cut, not only after a killed process.
void sync_path(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) return; // syncing is best effort; the rename below is what guarantees atomicity
  (void)::fsync(fd);
  ::close(fd);
}

} // namespace

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write,
                      const std::function<void(const std::string&)>& before_rename) {
  const std::string temporary = temporary_name(path);
  try {
    write(temporary);
    sync_path(temporary, false);
    if (before_rename) before_rename(temporary);
    if (std::rename(temporary.c_str(), path.c_str()) != 0)
      throw RunError(path + ": cannot rename temporary file into place: " + std::strerror(errno));
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  const fs::path parent = fs::path(path).parent_path();
  sync_path(parent.empty() ? std::string(".") : parent.string(), true);
}

void write_file_atomically(const std::string& path, const std::string& contents) {
  write_atomically(path, [&](const std::string& temporary) {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw RunError(path + ": cannot create file: " + std::strerror(errno));
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
    out.flush();
    if (!out) throw RunError(path + ": write failed: " + std::strerror(errno));
  });
}

} // namespace tait
