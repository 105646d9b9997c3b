// Fuzzes the scene parser: any text gives a Scene or a tait::InputError naming the field.
#include <cstdint>
#include <string>

#include "tait/errors.h"
#include "tait/sim/scene.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto scene = tait::sim::parse_scene(text, "fuzz.json");
    (void)scene;
  } catch (const tait::InputError&) {
  }
  return 0;
}
