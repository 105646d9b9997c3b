// Scene parsing and validation: every key, type and value check of a scene lives here.
#include "tait/sim/scene.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "tait/errors.h"

namespace tait::sim {

namespace fs = std::filesystem;

namespace {

using nlohmann::json;

// Peak memory of a run per particle, bytes, for the up-front check that a scene fits in memory
// (a typo in the spacing would otherwise fail late with bad_alloc, or be killed by the OOM
// killer, after minutes of sampling). Fluid: the solver's columns and grid (106 bytes in float,
// 167 in double, measured at 130k particles, docs/scene-format.md "Precision") plus the initial
// lattice sample (2 x 24 bytes) and one cache frame being written (48 bytes), rounded up.
constexpr double kFluidBytesFloat = 210;
constexpr double kFluidBytesDouble = 270;
// Boundary (wall) particles: position and volume columns, their grid, and the initial sample.
constexpr double kBoundaryBytes = 64;
// Particle ids are int32 (cache attribute `id`), whatever the memory.
constexpr double kMaxParticles = 2147483647.0;
// Frame numbers are int; more than 10^7 frames (3.8 days at 30 fps) is surely a typo.
constexpr double kMaxFrames = 1e7;
// Support radius limits in spacings: below 1.5 a particle has too few neighbours for the kernel
// sums to mean anything; above 4 the cost grows with the cube for no accuracy a WCSPH step uses.
constexpr double kMinSupportSpacings = 1.5;
constexpr double kMaxSupportSpacings = 4.0;
// Default target density error when a scene names no stiffness: Becker & Teschner's 1%.
constexpr double kDefaultDensityError = 0.01;

[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what) {
  throw InputError(file + ": " + (path.empty() ? std::string("(top level)") : path) + ": " + what);
}

std::string type_name(const json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j)
    row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string did_you_mean(const std::string& key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_distance = 3; // suggest only close misspellings
  for (const std::string& k : known) {
    const std::size_t d = edit_distance(key, k);
    if (d < best_distance) best_distance = d, best = k;
  }
  return best.empty() ? std::string() : " (did you mean \"" + best + "\"?)";
}

std::string join(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names)
    out += (out.empty() ? "" : ", ") + n;
  return out;
}

// Walks one JSON object: typed access by key with the JSON path in every error, and a check
// that no key was left unread (unknown keys are errors, with a did-you-mean).
class ObjectReader {
public:
  ObjectReader(const json& object, std::string path, const std::string& file,
               std::vector<std::string> known)
      : object_(object), path_(std::move(path)), file_(file), known_(std::move(known)) {
    if (!object_.is_object()) fail(file_, path_, "expected an object, got " + type_name(object_));
    for (auto it = object_.begin(); it != object_.end(); ++it) {
      if (std::find(known_.begin(), known_.end(), it.key()) == known_.end())
        fail(file_, child(it.key()),
             "unknown key" + did_you_mean(it.key(), known_) + "; known keys: " + join(known_));
    }
  }

  std::string child(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const std::string& key) const { return object_.contains(key); }
  const json& at(const std::string& key) const {
    if (!has(key)) fail(file_, child(key), "required key is missing");
    return object_.at(key);
  }

  double number(const std::string& key, double fallback, bool required = false) const {
    if (!has(key)) {
      if (required) fail(file_, child(key), "required key is missing");
      return fallback;
    }
    return number_value(object_.at(key), child(key));
  }
  double number_value(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(file_, path, "expected a number, got " + type_name(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(file_, path, "must be finite");
    return v;
  }
  std::string string(const std::string& key, const std::string& fallback, bool required = false,
                     const std::vector<std::string>& choices = {}) const {
    if (!has(key)) {
      if (required) fail(file_, child(key), "required key is missing");
      return fallback;
    }
    const json& j = object_.at(key);
    if (!j.is_string()) fail(file_, child(key), "expected a string, got " + type_name(j));
    const std::string v = j.get<std::string>();
    if (!choices.empty() && std::find(choices.begin(), choices.end(), v) == choices.end())
      fail(file_, child(key),
           "\"" + v + "\" is not one of " + join(choices) + did_you_mean(v, choices));
    return v;
  }
  bool boolean(const std::string& key, bool fallback) const {
    if (!has(key)) return fallback;
    const json& j = object_.at(key);
    if (!j.is_boolean()) fail(file_, child(key), "expected true or false, got " + type_name(j));
    return j.get<bool>();
  }
  Vec3 vec3(const std::string& key, const Vec3& fallback, bool required = false) const {
    if (!has(key)) {
      if (required) fail(file_, child(key), "required key is missing");
      return fallback;
    }
    const json& j = object_.at(key);
    if (!j.is_array() || j.size() != 3)
      fail(file_, child(key),
           "expected an array of 3 numbers [x, y, z], got " + type_name(j) +
               (j.is_array() ? " of " + std::to_string(j.size()) : ""));
    Vec3 v{};
    for (int a = 0; a < 3; ++a)
      v[a] = number_value(j[a], child(key) + "[" + std::to_string(a) + "]");
    return v;
  }
  ObjectReader object(const std::string& key, std::vector<std::string> known) const {
    return ObjectReader(at(key), child(key), file_, std::move(known));
  }

private:
  const json& object_;
  std::string path_;
  const std::string& file_;
  std::vector<std::string> known_;
};

void require(bool ok, const std::string& file, const std::string& path, const std::string& what) {
  if (!ok) fail(file, path, what);
}

std::string format_number(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", v);
  return buffer;
}

std::string format_vec(const Vec3& v) {
  return "[" + format_number(v[0]) + ", " + format_number(v[1]) + ", " + format_number(v[2]) + "]";
}

// Line and column of a byte offset, for JSON syntax errors.
std::string line_and_column(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1, column = 1;
  for (std::size_t i = 0; i + 1 < offset; ++i) {
    if (text[i] == '\n')
      ++line, column = 1;
    else
      ++column;
  }
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

// Memory this process may still allocate, bytes: MemAvailable from /proc/meminfo (free plus
// reclaimable page cache), else sysconf's free physical pages; capped by a cgroup v2 limit
// (containers, CI runners) when one is set. 0 when nothing can be read.
double available_memory_bytes() {
  double available = 0;
  {
    std::ifstream meminfo("/proc/meminfo");
    std::string key;
    double kib = 0;
    std::string unit;
    while (meminfo >> key >> kib) {
      std::getline(meminfo, unit);
      if (key == "MemAvailable:") {
        available = kib * 1024.0;
        break;
      }
    }
  }
  if (available <= 0) {
    const long pages = sysconf(_SC_AVPHYS_PAGES), page_size = sysconf(_SC_PAGESIZE);
    if (pages > 0 && page_size > 0) available = double(pages) * double(page_size);
  }
  std::ifstream limit_file("/sys/fs/cgroup/memory.max"),
      usage_file("/sys/fs/cgroup/memory.current");
  double limit = 0, usage = 0;
  if (limit_file >> limit && limit > 0) {
    if (!(usage_file >> usage)) usage = 0;
    const double room = std::max(0.0, limit - usage);
    available = available > 0 ? std::min(available, room) : room;
  }
  return available;
}

std::string format_gigabytes(double bytes) {
  char buffer[32];
  const double gb = bytes / 1e9;
  std::snprintf(buffer, sizeof buffer, gb >= 100 ? "%.3g" : gb >= 1 ? "%.1f" : "%.2g", gb);
  return buffer;
}

} // namespace

const std::vector<Effect>& all_effects() {
  static const std::vector<Effect> effects = {
      Effect::gravity, Effect::pressure,      Effect::viscosity,      Effect::artificial_viscosity,
      Effect::walls,   Effect::wall_friction, Effect::surface_tension};
  return effects;
}

const char* effect_name(Effect e) {
  switch (e) {
  case Effect::gravity:
    return "gravity";
  case Effect::pressure:
    return "pressure";
  case Effect::viscosity:
    return "viscosity";
  case Effect::artificial_viscosity:
    return "artificial_viscosity";
  case Effect::walls:
    return "walls";
  case Effect::wall_friction:
    return "wall_friction";
  case Effect::surface_tension:
    return "surface_tension";
  }
  return "?";
}

std::vector<std::string> EffectSet::names() const {
  std::vector<std::string> out;
  for (Effect e : all_effects())
    if (has(e)) out.emplace_back(effect_name(e));
  return out;
}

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

int TimeSettings::frame_count() const {
  return static_cast<int>(std::llround(duration * fps)) + 1;
}

std::string fnv1a_hex(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull; // FNV-1a 64 offset basis
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull; // FNV-1a 64 prime
  }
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
                          "solver", "reconstruction"});
  s.name = top.string("name", "", true);
  require(!s.name.empty(), file, "name", "must not be empty");
  s.description = top.string("description", "");

  // Particle spacing first: other checks are relative to it.
  s.particle_spacing = top.number("particle_spacing", 0.0, true);
  require(s.particle_spacing > 0, file, "particle_spacing",
          "must be positive (m), got " + format_number(s.particle_spacing));

  {
    const ObjectReader c = top.object("container", {"min", "max", "open"});
    s.container_min = c.vec3("min", {}, true);
    s.container_max = c.vec3("max", {}, true);
    if (c.has("open")) {
      const json& open = c.at("open");
      require(open.is_array(), file, "container.open",
              "expected an array of face names, got " + type_name(open));
      std::vector<std::string> known;
      for (int f = 0; f < kFaceCount; ++f)
        known.emplace_back(face_name(f));
      for (std::size_t i = 0; i < open.size(); ++i) {
        const std::string path = "container.open[" + std::to_string(i) + "]";
        require(open[i].is_string(), file, path, "expected a face name, got " + type_name(open[i]));
        const std::string name = open[i].get<std::string>();
        const auto found = std::find(known.begin(), known.end(), name);
        require(found != known.end(), file, path,
                "unknown face \"" + name + "\"" + did_you_mean(name, known) +
                    "; faces: " + join(known));
        const std::size_t f = static_cast<std::size_t>(found - known.begin());
        require(!s.open_faces[f], file, path, "\"" + name + "\" is listed twice");
        s.open_faces[f] = true;
      }
    }
    for (int a = 0; a < 3; ++a)
      require(s.container_max[a] - s.container_min[a] >= 2 * s.particle_spacing, file,
              "container.max",
              "must exceed container.min by at least two particle spacings on every axis (min " +
                  format_vec(s.container_min) + ", max " + format_vec(s.container_max) + ")");
  }

  double fluid_volume = 0; // m^3, sum over blocks (overlaps counted twice: an upper bound)
  {
    const json& fluid = top.at("fluid");
    require(fluid.is_array(), file, "fluid",
            "expected an array of blocks, got " + type_name(fluid));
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
                  "fluid outside the container: sphere at " + format_vec(block.center) +
                      " radius " + format_number(block.radius) + " is not inside the container");
        volume += 4.0 / 3.0 * M_PI * block.radius * block.radius * block.radius;
      }
      block.velocity = b.vec3("velocity", {0, 0, 0});
      s.fluid.push_back(block);
    }
    fluid_volume = volume;
  }

  // Effects before the material: which settings are required depends on them.
  {
    const json& effects = top.at("effects");
    require(effects.is_array(), file, "effects",
            "expected an array of effect names, got " + type_name(effects));
    std::vector<std::string> known;
    for (Effect e : all_effects())
      known.emplace_back(effect_name(e));
    for (std::size_t i = 0; i < effects.size(); ++i) {
      const std::string path = "effects[" + std::to_string(i) + "]";
      require(effects[i].is_string(), file, path,
              "expected an effect name, got " + type_name(effects[i]));
      const std::string name = effects[i].get<std::string>();
      bool found = false;
      for (Effect e : all_effects()) {
        if (name == effect_name(e)) {
          require(!s.effects.has(e), file, path, "\"" + name + "\" is listed twice");
          s.effects.add(e);
          found = true;
        }
      }
      require(found, file, path,
              "unknown effect \"" + name + "\"" + did_you_mean(name, known) +
                  "; known effects: " + join(known));
    }
  }

  s.gravity = top.vec3("gravity", s.gravity);

  if (top.has("colliders")) {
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
      const ObjectReader c(colliders[i], path, file, {"mesh", "translation", "rotation", "scale"});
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
      s.colliders.push_back(spec);
    }
  }

  if (top.has("emitters")) {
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
      require(speed > 0, file, path + ".velocity",
              "must not be zero (it points out of the nozzle)");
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
        require(em.height >= dx, file, path + ".height",
                "must be at least one particle spacing (m)");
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

  {
    const ObjectReader m =
        top.object("material", {"rest_density", "viscosity", "exponent", "stiffness",
                                "speed_of_sound", "density_error", "max_speed", "negative_pressure",
                                "artificial_viscosity", "wall_friction", "surface_tension"});
    Material& mat = s.material;
    mat.rest_density = m.number("rest_density", mat.rest_density);
    require(mat.rest_density > 0, file, "material.rest_density",
            "must be positive (kg/m^3), got " + format_number(mat.rest_density));
    mat.viscosity = m.number("viscosity", 0.0);
    require(mat.viscosity >= 0, file, "material.viscosity", "must not be negative (Pa s)");
    if (s.effects.has(Effect::viscosity))
      require(mat.viscosity > 0, file, "material.viscosity",
              "the effect \"viscosity\" is listed, so the viscosity must be positive (Pa s)");
    mat.exponent = m.number("exponent", mat.exponent);
    require(mat.exponent >= 1, file, "material.exponent", "must be at least 1 (Tait gamma)");
    mat.clamp_negative_pressure =
        m.string("negative_pressure", "clamp", false, {"clamp", "keep"}) == "clamp";
    mat.artificial_viscosity = m.number("artificial_viscosity", 0.0);
    require(mat.artificial_viscosity >= 0, file, "material.artificial_viscosity",
            "must not be negative");
    if (s.effects.has(Effect::artificial_viscosity))
      require(mat.artificial_viscosity > 0, file, "material.artificial_viscosity",
              "the effect \"artificial_viscosity\" is listed, so alpha must be positive");
    if (s.effects.has(Effect::surface_tension)) {
      require(s.effects.has(Effect::pressure), file, "effects",
              "\"surface_tension\" acts on a pressure-bound fluid: list \"pressure\" too");
      const ObjectReader st = m.object("surface_tension", {"model", "coefficient", "sigma"});
      mat.surface_tension_model =
          st.string("model", "akinci", false, {"akinci", "becker_teschner"}) == "akinci"
              ? SurfaceTensionModel::akinci
              : SurfaceTensionModel::becker_teschner;
      require(st.has("coefficient") != st.has("sigma"), file, "material.surface_tension",
              "give exactly one of \"coefficient\" (the model's) and \"sigma\" (N/m)");
      if (st.has("coefficient")) {
        mat.surface_tension = st.number("coefficient", 0.0, true);
        require(mat.surface_tension > 0, file, "material.surface_tension.coefficient",
                "must be positive");
      } else {
        require(mat.surface_tension_model == SurfaceTensionModel::akinci, file,
                "material.surface_tension.sigma",
                "only the akinci model is calibrated against sigma: give becker_teschner's "
                "\"coefficient\" (m^3/s^2)");
        mat.surface_tension_target_sigma = st.number("sigma", 0.0, true);
        require(mat.surface_tension_target_sigma > 0, file, "material.surface_tension.sigma",
                "must be positive (N/m; water is 0.072)");
      }
    } else {
      require(!m.has("surface_tension"), file, "material.surface_tension",
              "is set but the effect \"surface_tension\" is not listed");
    }
    mat.wall_friction = m.number("wall_friction", 0.0);
    require(mat.wall_friction >= 0, file, "material.wall_friction", "must not be negative (Pa s)");
    if (s.effects.has(Effect::wall_friction)) {
      require(mat.wall_friction > 0, file, "material.wall_friction",
              "the effect \"wall_friction\" is listed, so the coefficient must be positive (Pa s)");
      require(s.effects.has(Effect::walls), file, "effects",
              "\"wall_friction\" couples the fluid to the walls: list \"walls\" too");
    } else {
      require(mat.wall_friction == 0, file, "material.wall_friction",
              "is set but the effect \"wall_friction\" is not listed");
    }

    const int given =
        int(m.has("stiffness")) + int(m.has("speed_of_sound")) + int(m.has("density_error"));
    require(given <= 1, file, "material",
            "give at most one of stiffness, speed_of_sound and density_error");
    const double gamma = mat.exponent, rho0 = mat.rest_density;
    if (m.has("stiffness")) {
      mat.stiffness = m.number("stiffness", 0.0);
      require(mat.stiffness > 0, file, "material.stiffness", "must be positive (Pa)");
      mat.stiffness_source = "stiffness";
    } else if (m.has("speed_of_sound")) {
      mat.speed_of_sound = m.number("speed_of_sound", 0.0);
      require(mat.speed_of_sound > 0, file, "material.speed_of_sound", "must be positive (m/s)");
      mat.stiffness = rho0 * mat.speed_of_sound * mat.speed_of_sound / gamma;
      mat.stiffness_source = "speed_of_sound";
    } else {
      const double eta = m.number("density_error", kDefaultDensityError);
      require(eta > 0 && eta < 1, file, "material.density_error",
              "must lie in (0, 1) (a fraction, 0.01 = 1%)");
      // Default expected speed: the dam-break front speed of shallow-water theory, 2 sqrt(g H)
      // (Ritter 1892), for the height H of the highest fluid point above the container floor,
      // plus the largest initial speed. It is sqrt(2) times the free-fall speed sqrt(2 g H),
      // which this estimate used before and which real flows exceed by 2-2.5x at fronts and
      // splashes (measured: 5.0 m/s in a 0.3 m dam break, free fall 2.4 m/s), so that a scene's
      // density_error was overshot about 4-fold locally (33% peak compression at eta = 5%).
      double top_y = s.container_min[1], v0 = 0;
      for (const FluidBlock& b : s.fluid) {
        top_y =
            std::max(top_y, b.shape == FluidBlock::Shape::box ? b.max[1] : b.center[1] + b.radius);
        v0 = std::max(v0, std::sqrt(b.velocity[0] * b.velocity[0] + b.velocity[1] * b.velocity[1] +
                                    b.velocity[2] * b.velocity[2]));
      }
      // Emitted fluid: its nozzle height and its speed count as a block's.
      for (const Emitter& em : s.emitters) {
        top_y = std::max(top_y, em.center[1]);
        v0 = std::max(v0,
                      std::sqrt(em.velocity[0] * em.velocity[0] + em.velocity[1] * em.velocity[1] +
                                em.velocity[2] * em.velocity[2]));
      }
      const double g = std::sqrt(s.gravity[0] * s.gravity[0] + s.gravity[1] * s.gravity[1] +
                                 s.gravity[2] * s.gravity[2]);
      const double fall = 2 * std::sqrt(g * (top_y - s.container_min[1])) + v0;
      mat.max_speed = m.number("max_speed", fall);
      require(mat.max_speed > 0, file, "material.max_speed",
              "must be positive (m/s); the scene has no gravity or motion to estimate it from");
      // Becker & Teschner 2007, sec. 4: c_s = v_max / sqrt(eta), k = rho0 c_s^2 / gamma.
      mat.speed_of_sound = mat.max_speed / std::sqrt(eta);
      mat.stiffness = rho0 * mat.speed_of_sound * mat.speed_of_sound / gamma;
      mat.stiffness_source = "density_error";
    }
    if (!m.has("density_error"))
      require(!m.has("max_speed"), file, "material.max_speed", "is used only with density_error");
    // Speed of sound of the Tait equation: c_s^2 = dp/drho at rho0 = gamma k / rho0.
    mat.speed_of_sound = std::sqrt(gamma * mat.stiffness / rho0);
  }

  if (top.has("time")) {
    const ObjectReader t =
        top.object("time", {"duration", "fps", "cfl", "force_factor", "viscous_factor",
                            "capillary_factor", "dt_min", "dt_max"});
    TimeSettings& ts = s.time;
    ts.duration = t.number("duration", ts.duration);
    require(ts.duration > 0, file, "time.duration", "must be positive (s)");
    ts.fps = t.number("fps", ts.fps);
    require(ts.fps > 0, file, "time.fps", "must be positive (frames per second)");
    require(ts.duration * ts.fps <= kMaxFrames, file, "time",
            "duration * fps = " + format_number(ts.duration * ts.fps) + " frames, more than " +
                format_number(kMaxFrames));
    require(ts.frame_count() >= 2, file, "time",
            "duration * fps must give at least one frame after frame 0");
    ts.cfl = t.number("cfl", ts.cfl);
    require(ts.cfl > 0 && ts.cfl <= 1, file, "time.cfl", "must lie in (0, 1]");
    ts.force_factor = t.number("force_factor", ts.force_factor);
    require(ts.force_factor > 0 && ts.force_factor <= 1, file, "time.force_factor",
            "must lie in (0, 1]");
    ts.viscous_factor = t.number("viscous_factor", ts.viscous_factor);
    require(ts.viscous_factor > 0 && ts.viscous_factor <= 1, file, "time.viscous_factor",
            "must lie in (0, 1]");
    ts.capillary_factor = t.number("capillary_factor", ts.capillary_factor);
    require(ts.capillary_factor > 0 && ts.capillary_factor <= 1, file, "time.capillary_factor",
            "must lie in (0, 1]");
    ts.dt_min = t.number("dt_min", ts.dt_min);
    require(ts.dt_min > 0, file, "time.dt_min", "must be positive (s)");
    ts.dt_max = t.number("dt_max", ts.dt_max);
    require(ts.dt_max >= ts.dt_min, file, "time.dt_max", "must be at least time.dt_min (s)");
  }

  if (top.has("solver")) {
    const ObjectReader v =
        top.object("solver", {"kernel", "pressure_force", "precision", "support_radius"});
    SolverSettings& ss = s.solver;
    ss.kernel = v.string("kernel", "cubic_spline", false, {"cubic_spline", "muller"}) == "muller"
                    ? KernelFamily::muller
                    : KernelFamily::cubic_spline;
    ss.pressure_form = v.string("pressure_force", "density_weighted", false,
                                {"average", "density_weighted"}) == "average"
                           ? PressureForm::average
                           : PressureForm::density_weighted;
    ss.precision = v.string("precision", "float", false, {"float", "double"}) == "double"
                       ? Precision::double_precision
                       : Precision::single_precision;
    ss.support_radius = v.number("support_radius", ss.support_radius);
    require(ss.support_radius >= kMinSupportSpacings && ss.support_radius <= kMaxSupportSpacings,
            file, "solver.support_radius",
            "must lie in [" + format_number(kMinSupportSpacings) + ", " +
                format_number(kMaxSupportSpacings) + "] particle spacings");
  }

  // Memory, estimated before anything is allocated: fluid lattice points (volume / dx^3) and,
  // with walls, one layer of boundary particles on the container faces (area / dx^2).
  {
    const double dx = s.particle_spacing;
    double fluid = fluid_volume / (dx * dx * dx);
    for (const Emitter& em : s.emitters)
      fluid += double(em.max_particles);
    double boundary = 0;
    if (s.effects.has(Effect::walls)) {
      double n[3];
      for (int a = 0; a < 3; ++a)
        n[a] = (s.container_max[a] - s.container_min[a]) / dx + 1;
      boundary = 2 * (n[0] * n[1] + n[1] * n[2] + n[0] * n[2]);
    }
    const double per_fluid =
        s.solver.precision == Precision::double_precision ? kFluidBytesDouble : kFluidBytesFloat;
    const double needed = fluid * per_fluid + boundary * kBoundaryBytes;
    const std::string count =
        "the fluid blocks would hold about " + format_number(fluid) + " particles" +
        (boundary > 0 ? " and the walls about " + format_number(boundary) : std::string());
    const double available = available_memory_bytes();
    require(available <= 0 || needed <= available, file, "particle_spacing",
            count + ", which needs about " + format_gigabytes(needed) + " GB of memory; " +
                format_gigabytes(available) + " GB are available");
    require(fluid <= kMaxParticles && boundary <= kMaxParticles, file, "particle_spacing",
            count + ", more than the " + format_number(kMaxParticles) +
                " that int32 particle ids can number");
  }

  if (top.has("reconstruction")) {
    const ObjectReader r = top.object("reconstruction", {"kernel", "voxel_size", "format"});
    ReconstructionSettings& rs = s.reconstruction;
    rs.kernel = r.string("kernel", rs.kernel, false, {"iso", "aniso"});
    rs.voxel_size = r.number("voxel_size", rs.voxel_size);
    require(rs.voxel_size > 0, file, "reconstruction.voxel_size",
            "must be positive (in particle spacings)");
    rs.format = r.string("format", rs.format, false, {"ply", "obj", "glb", "stl"});
  }
  return s;
}

} // namespace tait::sim
