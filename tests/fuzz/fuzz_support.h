// libFuzzer helpers: the readers under test take file paths, so each input is written to a
// per-process scratch file first.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string>

namespace tait::fuzz {

/// Writes the fuzz input to /tmp/tait_fuzz_<pid><suffix> and returns the path.
inline std::string input_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  const std::string path = "/tmp/tait_fuzz_" + std::to_string(getpid()) + suffix;
  if (FILE* f = std::fopen(path.c_str(), "wb")) {
    std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  return path;
}

} // namespace tait::fuzz
