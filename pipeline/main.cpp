// tait: an offline fluid pipeline (SPH solver, particle caches, surface reconstruction).
#include <iostream>
#include <vector>

#include "common.h"

int main(int argc, char** argv) {
  using namespace tait::cli;
  CLI::App app{"tait: SPH fluid simulation and surface reconstruction, frame by frame.\n"
               "Exit status: 0 success, 2 bad usage or input, 1 failure while running."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("tait ") + TAIT_VERSION);

  std::vector<Command> commands = {
      add_simulate_command(app), add_reconstruct_command(app), add_run_command(app),
      add_compare_command(app),  add_info_command(app),        add_export_particles_command(app),
      add_study_command(app),    add_blender_command(app),     add_merge_reports_command(app),
      add_submit_command(app),   add_probes_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, and exit status 2 for every usage error (CLI11 would use other codes).
    std::cerr << "tait: usage error: " << e.what() << " (see tait --help)\n";
    return 2;
  }
  for (const Command& command : commands) {
    if (command.app->parsed()) return run_guarded(command.run);
  }
  std::cerr << "tait: usage error: no command given (see tait --help)\n";
  return 2;
}
