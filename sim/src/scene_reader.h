// Reading a scene's JSON (scene_*.cpp): typed access by key with the JSON path in every error,
// unknown keys refused with a did-you-mean, and the parser's parts, one per block of the scene
// (docs/scene-format.md is the schema). Internal to tait_sim.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tait/names.h"
#include "tait/sim/scene.h"

namespace tait::sim::scene_parse {

using json = nlohmann::json;

/// Most particles a scene may have: ids are int32 (cache attribute `id`), whatever the memory.
inline constexpr double kMaxParticles = 2147483647.0;

/// Throws InputError "FILE: path: what".
[[noreturn]] void fail(const std::string& file, const std::string& path, const std::string& what);
/// fail() unless ok.
void require(bool ok, const std::string& file, const std::string& path, const std::string& what);
/// "a number", "an object", ... (for "expected X, got Y").
std::string type_name(const json& j);
using tait::did_you_mean; // " (did you mean ...?)" (tait/names.h)
using tait::join;
/// A number as %g, and a vector as [x, y, z].
std::string format_number(double v);
std::string format_vec(const Vec3& v);
/// "line L, column C" of a byte offset, for JSON syntax errors.
std::string line_and_column(const std::string& text, std::size_t offset);
/// Memory this process may still allocate, bytes (0 when nothing can be read).
double available_memory_bytes();
/// Bytes as GB with two or three significant digits.
std::string format_gigabytes(double bytes);

// Walks one JSON object: typed access by key with the JSON path in every error, and a check
// that no key was left unread (unknown keys are errors, with a did-you-mean).
/// One JSON object of the scene (see the file comment).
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

// The parts of parse_scene, in the order it calls them; each reads its block of `top` into s.
void parse_container(const ObjectReader& top, Scene& s, const std::string& file);
/// Returns the fluid volume, m^3 (blocks summed: an upper bound where they overlap).
double parse_fluid(const ObjectReader& top, Scene& s, const std::string& file);
void parse_effects(const ObjectReader& top, Scene& s, const std::string& file);
void parse_colliders(const ObjectReader& top, Scene& s, const std::string& file);
void parse_emitters(const ObjectReader& top, Scene& s, const std::string& file);
void parse_solver(const ObjectReader& top, Scene& s, const std::string& file);
void parse_material(const ObjectReader& top, Scene& s, const std::string& file);
void parse_time(const ObjectReader& top, Scene& s, const std::string& file);
/// probes and probe_rate (after the time: the rate is checked against the frame rate).
void parse_probes(const ObjectReader& top, Scene& s, const std::string& file);
/// Refuses a scene whose particles would not fit in memory or in int32 ids.
void check_memory(const Scene& s, double fluid_volume, const std::string& file);
void parse_reconstruction(const json& top, Scene& s, const std::string& file);

} // namespace tait::sim::scene_parse
