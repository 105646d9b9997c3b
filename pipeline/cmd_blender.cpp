// tait blender OUT [--render FRAME -o PNG] [--save FILE.blend] [--frames A:B] [--particles]
//              [--samples N] [--resolution WxH] [--blender PATH] [--script PATH]
// Runs scripts/blender/tait_blender.py in a headless Blender: imports OUT's mesh sequence as one
// object that follows the timeline, saves a .blend (OUT/blender/tait.blend by default) and, with
// --render, renders one frame with Cycles on the CPU. --particles first writes the cache frames as
// particle PLYs (OUT/blender/particles/) and shows them as points beside the surface.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>

#include "common.h"
#include "frames.h"
#include "tait/cache/frame.h"
#include "tait/cache/point_files.h"
#include "tait/errors.h"

namespace tait::cli {

namespace {

namespace fs = std::filesystem;

constexpr const char* kScriptName = "tait_blender.py";

struct BlenderOptions {
  CommonOptions common;
  std::string out;
  std::string save;
  std::string frames;
  int render_frame = -1;
  std::string render_output;
  bool particles = false;
  int samples = 32;
  std::string resolution = "960x540";
  std::string blender;
  std::string script;
};

// --blender, else $TAIT_BLENDER, else `blender` on PATH (a name without a '/' is looked up on
// PATH). A program the user named that is not there is bad input (exit 2); no Blender at all is
// a missing program (RunError, exit 1).
std::string find_blender(const BlenderOptions& options) {
  if (!options.blender.empty()) {
    const std::string found = find_program(options.blender);
    if (found.empty())
      throw InputError("--blender: " + options.blender + " is not an executable program");
    return found;
  }
  if (const char* env = std::getenv("TAIT_BLENDER"); env && *env) {
    const std::string found = find_program(env);
    if (found.empty())
      throw InputError(std::string("TAIT_BLENDER: ") + env + " is not an executable program");
    return found;
  }
  if (std::string found = find_program("blender"); !found.empty()) return found;
  throw RunError("blender: the program 'blender' is not installed (not on PATH); install Debian's "
                 "blender package (scripts/install-deps does), or give --blender PATH");
}

// --script, else the copy beside the binary, else the source tree's scripts/blender.
std::string find_script(const BlenderOptions& options) {
  if (!options.script.empty()) {
    if (!fs::is_regular_file(options.script))
      throw InputError("--script: " + options.script + " is not a file");
    return options.script;
  }
  if (std::string found = find_shipped_script(kScriptName, "blender"); !found.empty()) return found;
  throw RunError(std::string("blender: cannot find ") + kScriptName + "; give --script PATH");
}

bool holds_mesh_frames(const fs::path& dir) {
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = entry.path().extension().string();
    if (name.rfind("frame_", 0) == 0 &&
        (ext == ".ply" || ext == ".glb" || ext == ".obj" || ext == ".stl"))
      return true;
  }
  return false;
}

// The mesh folder tait_blender.py imports is OUT/mesh, or OUT itself when it holds the frames;
// checked before anything is written into OUT.
void check_out(const std::string& out) {
  if (!fs::is_directory(out)) throw InputError(out + ": no such folder");
  const fs::path mesh = fs::path(out) / "mesh";
  if (!holds_mesh_frames(fs::is_directory(mesh) ? mesh : fs::path(out)))
    throw InputError(out + ": no mesh frames (frame_%05d.ply|glb|obj|stl) in " +
                     (fs::is_directory(mesh) ? mesh.string() : out));
}

// Writes OUT/cache's frames (those --frames selects) as particle PLYs into `dir`; a PLY newer
// than its cache frame is kept (rerun-safe, like every tait batch).
std::size_t export_particles(const std::string& out, const std::string& frames,
                             const std::string& dir, bool quiet) {
  const std::string cache_dir = (fs::path(out) / "cache").string();
  if (!fs::is_directory(cache_dir))
    throw InputError(out + ": --particles needs the run's cache folder " + cache_dir);
  std::optional<FrameRange> range;
  if (!frames.empty()) range = parse_frame_range(frames);
  const auto listed = select_frames(cache::list_frames(cache_dir), range, cache_dir);
  fs::create_directories(dir);
  Progress progress("particles", listed.size(), quiet);
  for (const auto& [frame, path] : listed) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.ply", frame);
    const fs::path ply = fs::path(dir) / name;
    if (!output_is_up_to_date(ply.string(), path))
      cache::write_point_file(ply.string(), cache::read_frame(path));
    progress.advance();
  }
  progress.finish();
  return listed.size();
}

int run_blender(const BlenderOptions& options) {
  check_out(options.out);
  if (options.render_frame >= 0 && options.render_output.empty())
    throw InputError("--render needs -o FILE.png");
  if (!options.render_output.empty() && options.render_frame < 0)
    throw InputError("-o is the image of --render FRAME; give --render");
  if (options.samples < 1) throw InputError("--samples: must be at least 1");
  if (!options.frames.empty()) {
    parse_frame_range(options.frames); // fails early, exit 2
    // tait_blender.py takes A or A:B; a step is a tait frame selection only
    if (options.frames.find(':') != options.frames.rfind(':'))
      throw InputError("--frames: the Blender import takes A or A:B (no step)");
  }
  const std::string blender = find_blender(options);
  const std::string script = find_script(options);
  const fs::path work = fs::path(options.out) / "blender";
  fs::create_directories(work);
  const std::string save = options.save.empty() ? (work / "tait.blend").string() : options.save;

  std::vector<std::string> argv = {blender,
                                   "--background",
                                   "--factory-startup",
                                   "--python-exit-code",
                                   "1",
                                   "--python",
                                   script,
                                   "--",
                                   options.out,
                                   "--save",
                                   save,
                                   "--samples",
                                   std::to_string(options.samples),
                                   "--resolution",
                                   options.resolution,
                                   "--report",
                                   (work / "report.json").string()};
  if (options.common.threads > 0) // Blender's own thread count (render and geometry)
    argv.insert(argv.begin() + 1, {"--threads", std::to_string(options.common.threads)});
  if (!options.frames.empty()) argv.insert(argv.end(), {"--frames", options.frames});
  if (options.particles) {
    const std::string dir = (work / "particles").string();
    export_particles(options.out, options.frames, dir, options.common.quiet);
    argv.insert(argv.end(), {"--particles", dir});
  }
  if (options.render_frame >= 0)
    argv.insert(argv.end(), {"--render", std::to_string(options.render_frame), "--output",
                             options.render_output});

  const std::string log = (work / "blender.log").string();
  Progress progress("blender", 1, options.common.quiet);
  progress.phase(options.render_frame >= 0 ? "importing and rendering" : "importing");
  const int status = run_program(argv, log, nullptr);
  if (status != 0) {
    // tait_blender.py prints one line naming the file or field at fault; pass it on.
    std::ifstream in(log);
    std::string line, reason;
    while (std::getline(in, line))
      if (line.rfind("tait_blender: ", 0) == 0) reason = line.substr(14);
    if (status == 2 && !reason.empty()) throw InputError(reason);
    throw RunError((status < 0 ? std::string("blender did not finish (it could not start, or "
                                             "crashed or was killed)")
                               : "blender exited with status " + std::to_string(status)) +
                   (reason.empty() ? "" : ": " + reason) + " (log: " + log + ")");
  }
  progress.advance();
  progress.finish();
  std::cout << save << "\n";
  if (options.render_frame >= 0) std::cout << options.render_output << "\n";
  return 0;
}

} // namespace

Command add_blender_command(CLI::App& root) {
  auto options = std::make_shared<BlenderOptions>();
  auto* app = root.add_subcommand(
      "blender",
      "Import a run's meshes into a headless Blender as one animated object (and render)");
  app->add_option("OUT", options->out, "a run's output folder (or a folder of frame_%05d meshes)")
      ->required();
  app->add_option("--save", options->save, "the .blend to write (default OUT/blender/tait.blend)");
  app->add_option("--frames", options->frames, "A:B, inclusive (default: every frame)");
  app->add_option("--render", options->render_frame, "render this frame (needs -o)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("-o,--output", options->render_output, "the PNG --render writes");
  app->add_flag("--particles", options->particles,
                "also show the cache's particles as points (written to OUT/blender/particles)");
  app->add_option("--samples", options->samples, "Cycles samples per pixel (default 32)");
  app->add_option("--resolution", options->resolution, "WIDTHxHEIGHT (default 960x540)");
  app->add_option("--blender", options->blender, "the Blender program (default: blender on PATH)");
  app->add_option("--script", options->script,
                  "tait_blender.py to run (default: the installed one)");
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_blender(*options); }};
}

} // namespace tait::cli
