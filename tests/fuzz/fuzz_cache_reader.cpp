// Fuzzes the cache reader: any bytes give a frame or a tait::InputError, never a crash, hang or
// other exception.
#include <cstdlib>
#include <new>

#include "fuzz_support.h"
#include "tait/cache/frame.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = tait::fuzz::input_file(data, size, ".vdb");
  try {
    const auto frame = tait::cache::read_frame(path);
    (void)frame;
  } catch (const tait::InputError&) {
  }
  // The header-only read (what `tait reconstruct` checks every frame with up front).
  try {
    const auto header = tait::cache::read_frame_header(path);
    (void)header;
  } catch (const tait::InputError&) {
  }
  return 0;
}
