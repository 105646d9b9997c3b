// The scene reader's helpers (scene_reader.h).
#include "scene_reader.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "tait/errors.h"

namespace tait::sim::scene_parse {

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what) {
  throw InputError(file + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + what);
}

std::string type_name(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

void require(bool ok, const std::string& file, const std::string& path, const std::string& what) {
  if (!ok) fail(file, path, what);
}

std::string format_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

std::string format_vec(const Vec3& v) {
  return "[" + format_number(v[0]) + ", " + format_number(v[1]) + ", " + format_number(v[2]) + "]";
}

// Line and column of a byte offset, for JSON syntax errors.
std::string line_and_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i + 1 < offset; ++i) {
    if (text[i] == '\n')
      ++line, column = 1;
    else
      ++column;
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// Memory this process may still allocate, bytes: MemAvailable from /proc/meminfo (free plus
// reclaimable page cache), else sysconf's free physical pages; capped by a cgroup v2 limit
// (containers, CI runners) when one is set. 0 when nothing can be read.
double available_memory_bytes() {
  double available = 0;
  {
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    double kib = 0;
    std::string unit;
    while (meminfo >> key >> kib) {
      std::getline(meminfo, unit);
      if (key == "MemAvailable:") {
        available = kib * 1024.0;
        break;
      }
    }
  }
  if (available <= 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), page_size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page_size > 0) available = double(pages) * double(page_size);
  }
  std::ifstream limit_file("/sys/fs/cgroup/memory.max"),
      usage_file("/sys/fs/cgroup/memory.current");
  double limit = 0, usage = 0;
  if (limit_file >> limit && limit > 0) {
    if (!(usage_file >> usage)) usage = 0;
    const double room = std::max(0.0, limit - usage);
    available = available > 0 ? std::min(available, room) : room;
  }
  return available;
}

std::string format_gigabytes(double bytes) {
  char buffer[32];
  const double gb = bytes / 1e9;
  std::snprintf(buffer, sizeof buffer, gb >= 100 ? "%.3g" : gb >= 1 ? "%.1f" : "%.2g", gb);
  return buffer;
}

} // namespace tait::sim::scene_parse
