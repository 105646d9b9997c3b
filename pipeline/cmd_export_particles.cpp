// tait export-particles FRAME -o FILE.ply|FILE.vtk: a cache frame as a particle file for
// ParaView, splashsurf and other tools.
#include <iostream>

#include "common.h"
#include "tait/cache/frame.h"
#include "tait/cache/point_files.h"

namespace tait::cli {

namespace {
struct ExportOptions {
  CommonOptions common;
  std::string input;
  std::string output;
};
} // namespace

Command add_export_particles_command(CLI::App& root) {
  auto options = std::make_shared<ExportOptions>();
  auto* app = root.add_subcommand("export-particles",
                                  "Write a cache frame as binary PLY or legacy VTK particles");
  app->add_option("FRAME", options->input, "cache frame (frame_NNNNN.vdb)")->required();
  app->add_option("-o,--output", options->output, "output file, .ply or .vtk")->required();
  add_common_options(app, options->common);
  return {app, [options]() -> int {
            auto threads = limit_threads(options->common);
            const auto start = std::chrono::steady_clock::now();
            const cache::ParticleFrame frame = cache::read_frame(options->input);
            cache::write_point_file(options->output, frame);
            if (!options->common.quiet)
              std::cerr << "export-particles: " << frame.size() << " particles in "
                        << seconds_since(start) << " s\n";
            std::cout << options->output << "\n";
            return 0;
          }};
}

} // namespace tait::cli
