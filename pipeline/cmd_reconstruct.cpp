#include "common.h"
#include "tait/errors.h"
namespace tait::cli {
Command add_reconstruct_command(CLI::App& root) {
  auto* app = root.add_subcommand("reconstruct", "(placeholder)");
  return {app, [] () -> int { throw RunError("reconstruct placeholder"); }};
}
}
