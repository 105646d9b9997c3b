// Atomic output: every file tait publishes (frames, meshes, reports) is written to a temporary
// name in the destination folder and renamed into place, so a killed run leaves only whole files.
#pragma once

#include <functional>
#include <string>

namespace tait {

/// Calls write(temporary_path), then renames the temporary file to `path` (after fsync).
/// The temporary name starts with '.' and ends in ".tmp.<pid>", so it never matches an output
/// pattern such as `frame_*.vdb`. On any exception the temporary file is removed and the
/// exception propagates; `path` is then untouched. `before_rename` is a test hook.
void write_atomically(
    const std::string& path, const std::function<void(const std::string& temporary_path)>& write,
    const std::function<void(const std::string& temporary_path)>& before_rename = {});

/// write_atomically for a text or binary string.
void write_file_atomically(const std::string& path, const std::string& contents);

} // namespace tait
