// The checkpoint format's name, derived from its layout (checkpoint.h).
#include "checkpoint.h"

#include <cstdio>

namespace tait::sim {

std::uint64_t checkpoint_layout_digest() {
  static const std::uint64_t digest = [] {
    CheckpointLayout layout;
    layout.text = std::string(kCheckpointMagic, sizeof kCheckpointMagic) + ";layout:u64;";
    CheckpointImage image;
    checkpoint_fields(layout, image);
    layout.text += "columns{";
    for (const std::string& name : checkpoint_columns())
      layout.text += name + (name == "id" ? ":i32;" : ":real;");
    // The pressure solver's state columns hold what its step needs: a change of what they mean
    // renames the format too.
    layout.text +=
        "solver_state{dfsph:kappa_density,kappa_divergence,pressure_impulse,predicted_density}";
    layout.text += "}";
    return fnv1a64(layout.text);
  }();
  return digest;
}

std::string checkpoint_format_of(std::uint64_t digest) {
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(digest));
  return std::string("tait-checkpoint-") + hex;
}

const std::string& checkpoint_format() {
  static const std::string format = checkpoint_format_of(checkpoint_layout_digest());
  return format;
}

} // namespace tait::sim
