// Scene files: the one place where a scene JSON document is parsed and validated
// (docs/scene-format.md is the schema). parse_scene reads the document block by block through
// the parts in scene_reader.h (scene_geometry.cpp, scene_material.cpp, scene_settings.cpp).
#include "tait/sim/scene.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "tait/errors.h"

#include "scene_reader.h"

namespace tait::sim {

using namespace scene_parse;

bool FluidBlock::contains(const Vec3& p) const {
  if (shape == Shape::box) {
    for (int a = 0; a < 3; ++a)
      if (p[a] < min[a] || p[a] >= max[a]) return false;
    return true;
  }
  double d2 = 0;
  for (int a = 0; a < 3; ++a)
    d2 += (p[a] - center[a]) * (p[a] - center[a]);
  return d2 <= radius * radius;
}

const char* face_name(int face) {
  static const char* const names[kFaceCount] = {"x_min", "x_max", "y_min",
                                                "y_max", "z_min", "z_max"};
  return face >= 0 && face < kFaceCount ? names[face] : "?";
}

std::vector<std::array<double, 2>> nozzle_lattice(const Emitter& e, double s) {
  const double half_u = e.shape == Emitter::Shape::circle ? e.radius : 0.5 * e.width;
  const double half_v = e.shape == Emitter::Shape::circle ? e.radius : 0.5 * e.height;
  // The 1e-9 spacing tolerance keeps a size that is a whole number of spacings whole.
  const int nu = static_cast<int>(std::floor(2 * half_u / s + 1e-9));
  const int nv = static_cast<int>(std::floor(2 * half_v / s + 1e-9));
  std::vector<std::array<double, 2>> points;
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      const double a = (i - 0.5 * nu) * s, b = (j - 0.5 * nv) * s;
      if (e.shape == Emitter::Shape::circle && a * a + b * b > e.radius * e.radius * (1 + 1e-9))
        continue;
      points.push_back({a, b});
    }
  return points;
}

const char* pressure_solver_name(PressureSolverKind kind) {
  return kind == PressureSolverKind::dfsph ? "dfsph" : "wcsph";
}

int TimeSettings::frame_count() const {
  return static_cast<int>(std::llround(duration * fps)) + 1;
}

std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull; // FNV-1a 64 offset basis
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull; // FNV-1a 64 prime
  }
  return h;
}

std::string fnv1a_hex(const std::string& bytes) {
  const std::uint64_t h = fnv1a64(bytes);
  char buffer[17];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(h));
  return buffer;
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the scene file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read the scene file");
  Scene scene = parse_scene(text.str(), path);
  scene.source = path;
  return scene;
}

Scene parse_scene(const std::string& text, const std::string& file) {
  json root;
  try {
    root = json::parse(text);
  } catch (const json::parse_error& e) {
    std::string what = e.what();
    // nlohmann's message is "[json.exception.parse_error.101] parse error at line L, column C:
    // syntax error ..."; keep only what went wrong (the position is given once, below).
    std::size_t start = what.find("parse error");
    if (start != std::string::npos && what.compare(start, 20, "parse error at line ") == 0) {
      const std::size_t colon = what.find(": ", start);
      if (colon != std::string::npos) start = colon + 2;
    }
    throw InputError(file + ": malformed JSON at " + line_and_column(text, e.byte) + ": " +
                     (start == std::string::npos ? what : what.substr(start)));
  } catch (const json::exception& e) {
    // A number too large for a double ("1e999") is out_of_range.406, without a position.
    std::string what = e.what();
    const std::size_t bracket = what.find("] ");
    throw InputError(file + ": malformed JSON: " +
                     (bracket == std::string::npos ? what : what.substr(bracket + 2)));
  }

  Scene s;
  s.hash = fnv1a_hex(text);
  const ObjectReader top(root, "", file,
                         {"name", "description", "container", "particle_spacing", "fluid",
                          "colliders", "emitters", "material", "gravity", "effects", "time",
                          "solver", "probes", "probe_rate", "reconstruction"});
  s.name = top.string("name", "", true);
  require(!s.name.empty(), file, "name", "must not be empty");
  s.description = top.string("description", "");

  // Particle spacing first: other checks are relative to it.
  s.particle_spacing = top.number("particle_spacing", 0.0, true);
  require(s.particle_spacing > 0, file, "particle_spacing",
          "must be positive (m), got " + format_number(s.particle_spacing));

  parse_container(top, s, file);
  const double fluid_volume = parse_fluid(top, s, file);
  // Effects before the material: which settings are required depends on them.
  parse_effects(top, s, file);
  s.gravity = top.vec3("gravity", s.gravity);
  parse_colliders(top, s, file);
  parse_emitters(top, s, file);
  // The solver before the material: which material keys are allowed depends on it.
  parse_solver(top, s, file);
  parse_material(top, s, file);
  parse_time(top, s, file);
  parse_probes(top, s, file);
  // Memory, estimated before anything is allocated: fluid lattice points (volume / dx^3) and,
  // with walls, one layer of boundary particles on the container faces (area / dx^2).
  check_memory(s, fluid_volume, file);
  parse_reconstruction(root, s, file);
  return s;
}

} // namespace tait::sim
