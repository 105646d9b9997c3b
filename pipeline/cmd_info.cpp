// tait info FILE: what a cache frame, a cache folder, a particle file or a mesh file holds.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "common.h"
#include "tait/cache/frame.h"
#include "tait/cache/point_files.h"
#include "tait/errors.h"
#include "tait/reconstruct/mesh_info.h"

namespace tait::cli {
namespace {

namespace fs = std::filesystem;

struct InfoOptions {
  CommonOptions common;
  std::string path;
  bool json = false;
};

// min, max and mean of a scalar attribute.
nlohmann::json range_of(const std::vector<float>& values) {
  if (values.empty()) return nullptr;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0;
  for (float v : values) {
    lo = std::min<double>(lo, v);
    hi = std::max<double>(hi, v);
    sum += v;
  }
  return {{"min", lo}, {"max", hi}, {"mean", sum / values.size()}};
}

nlohmann::json describe_particles(const std::string& path, const cache::ParticleFrame& frame,
                                  const std::string& kind) {
  nlohmann::json j;
  j["file"] = path;
  j["kind"] = kind;
  j["particles"] = frame.size();
  j["file_bytes"] = fs::file_size(path);
  if (frame.size() > 0)
    j["bytes_per_particle"] = static_cast<double>(fs::file_size(path)) / frame.size();
  const auto& m = frame.meta;
  j["metadata"] = {{"frame", m.frame},
                   {"time", m.time},
                   {"particle_mass", m.particle_mass},
                   {"rest_density", m.rest_density},
                   {"particle_spacing", m.particle_spacing},
                   {"support_radius", m.support_radius},
                   {"kernel", m.kernel},
                   {"scene_name", m.scene_name},
                   {"scene_hash", m.scene_hash}};
  if (frame.size() > 0) {
    cache::Vec3d lo = frame.position[0], hi = frame.position[0];
    for (const auto& p : frame.position)
      for (int c = 0; c < 3; ++c) {
        lo[c] = std::min(lo[c], p[c]);
        hi[c] = std::max(hi[c], p[c]);
      }
    j["bounds_min"] = lo;
    j["bounds_max"] = hi;
  }
  nlohmann::json attributes = nlohmann::json::array({"P"});
  if (!frame.velocity.empty()) {
    attributes.push_back("v");
    std::vector<float> speed;
    speed.reserve(frame.size());
    for (const auto& v : frame.velocity)
      speed.push_back(std::hypot(v[0], v[1], v[2]));
    j["speed"] = range_of(speed);
  }
  if (!frame.density.empty()) {
    attributes.push_back("rho");
    j["rho"] = range_of(frame.density);
  }
  if (!frame.pressure.empty()) {
    attributes.push_back("p");
    j["p"] = range_of(frame.pressure);
  }
  attributes.push_back("id");
  j["attributes"] = attributes;
  return j;
}

void print_text(const nlohmann::json& j, int indent = 0) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    std::cout << std::string(indent, ' ') << std::left << std::setw(20) << it.key();
    if (it->is_object()) {
      std::cout << "\n";
      print_text(*it, indent + 2);
    } else if (it->is_string()) {
      std::cout << it->get<std::string>() << "\n";
    } else {
      std::cout << it->dump() << "\n";
    }
  }
}

// A PLY file is a mesh when its header declares faces, a particle file otherwise.
bool ply_has_faces(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line == "end_header") break;
    std::istringstream words(line);
    std::string keyword, element;
    long long count = 0;
    if (words >> keyword >> element >> count && keyword == "element" && element == "face")
      return count > 0;
  }
  return false;
}

nlohmann::json describe_mesh(const std::string& path) {
  const reconstruct::MeshSummary mesh = reconstruct::summarize_mesh_file(path);
  return {{"file", path},
          {"kind", "mesh"},
          {"file_bytes", fs::file_size(path)},
          {"vertices", mesh.vertices},
          {"triangles", mesh.triangles},
          {"closed", mesh.closed},
          {"manifold", mesh.manifold},
          {"components", mesh.components},
          {"area", mesh.area},
          {"volume", mesh.volume},
          {"bounds_min", mesh.bounds_min},
          {"bounds_max", mesh.bounds_max},
          {"has_normals", mesh.has_normals},
          {"vertex_attributes", mesh.vertex_attributes}};
}

std::string extension_of(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

nlohmann::json describe(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const auto frames = cache::list_frames(path);
    nlohmann::json j;
    j["folder"] = path;
    j["kind"] = "tait cache folder";
    j["frames"] = frames.size();
    if (!frames.empty()) {
      j["first_frame"] = frames.front().first;
      j["last_frame"] = frames.back().first;
      const auto [meta, count] = cache::read_frame_header(frames.front().second);
      j["particles_in_first_frame"] = count;
      j["scene_name"] = meta.scene_name;
      j["particle_spacing"] = meta.particle_spacing;
    }
    return j;
  }
  if (!fs::exists(path, ec)) throw InputError(path + ": no such file");
  const std::string ext = extension_of(path);
  if (ext == ".vdb") return describe_particles(path, cache::read_frame(path), "tait cache frame");
  if (ext == ".obj" || ext == ".glb" || ext == ".gltf" || ext == ".stl" ||
      (ext == ".ply" && ply_has_faces(path)))
    return describe_mesh(path);
  if (ext == ".ply" || ext == ".vtk" || ext == ".xyz")
    return describe_particles(path, cache::read_point_file(path), "particle file");
  throw InputError(path + ": unknown file type '" + ext +
                   "' (expected .vdb, .ply, .vtk, .xyz, or a mesh: .obj, .glb, .gltf, .stl)");
}

} // namespace

Command add_info_command(CLI::App& root) {
  auto options = std::make_shared<InfoOptions>();
  auto* app =
      root.add_subcommand("info", "Describe a cache frame, cache folder, particle file or mesh");
  app->add_option("FILE", options->path,
                  "a .vdb cache frame, a cache folder, .ply/.vtk/.xyz particles, or a mesh")
      ->required();
  app->add_flag("--json", options->json, "print JSON instead of text");
  add_common_options(app, options->common);
  return {app, [options]() -> int {
            auto threads = limit_threads(options->common);
            const nlohmann::json j = describe(options->path);
            if (options->json)
              std::cout << j.dump(2) << "\n";
            else
              print_text(j);
            return 0;
          }};
}

} // namespace tait::cli
