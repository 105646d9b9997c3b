// The reconstruction's settings (tait/reconstruct/settings.h): the string table of each choice,
// the kernel defaults, validation, and the one reader that fills the settings from JSON.
#include "tait/reconstruct/settings.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include <nlohmann/json.hpp>

#include "tait/errors.h"
#include "tait/names.h"

namespace tait::reconstruct {
namespace {

/// Default support radii, spacings: 2 for the isotropic kernel (the smallest that gives a
/// smooth field on a lattice); 4 for the anisotropic one, so that a surface kernel flattened to
/// about 0.3 of its radius still spans the one-spacing gap to the next layer (with 2 the
/// layers separate into sheets with voids between them; 4 also keeps the sphere test's volume
/// within 1.2%).
constexpr double kIsoSupport = 2.0;
constexpr double kAnisoSupport = 4.0;
/// Default voxel sizes, spacings (see ReconstructionSettings::voxel_size).
constexpr double kIsoVoxel = 1.0;
constexpr double kAnisoVoxel = 0.75;
/// Largest support radius in voxels: bounds a kernel's footprint (and the cost per particle).
constexpr double kMaxSupportVoxels = 64.0;

template <typename Enum> std::string name_of(Enum value) {
  return names(value).at(static_cast<std::size_t>(value));
}

template <typename Enum> Enum parse_choice(const std::string& name, const std::string& where) {
  const std::vector<std::string>& table = names(Enum{});
  for (std::size_t i = 0; i < table.size(); ++i)
    if (table[i] == name) return static_cast<Enum>(i);
  throw InputError(where + ": \"" + name + "\" is not one of " + join(table) +
                   did_you_mean(name, table));
}

} // namespace

const std::vector<std::string>& names(Kernel) {
  static const std::vector<std::string> table{"iso", "aniso"};
  return table;
}
const std::vector<std::string>& names(ParticleVolume) {
  static const std::vector<std::string> table{"rest", "summation"};
  return table;
}
const std::vector<std::string>& names(MeshFormat) {
  static const std::vector<std::string> table{"ply", "obj", "glb", "stl"};
  return table;
}
const std::vector<std::string>& names(ThinFeatures) {
  static const std::vector<std::string> table{"refine", "off"};
  return table;
}
std::string to_string(Kernel value) {
  return name_of(value);
}
std::string to_string(ParticleVolume value) {
  return name_of(value);
}
std::string to_string(MeshFormat value) {
  return name_of(value);
}
std::string to_string(ThinFeatures value) {
  return name_of(value);
}
Kernel parse_kernel(const std::string& name, const std::string& where) {
  return parse_choice<Kernel>(name, where);
}
ParticleVolume parse_volume(const std::string& name, const std::string& where) {
  return parse_choice<ParticleVolume>(name, where);
}
MeshFormat parse_mesh_format(const std::string& name, const std::string& where) {
  return parse_choice<MeshFormat>(name, where);
}
ThinFeatures parse_thin_features(const std::string& name, const std::string& where) {
  return parse_choice<ThinFeatures>(name, where);
}

double effective_support_radius(const ReconstructionSettings& s) {
  if (s.support_radius > 0.0) return s.support_radius;
  return s.kernel == Kernel::aniso ? kAnisoSupport : kIsoSupport;
}

double effective_voxel_size(const ReconstructionSettings& s) {
  if (s.voxel_size > 0.0) return s.voxel_size;
  return s.kernel == Kernel::aniso ? kAnisoVoxel : kIsoVoxel;
}

namespace {

/// The first setting out of its range, by key, and what it must be; none when all are valid.
struct Fault {
  std::string key, what;
};

std::optional<Fault> first_fault(const ReconstructionSettings& s) {
  auto finite_at_least = [](double v, double lo) { return std::isfinite(v) && v >= lo; };
  if (static_cast<std::size_t>(s.kernel) >= names(Kernel{}).size())
    return Fault{"kernel", "must be one of " + join(names(Kernel{}))};
  if (static_cast<std::size_t>(s.volume) >= names(ParticleVolume{}).size())
    return Fault{"volume", "must be one of " + join(names(ParticleVolume{}))};
  if (!finite_at_least(s.particle_spacing, 0.0)) return Fault{"particle_spacing", "must be >= 0"};
  if (!finite_at_least(s.support_radius, 0.0)) return Fault{"support_radius", "must be >= 0"};
  if (!finite_at_least(s.interior_support_radius, 0.0))
    return Fault{"interior_support_radius", "must be >= 0"};
  if (!finite_at_least(s.voxel_size, 0.0)) return Fault{"voxel_size", "must be >= 0"};
  if (effective_support_radius(s) / effective_voxel_size(s) > kMaxSupportVoxels)
    return Fault{"voxel_size",
                 "must be at least support_radius / 64 (the kernel spans at most 64 voxels)"};
  if (!(s.thin_band_samples >= 1.0 && s.thin_band_samples <= 8.0))
    return Fault{"thin_band_samples", "must be in [1, 8]"};
  if (s.max_refinement < 1 || s.max_refinement > 8)
    return Fault{"max_refinement", "must be in [1, 8]"};
  if (!(s.neighbourhood_radius > 0.0) || !std::isfinite(s.neighbourhood_radius))
    return Fault{"neighbourhood_radius", "must be > 0"};
  if (!finite_at_least(s.smoothing_radius, 0.0)) return Fault{"smoothing_radius", "must be >= 0"};
  if (!(s.lambda >= 0.0 && s.lambda <= 1.0)) return Fault{"lambda", "must be in [0, 1]"};
  if (!finite_at_least(s.k_r, 1.0)) return Fault{"k_r", "must be >= 1"};
  if (!(s.k_s > 0.0) || !std::isfinite(s.k_s)) return Fault{"k_s", "must be > 0"};
  if (!(s.k_n > 0.0) || !std::isfinite(s.k_n)) return Fault{"k_n", "must be > 0"};
  if (s.n_eps < 0) return Fault{"n_eps", "must be >= 0"};
  if (s.smoothing_iterations < 0) return Fault{"smoothing_iterations", "must be >= 0"};
  if (!finite_at_least(s.decimation_error, 0.0)) return Fault{"decimation_error", "must be >= 0"};
  if (!(s.decimation_ratio > 0.0 && s.decimation_ratio <= 1.0))
    return Fault{"decimation_ratio", "must be in (0, 1]"};
  return std::nullopt;
}

} // namespace

void validate_settings(const ReconstructionSettings& s) {
  if (const auto fault = first_fault(s))
    throw InputError("reconstruction settings: " + fault->key + " " + fault->what);
}

namespace {

using json = nlohmann::json;

/// Sets one field from a JSON value; throws a message (without the key) when the value is bad.
using Setter = std::function<void(const json&, MeshingSettings&)>;

Setter number(double ReconstructionSettings::*field) {
  return [field](const json& v, MeshingSettings& m) {
    if (!v.is_number()) throw std::string("expected a number");
    m.surface.*field = v.get<double>();
  };
}
Setter integer(int ReconstructionSettings::*field) {
  return [field](const json& v, MeshingSettings& m) {
    if (!v.is_number_integer()) throw std::string("expected an integer");
    const auto value = v.get<long long>();
    if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
      throw std::string("out of range");
    m.surface.*field = static_cast<int>(value);
  };
}
Setter boolean(bool ReconstructionSettings::*field) {
  return [field](const json& v, MeshingSettings& m) {
    if (!v.is_boolean()) throw std::string("expected true or false");
    m.surface.*field = v.get<bool>();
  };
}
template <typename Enum, typename Assign> Setter choice(Assign assign) {
  return [assign](const json& v, MeshingSettings& m) {
    if (!v.is_string()) throw std::string("expected a string, one of " + join(names(Enum{})));
    const std::string name = v.get<std::string>();
    const std::vector<std::string>& table = names(Enum{});
    for (std::size_t i = 0; i < table.size(); ++i)
      if (table[i] == name) return assign(m, static_cast<Enum>(i));
    throw std::string("\"" + name + "\" is not one of " + join(table) + did_you_mean(name, table));
  };
}

/// The keys of the block, in documentation order, and how each is set.
const std::vector<std::pair<std::string, Setter>>& setters() {
  using S = ReconstructionSettings;
  static const std::vector<std::pair<std::string, Setter>> table{
      {"kernel", choice<Kernel>([](MeshingSettings& m, Kernel k) { m.surface.kernel = k; })},
      {"voxel_size", number(&S::voxel_size)},
      {"support_radius", number(&S::support_radius)},
      {"thin_features", choice<ThinFeatures>([](MeshingSettings& m, ThinFeatures t) {
         m.surface.thin_features = t;
       })},
      {"thin_band_samples", number(&S::thin_band_samples)},
      {"max_refinement", integer(&S::max_refinement)},
      {"format", choice<MeshFormat>([](MeshingSettings& m, MeshFormat f) { m.format = f; })},
      {"volume",
       choice<ParticleVolume>([](MeshingSettings& m, ParticleVolume v) { m.surface.volume = v; })},
      {"interior_support_radius", number(&S::interior_support_radius)},
      {"neighbourhood_radius", number(&S::neighbourhood_radius)},
      {"smoothing_radius", number(&S::smoothing_radius)},
      {"lambda", number(&S::lambda)},
      {"bias_correction", boolean(&S::bias_correction)},
      {"smoothed_covariance", boolean(&S::smoothed_covariance)},
      {"k_r", number(&S::k_r)},
      {"k_s", number(&S::k_s)},
      {"k_n", number(&S::k_n)},
      {"n_eps", integer(&S::n_eps)},
      {"cleanup", boolean(&S::cleanup)},
      {"smoothing_iterations", integer(&S::smoothing_iterations)},
      {"decimation_ratio", number(&S::decimation_ratio)},
      {"decimation_error", number(&S::decimation_error)},
      {"velocity", boolean(&S::velocity)},
  };
  return table;
}

} // namespace

const std::vector<std::string>& meshing_setting_keys() {
  static const std::vector<std::string> keys = [] {
    std::vector<std::string> k;
    for (const auto& entry : setters())
      k.push_back(entry.first);
    return k;
  }();
  return keys;
}

MeshingSettings parse_meshing_settings(const std::string& json_object, const std::string& file,
                                       const MeshingSettings& base) {
  const std::string block = "reconstruction";
  json doc;
  try {
    doc = json::parse(json_object);
  } catch (const json::exception& e) {
    throw InputError(file + ": " + block + ": not valid JSON (" + e.what() + ")");
  }
  if (!doc.is_object()) throw InputError(file + ": " + block + ": expected an object");
  MeshingSettings m = base;
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    const std::string where = file + ": " + block + "." + it.key();
    const auto& table = setters();
    auto entry = std::find_if(table.begin(), table.end(),
                              [&](const auto& e) { return e.first == it.key(); });
    if (entry == table.end())
      throw InputError(where + ": unknown key" + did_you_mean(it.key(), meshing_setting_keys()) +
                       "; known keys: " + join(meshing_setting_keys()));
    try {
      entry->second(it.value(), m);
    } catch (const std::string& what) {
      throw InputError(where + ": " + what);
    }
  }
  if (const auto fault = first_fault(m.surface))
    throw InputError(file + ": " + block + "." + fault->key + ": " + fault->what);
  return m;
}

} // namespace tait::reconstruct
