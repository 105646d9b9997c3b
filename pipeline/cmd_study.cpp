// tait study (placeholder; being written).
#include "common.h"
#include "study/study.h"

namespace tait::cli {
Command add_study_command(CLI::App& root) {
  CLI::App* app = root.add_subcommand("study", "accuracy-versus-cost study (being written)");
  return {app, [] { return 0; }};
}
} // namespace tait::cli
