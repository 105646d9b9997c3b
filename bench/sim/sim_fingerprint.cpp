// sim_fingerprint: a digest of the solver's state after a few steps, for every composition of
// effects the solver compiles (gravity, pressure, viscosity, artificial viscosity, walls, wall
// friction, both surface tension models), both kernel sets, both pressure forms and both
// precisions, plus the scene features (a mesh collider, an open face, an emitter) and the
// start-up relaxation. Two builds that print the same lines compute the same physics bit for
// bit: the check for a refactoring of the solver that must not change its results
// (scripts/check-same-physics runs it against a build of another commit).
//
//   build/bin/sim_fingerprint [--threads N] [--seconds T] [--filter SUBSTRING]
//
// Two blocks of fluid move against each other, so the viscous terms have velocity differences
// to act on. Each line: configuration name, FNV-1a 64 digest of positions, velocities,
// accelerations, densities and pressures (in id order, as doubles), the time reached and the step
// count.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <tbb/global_control.h>

#include "tait/sim/scene.h"
#include "tait/sim/solver.h"

using namespace tait::sim;

namespace {

// Simulated time each configuration advances by default (--seconds): tens of steps at this size.
constexpr double kAdvanceSeconds = 0.012;

struct Digest {
  std::uint64_t h = 14695981039346656037ull;
  void add(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  void add(const std::vector<Vec3>& v) {
    if (!v.empty()) add(v.data(), v.size() * sizeof(Vec3));
  }
  void add(const std::vector<double>& v) {
    if (!v.empty()) add(v.data(), v.size() * sizeof(double));
  }
};

struct Config {
  std::string name;
  std::string json;
  bool overlap = false; // hand the solver an overlapping pile (start-up relaxation)
};

std::string scene_json(const std::string& effects, const std::string& material,
                       const std::string& solver, const std::string& extra) {
  return R"({"name": "fingerprint", "container": {"min": [0, 0, 0], "max": [0.3, 0.3, 0.3])" +
         extra + R"(},
  "particle_spacing": 0.015,
  "fluid": [{"box": {"min": [0, 0, 0], "max": [0.08, 0.2, 0.16]}, "velocity": [0.3, 0, 0.1]},
            {"box": {"min": [0.08, 0, 0], "max": [0.16, 0.2, 0.16]}, "velocity": [-0.2, 0.1, 0]}],
  "material": {"rest_density": 1000, "speed_of_sound": 20)" +
         material + R"(},
  "effects": [)" +
         effects + R"(], "solver": {)" + solver + R"(},
  "time": {"duration": 1, "fps": 30}})";
}

std::vector<Config> configurations() {
  std::vector<Config> out;
  const char* kernels[] = {"cubic_spline", "muller"};
  const char* forms[] = {"density_weighted", "average"};
  const char* precisions[] = {"float", "double"};
  for (const char* kernel : kernels)
    for (const char* form : forms)
      for (const char* precision : precisions)
        for (unsigned bits = 0; bits < 160; ++bits) {
          const bool gravity = bits & 1, viscosity = bits & 2, artificial = bits & 4;
          // 0 none, 1 walls, 2 walls + friction, 3 walls + wall law, 4 walls + friction + law
          const int walls = (bits >> 3) % 5;
          const int surface = (bits / 40) % 4; // 0 none, 1 pressure, 2 + akinci, 3 + becker
          std::string effects, material, name;
          auto effect = [&](const char* e) {
            effects += std::string(effects.empty() ? "" : ", ") + "\"" + e + "\"";
            name += std::string(name.empty() ? "" : "+") + e;
          };
          if (gravity) effect("gravity");
          if (surface >= 1) effect("pressure");
          if (viscosity) effect("viscosity"), material += R"(, "viscosity": 0.05)";
          if (artificial)
            effect("artificial_viscosity"), material += R"(, "artificial_viscosity": 0.1)";
          if (walls >= 1) effect("walls");
          if (walls == 2 || walls == 4)
            effect("wall_friction"), material += R"(, "wall_friction": 0.05)";
          if (walls >= 3) {
            effect("wall_law");
            if (!viscosity) material += R"(, "viscosity": 0.001)"; // the law's nu
          }
          if (surface >= 2) effect("surface_tension");
          if (surface == 2)
            material += R"(, "surface_tension": {"model": "akinci", "sigma": 0.07})";
          if (surface == 3)
            material +=
                R"(, "surface_tension": {"model": "becker_teschner", "coefficient": 0.002})";
          if (name.empty()) name = "none";
          const std::string solver = std::string(R"("kernel": ")") + kernel +
                                     R"(", "pressure_force": ")" + form + R"(", "precision": ")" +
                                     precision + "\"";
          out.push_back({name + "/" + kernel + "/" + form + "/" + precision,
                         scene_json(effects, material, solver, ""), false});
        }
  const std::string water = R"(, "viscosity": 0.05)";
  const std::string base = R"("gravity", "pressure", "viscosity", "walls")";
  for (const char* precision : precisions) {
    const std::string solver = std::string(R"("precision": ")") + precision + "\"";
    out.push_back({std::string("open_face/") + precision,
                   scene_json(base, water, solver, R"(, "open": ["x_max", "y_max"])"), false});
    out.push_back(
        {std::string("relaxation/") + precision, scene_json(base, water, solver, ""), true});
    out.push_back({std::string("slip_faces/") + precision,
                   scene_json(base + std::string(R"(, "wall_friction", "wall_law")"),
                              water + std::string(R"(, "wall_friction": 0.05)"), solver,
                              R"(, "slip": ["z_min", "x_max"])"),
                   false});
  }
  return out;
}

// Scene features that need more than the container: an emitter and a mesh collider.
std::vector<Config> feature_configurations(const std::string& source_dir) {
  std::vector<Config> out;
  const std::string water = R"(, "viscosity": 0.05)";
  const std::string base = R"("gravity", "pressure", "viscosity", "walls")";
  std::string emitter = scene_json(base, water, "", "");
  emitter.insert(emitter.rfind('}'), R"(, "emitters": [{"shape": "circle", "center": [0.2, 0.25,
    0.2], "radius": 0.03, "velocity": [0, -1.5, 0], "start": 0, "end": 1}])");
  out.push_back({"emitter", emitter, false});
  std::string collider = scene_json(base, water, "", "");
  collider.insert(collider.rfind('}'), R"(, "colliders": [{"mesh": ")" + source_dir +
                                           R"(/data/meshes/sphere.obj", "translation": [0.22,
    0.08, 0.15], "scale": 0.06}])");
  out.push_back({"collider", collider, false});
  return out;
}

std::string fingerprint(const Config& config, double seconds) {
  const Scene scene = parse_scene(config.json, config.name);
  Solver solver(scene);
  if (config.overlap) {
    // Every second particle moved onto its neighbour's place, a third of a spacing apart:
    // densities far above the relaxation trigger.
    std::vector<Vec3> p = solver.positions(), v = solver.velocities();
    for (std::size_t i = 1; i < p.size(); i += 2)
      for (int a = 0; a < 3; ++a)
        p[i][a] = p[i - 1][a] + (a == 0 ? 0.005 : 0.0);
    solver.set_particles(p, v);
  }
  solver.advance_to(seconds);
  // One digest per quantity, so a difference says where it starts.
  Digest x, v, a, rho, p, id;
  x.add(solver.positions());
  v.add(solver.velocities());
  a.add(solver.accelerations());
  rho.add(solver.densities());
  p.add(solver.pressures());
  const std::vector<std::int32_t> ids = solver.ids();
  if (!ids.empty()) id.add(ids.data(), ids.size() * sizeof(std::int32_t));
  char line[640];
  std::snprintf(line, sizeof line,
                "%s x=%016llx v=%016llx a=%016llx rho=%016llx p=%016llx id=%016llx t=%.17g "
                "steps=%llu n=%zu relax=%llu",
                config.name.c_str(), static_cast<unsigned long long>(x.h),
                static_cast<unsigned long long>(v.h), static_cast<unsigned long long>(a.h),
                static_cast<unsigned long long>(rho.h), static_cast<unsigned long long>(p.h),
                static_cast<unsigned long long>(id.h), solver.time(),
                static_cast<unsigned long long>(solver.steps()), solver.fluid_count(),
                static_cast<unsigned long long>(solver.counters().relaxation_steps));
  return line;
}

} // namespace

int main(int argc, char** argv) {
  int threads = 0;
  double seconds = kAdvanceSeconds;
  std::string filter;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--threads" && i + 1 < argc)
      threads = std::atoi(argv[++i]);
    else if (arg == "--seconds" && i + 1 < argc)
      seconds = std::atof(argv[++i]);
    else if (arg == "--filter" && i + 1 < argc)
      filter = argv[++i];
    else {
      std::cerr << "usage: sim_fingerprint [--threads N] [--seconds T] [--filter SUBSTRING]\n";
      return 2;
    }
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  threads);
  std::vector<Config> all = configurations();
  for (Config& c : feature_configurations(TAIT_SOURCE_DIR))
    all.push_back(std::move(c));
  for (const Config& c : all) {
    if (!filter.empty() && c.name.find(filter) == std::string::npos) continue;
    try {
      std::cout << fingerprint(c, seconds) << std::endl;
    } catch (const std::exception& e) {
      std::cout << c.name << " error: " << e.what() << std::endl;
    }
  }
  return 0;
}
