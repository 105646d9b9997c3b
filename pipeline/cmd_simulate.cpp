#include "common.h"
#include "tait/errors.h"
namespace tait::cli {
Command add_simulate_command(CLI::App& root) {
  auto* app = root.add_subcommand("simulate", "(placeholder)");
  return {app, [] () -> int { throw RunError("simulate placeholder"); }};
}
}
