// Fuzzes the PLY, VTK and XYZ readers (the first input byte picks the format).
#include "fuzz_support.h"
#include "tait/cache/point_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* kSuffixes[] = {".ply", ".vtk", ".xyz"};
  const std::string path = tait::fuzz::input_file(data + 1, size - 1, kSuffixes[data[0] % 3]);
  try {
    const auto frame = tait::cache::read_point_file(path);
    (void)frame;
  } catch (const tait::InputError&) {
  }
  return 0;
}
