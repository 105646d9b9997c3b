// The scene's probes (docs/scene-format.md, "Probes"): a list of named measurements and the rate
// they are sampled at. One part of parse_scene (scene_reader.h).
#include <algorithm>
#include <set>
#include <utility>

#include "scene_reader.h"

namespace tait::sim {

namespace {

// The probe types and their scene names: the one table the name, the parser and the choices in
// its error read.
constexpr std::pair<ProbeSpec::Type, const char*> kProbeTypes[] = {
    {ProbeSpec::Type::pressure, "pressure"},
    {ProbeSpec::Type::height, "height"},
    {ProbeSpec::Type::front, "front"},
    {ProbeSpec::Type::wall_pressure, "wall_pressure"},
};

} // namespace

const char* probe_type_name(ProbeSpec::Type type) {
  for (const auto& [t, name] : kProbeTypes)
    if (t == type) return name;
  return "?";
}

namespace scene_parse {
namespace {

// Most samples a run may write per probe: probes.csv stays a file a spreadsheet opens.
constexpr double kMaxProbeSamples = 1e7;

const std::vector<std::string>& probe_type_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> out;
    for (const auto& entry : kProbeTypes)
      out.push_back(entry.second);
    return out;
  }();
  return names;
}

// The type of a name the reader has checked against probe_type_names().
ProbeSpec::Type probe_type(const std::string& name) {
  for (const auto& [type, type_name] : kProbeTypes)
    if (name == type_name) return type;
  return ProbeSpec::Type::pressure;
}

// A probe's name is a bare CSV column: no separator, quote or line break, and not "time".
void check_probe_name(const std::string& name, const std::string& file, const std::string& path) {
  require(!name.empty(), file, path, "must not be empty");
  require(name.find_first_of(",\"\n\r") == std::string::npos, file, path,
          "\"" + name + "\" is a probes.csv column name: no comma, quote or line break");
  require(name != "time", file, path, "\"time\" is the first column of probes.csv");
}

ProbeSpec parse_probe(const json& entry, const std::string& path, const Scene& s,
                      const std::string& file) {
  const ObjectReader p(entry, path, file, {"name", "type", "at", "axis"});
  ProbeSpec probe;
  probe.name = p.string("name", "", true);
  check_probe_name(probe.name, file, path + ".name");
  probe.type = probe_type(p.string("type", "", true, probe_type_names()));
  if (probe.type == ProbeSpec::Type::front) {
    require(!p.has("at"), file, path + ".at", "a front probe takes \"axis\", not a point");
    const std::string axis = p.string("axis", "", true, {"x", "y", "z"});
    probe.axis = axis[0] - 'x';
    return probe;
  }
  require(!p.has("axis"), file, path + ".axis",
          std::string("a ") + probe_type_name(probe.type) + " probe takes \"at\", not an axis");
  probe.at = p.vec3("at", {}, true);
  // A probe is read from the fluid inside the container; beyond it (by more than a support
  // radius, where a wall's fluid can still reach) it could only ever read 0.
  const double reach = s.support_radius();
  for (int a = 0; a < 3; ++a) {
    if (probe.type == ProbeSpec::Type::height && a == 1) continue; // a gauge spans the height
    require(probe.at[a] >= s.container_min[a] - reach && probe.at[a] <= s.container_max[a] + reach,
            file, path + ".at[" + std::to_string(a) + "]",
            format_number(probe.at[a]) + " m lies outside the container [" +
                format_number(s.container_min[a]) + ", " + format_number(s.container_max[a]) +
                "] m");
  }
  return probe;
}

} // namespace

void parse_probes(const ObjectReader& top, Scene& s, const std::string& file) {
  // The default is never below the frame rate (a 2500 fps scene samples its probes per frame).
  s.probe_rate = top.number("probe_rate", std::max(kDefaultProbeRate, s.time.fps));
  require(s.probe_rate >= s.time.fps, file, "probe_rate",
          "must be at least time.fps = " + format_number(s.time.fps) + " Hz, got " +
              format_number(s.probe_rate));
  require(s.probe_rate * s.time.duration <= kMaxProbeSamples, file, "probe_rate",
          "probe_rate * time.duration = " + format_number(s.probe_rate * s.time.duration) +
              " samples, more than " + format_number(kMaxProbeSamples));
  if (!top.has("probes")) return;
  const json& probes = top.at("probes");
  require(probes.is_array(), file, "probes",
          "expected an array of probes, got " + type_name(probes));
  std::set<std::string> names;
  for (std::size_t i = 0; i < probes.size(); ++i) {
    const std::string path = "probes[" + std::to_string(i) + "]";
    ProbeSpec probe = parse_probe(probes[i], path, s, file);
    require(names.insert(probe.name).second, file, path + ".name",
            "\"" + probe.name + "\" names another probe too (names are probes.csv columns)");
    s.probes.push_back(std::move(probe));
  }
}

} // namespace scene_parse
} // namespace tait::sim
