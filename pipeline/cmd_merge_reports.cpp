// tait merge-reports REPORT... -o FILE: joins the report.json files of meshing tasks that shared
// one output folder (tait submit's job array, or any `tait reconstruct --frames A:B --report`
// shards) into the one report a single batch writes: the frames of every task in frame order,
// the settings they share, the longest task's wall time, and the tasks themselves (report file,
// host, threads, wall seconds, frames).
#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>

#include "common.h"
#include "tait/errors.h"

namespace tait::cli {

namespace {

// What every task must agree on: the meshes are only one batch's if these are equal.
constexpr const char* kSharedKeys[] = {
    "kernel", "voxel_size_spacings", "support_radius_spacings", "voxel_size", "format",
    "volume", "thin_features"};

struct MergeOptions {
  CommonOptions common;
  std::vector<std::string> reports;
  std::string out;
};

nlohmann::json read_report(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the report");
  try {
    nlohmann::json doc = nlohmann::json::parse(in);
    if (!doc.is_object() || !doc.contains("frames") || !doc["frames"].is_array())
      throw InputError(path + ": not a meshing report (no \"frames\" list)");
    return doc;
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path + ": not JSON (" + e.what() + ")");
  }
}

int run_merge(const MergeOptions& options) {
  nlohmann::json merged;
  std::map<int, nlohmann::json> frames;
  std::map<int, std::string> frame_source;
  nlohmann::json tasks = nlohmann::json::array();
  double longest = 0;
  for (const std::string& path : options.reports) {
    const nlohmann::json doc = read_report(path);
    if (merged.is_null()) {
      merged = doc;
      merged.erase("frames");
    }
    for (const char* key : kSharedKeys)
      if (doc.value(key, nlohmann::json()) != merged.value(key, nlohmann::json()))
        throw InputError(path + ": \"" + key + "\" is " + doc.value(key, nlohmann::json()).dump() +
                         " where " + options.reports.front() + " has " +
                         merged.value(key, nlohmann::json()).dump());
    nlohmann::json task = {{"report", path},
                           {"host", doc.value("host", "")},
                           {"threads", doc.value("threads", 0)},
                           {"wall_seconds", doc.value("wall_seconds", 0.0)},
                           {"frames", doc["frames"].size()}};
    tasks.push_back(task);
    longest = std::max(longest, doc.value("wall_seconds", 0.0));
    for (const nlohmann::json& frame : doc["frames"]) {
      const int id = frame.value("frame", -1);
      if (frame_source.count(id))
        throw InputError(path + ": frame " + std::to_string(id) + " is also in " +
                         frame_source[id]);
      frame_source[id] = path;
      frames[id] = frame;
    }
  }
  merged["frames"] = nlohmann::json::array();
  for (auto& [id, frame] : frames)
    merged["frames"].push_back(frame);
  merged["wall_seconds"] = longest; // the tasks ran side by side: the longest one
  merged["tasks"] = tasks;
  write_json_atomically(options.out, merged);
  if (!options.common.quiet)
    std::cerr << "merge-reports: " << frames.size() << " frames from " << options.reports.size()
              << " reports\n";
  std::cout << options.out << "\n";
  return 0;
}

} // namespace

Command add_merge_reports_command(CLI::App& root) {
  auto options = std::make_shared<MergeOptions>();
  auto* app = root.add_subcommand("merge-reports",
                                  "Join meshing tasks' report.json files into one batch's report");
  app->add_option("REPORT", options->reports, "the tasks' reports")->required();
  app->add_option("-o,--output", options->out, "the merged report (written atomically)")
      ->required();
  add_common_options(app, options->common);
  return {app, [options]() -> int { return run_merge(*options); }};
}

} // namespace tait::cli
