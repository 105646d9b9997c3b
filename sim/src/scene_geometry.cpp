// The scene's geometry: the container (and its open faces), the fluid blocks, the mesh
// colliders and the emitters.
#include "scene_reader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>

#include "tait/errors.h"
#include "tait/numbers.h"

namespace tait::sim::scene_parse {

namespace fs = std::filesystem;

namespace {

// A list of container face names (container.open, container.slip) into flags by face index.
std::array<bool, kFaceCount> parse_faces(const ObjectReader& c, const char* key,
                                         const std::string& file) {
  std::array<bool, kFaceCount> flags{};
  if (!c.has(key)) return flags;
  const std::string where = std::string("container.") + key;
  const json& list = c.at(key);
  require(list.is_array(), file, where, "expected an array of face names, got " + type_name(list));
  std::vector<std::string> known;
  for (int f = 0; f < kFaceCount; ++f)
    known.emplace_back(face_name(f));
  for (std::size_t i = 0; i < list.size(); ++i) {
    const std::string path = where + "[" + std::to_string(i) + "]";
    require(list[i].is_string(), file, path, "expected a face name, got " + type_name(list[i]));
    const std::string name = list[i].get<std::string>();
    const auto found = std::find(known.begin(), known.end(), name);
    require(found != known.end(), file, path,
            "unknown face \"" + name + "\"" + did_you_mean(name, known) +
                "; faces: " + join(known));
    const std::size_t f = static_cast<std::size_t>(found - known.begin());
    require(!flags[f], file, path, "\"" + name + "\" is listed twice");
    flags[f] = true;
  }
  return flags;
}

} // namespace

void parse_container(const ObjectReader& top, Scene& s, const std::string& file) {
  const ObjectReader c = top.object("container", {"min", "max", "open", "slip"});
  s.container_min = c.vec3("min", {}, true);
  s.container_max = c.vec3("max", {}, true);
  s.open_faces = parse_faces(c, "open", file);
  s.slip_faces = parse_faces(c, "slip", file);
  for (int f = 0; f < kFaceCount; ++f)
    require(!(s.open_faces[f] && s.slip_faces[f]), file, "container.slip",
            "\"" + std::string(face_name(f)) +
                "\" is open (container.open): it has no wall to slip along");
  for (int a = 0; a < 3; ++a)
    require(s.container_max[a] - s.container_min[a] >= 2 * s.particle_spacing, file,
            "container.max",
            "must exceed container.min by at least two particle spacings on every axis (min " +
                format_vec(s.container_min) + ", max " + format_vec(s.container_max) + ")");
}

double parse_fluid(const ObjectReader& top, Scene& s, const std::string& file) {
  const json& fluid = top.at("fluid");
  require(fluid.is_array(), file, "fluid", "expected an array of blocks, got " + type_name(fluid));
  require(!fluid.empty(), file, "fluid", "must list at least one block");
  double volume = 0;
  for (std::size_t i = 0; i < fluid.size(); ++i) {
    const std::string path = "fluid[" + std::to_string(i) + "]";
    const ObjectReader b(fluid[i], path, file, {"box", "sphere", "velocity"});
    FluidBlock block;
    require(b.has("box") != b.has("sphere"), file, path,
            "needs exactly one of \"box\" or \"sphere\"");
    if (b.has("box")) {
      const ObjectReader box = b.object("box", {"min", "max"});
      block.shape = FluidBlock::Shape::box;
      block.min = box.vec3("min", {}, true);
      block.max = box.vec3("max", {}, true);
      for (int a = 0; a < 3; ++a) {
        require(block.max[a] > block.min[a], file, path + ".box.max",
                "must exceed box.min on every axis");
        require(block.min[a] >= s.container_min[a] && block.max[a] <= s.container_max[a], file,
                path + ".box",
                "fluid outside the container: box " + format_vec(block.min) + " - " +
                    format_vec(block.max) + " is not inside " + format_vec(s.container_min) +
                    " - " + format_vec(s.container_max));
      }
      volume += (block.max[0] - block.min[0]) * (block.max[1] - block.min[1]) *
                (block.max[2] - block.min[2]);
    } else {
      const ObjectReader sphere = b.object("sphere", {"center", "radius"});
      block.shape = FluidBlock::Shape::sphere;
      block.center = sphere.vec3("center", {}, true);
      block.radius = sphere.number("radius", 0.0, true);
      require(block.radius > 0, file, path + ".sphere.radius", "must be positive (m)");
      for (int a = 0; a < 3; ++a)
        require(block.center[a] - block.radius >= s.container_min[a] &&
                    block.center[a] + block.radius <= s.container_max[a],
                file, path + ".sphere",
                "fluid outside the container: sphere at " + format_vec(block.center) + " radius " +
                    format_number(block.radius) + " is not inside the container");
      volume += 4.0 / 3.0 * kPi * block.radius * block.radius * block.radius;
    }
    block.velocity = b.vec3("velocity", {0, 0, 0});
    s.fluid.push_back(block);
  }
  return volume;
}

namespace {

// A moving collider's keys: at least one, times >= 0 and strictly increasing.
std::vector<ColliderKey> parse_motion(const json& motion, const std::string& path,
                                      const std::string& file) {
  require(motion.is_array() && !motion.empty(), file, path,
          "expected a non-empty array of keys {\"time\", \"translation\", \"rotation\"}, got " +
              type_name(motion));
  std::vector<ColliderKey> keys;
  for (std::size_t k = 0; k < motion.size(); ++k) {
    const std::string key_path = path + "[" + std::to_string(k) + "]";
    const ObjectReader r(motion[k], key_path, file, {"time", "translation", "rotation"});
    ColliderKey key;
    key.time = r.number("time", 0.0, true);
    require(key.time >= 0, file, key_path + ".time", "must not be negative (s)");
    require(keys.empty() || key.time > keys.back().time, file, key_path + ".time",
            format_number(key.time) + " s does not come after the previous key's " +
                (keys.empty() ? std::string() : format_number(keys.back().time)) + " s");
    key.translation = r.vec3("translation", key.translation);
    key.rotation = r.vec3("rotation", key.rotation);
    keys.push_back(key);
  }
  return keys;
}

} // namespace

void parse_colliders(const ObjectReader& top, Scene& s, const std::string& file) {
  if (!top.has("colliders")) return;
  const json& colliders = top.at("colliders");
  require(colliders.is_array(), file, "colliders",
          "expected an array of colliders, got " + type_name(colliders));
  require(colliders.empty() || s.effects.has(Effect::walls), file, "colliders",
          "colliders are boundary particles: list the effect \"walls\" too");
  // Relative mesh paths are taken from the scene file's folder, so a scene and its meshes
  // move together.
  const fs::path folder = fs::path(file).parent_path();
  for (std::size_t i = 0; i < colliders.size(); ++i) {
    const std::string path = "colliders[" + std::to_string(i) + "]";
    const ObjectReader c(colliders[i], path, file,
                         {"mesh", "translation", "rotation", "scale", "motion"});
    ColliderSpec spec;
    const std::string mesh = c.string("mesh", "", true);
    require(!mesh.empty(), file, path + ".mesh", "must name a mesh file");
    const fs::path mesh_path(mesh);
    spec.mesh = (mesh_path.is_relative() && !folder.empty() ? folder / mesh_path : mesh_path)
                    .lexically_normal()
                    .string();
    std::error_code ec;
    require(fs::is_regular_file(spec.mesh, ec), file, path + ".mesh",
            "no such mesh file " + spec.mesh);
    spec.translation = c.vec3("translation", spec.translation);
    spec.rotation = c.vec3("rotation", spec.rotation);
    spec.scale = c.number("scale", spec.scale);
    require(spec.scale > 0, file, path + ".scale",
            "must be positive (file units to m), got " + format_number(spec.scale));
    if (c.has("motion")) spec.motion = parse_motion(c.at("motion"), path + ".motion", file);
    s.colliders.push_back(spec);
  }
}

void parse_emitters(const ObjectReader& top, Scene& s, const std::string& file) {
  if (!top.has("emitters")) return;
  const json& emitters = top.at("emitters");
  require(emitters.is_array(), file, "emitters",
          "expected an array of emitters, got " + type_name(emitters));
  const double dx = s.particle_spacing;
  for (std::size_t i = 0; i < emitters.size(); ++i) {
    const std::string path = "emitters[" + std::to_string(i) + "]";
    const ObjectReader e(emitters[i], path, file,
                         {"shape", "center", "radius", "width", "height", "velocity", "start",
                          "end", "max_particles"});
    Emitter em;
    em.shape = e.string("shape", "", true, {"circle", "rectangle"}) == "circle"
                   ? Emitter::Shape::circle
                   : Emitter::Shape::rectangle;
    em.center = e.vec3("center", {}, true);
    em.velocity = e.vec3("velocity", {}, true);
    const double speed =
        std::sqrt(em.velocity[0] * em.velocity[0] + em.velocity[1] * em.velocity[1] +
                  em.velocity[2] * em.velocity[2]);
    require(speed > 0, file, path + ".velocity", "must not be zero (it points out of the nozzle)");
    double reach = 0; // largest distance of the opening from its centre, m
    if (em.shape == Emitter::Shape::circle) {
      require(!e.has("width") && !e.has("height"), file, path,
              "a circle takes \"radius\", not width or height");
      em.radius = e.number("radius", 0.0, true);
      require(em.radius >= 0.5 * dx, file, path + ".radius",
              "must be at least half a particle spacing (m), got " + format_number(em.radius));
      reach = em.radius;
    } else {
      require(!e.has("radius"), file, path, "a rectangle takes width and height, not radius");
      em.width = e.number("width", 0.0, true);
      em.height = e.number("height", 0.0, true);
      require(em.width >= dx, file, path + ".width", "must be at least one particle spacing (m)");
      require(em.height >= dx, file, path + ".height", "must be at least one particle spacing (m)");
      reach = 0.5 * std::sqrt(em.width * em.width + em.height * em.height);
    }
    for (int a = 0; a < 3; ++a)
      require(em.center[a] - reach >= s.container_min[a] &&
                  em.center[a] + reach <= s.container_max[a],
              file, path + ".center",
              "the nozzle " + format_vec(em.center) + " (reach " + format_number(reach) +
                  " m) is not inside the container");
    em.start = e.number("start", 0.0);
    require(em.start >= 0, file, path + ".start", "must not be negative (s)");
    em.end = e.number("end", 0.0, true);
    require(em.end > em.start, file, path + ".end", "must be after start (s)");
    // Default cap: what the nozzle emits over its whole time (its lattice per layer, one
    // layer per dx travelled and one at the start), so a scene that does not care gets no
    // cut-off.
    const double layers = std::ceil(speed * (em.end - em.start) / dx) + 1;
    const double emitted = double(nozzle_lattice(em, dx).size()) * layers;
    const double cap = e.number("max_particles", emitted);
    require(cap >= 1 && cap == std::floor(cap) && cap <= kMaxParticles, file,
            path + ".max_particles", "must be a whole number of particles, at least 1");
    em.max_particles = static_cast<std::size_t>(cap);
    s.emitters.push_back(em);
  }
}

} // namespace tait::sim::scene_parse
