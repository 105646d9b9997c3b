// Shared helpers for the cache tests: deterministic particle sets and scratch folders.
#pragma once

#include <filesystem>
#include <random>
#include <string>

#include <unistd.h>

#include "tait/cache/frame.h"

namespace tait::test {

/// A fresh empty folder under the build tree, removed at destruction.
class ScratchDir {
public:
  explicit ScratchDir(const std::string& name)
      : path_(std::filesystem::path(TAIT_BINARY_DIR) / "scratch" /
              (name + "." + std::to_string(getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  const std::filesystem::path& path() const { return path_; }

private:
  std::filesystem::path path_;
};

/// n particles scattered in a box of side ~ cbrt(n) spacings, ids shuffled, fixed seed.
inline cache::ParticleFrame random_frame(std::size_t n, double spacing = 0.01,
                                         cache::Vec3d offset = {0, 0, 0}) {
  std::mt19937_64 rng(12345);
  const double side = std::cbrt(static_cast<double>(std::max<std::size_t>(n, 1))) * spacing;
  std::uniform_real_distribution<double> pos(0.0, side);
  std::uniform_real_distribution<float> vel(-3.f, 3.f), rho(700.f, 1300.f), p(-100.f, 5000.f);
  cache::ParticleFrame frame;
  frame.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    frame.position[i] = {offset[0] + pos(rng), offset[1] + pos(rng), offset[2] + pos(rng)};
    frame.velocity[i] = {vel(rng), vel(rng), vel(rng)};
    frame.density[i] = rho(rng);
    frame.pressure[i] = p(rng);
    frame.id[i] = static_cast<std::int32_t>(i);
  }
  frame.meta.frame = 42;
  frame.meta.time = 1.75;
  frame.meta.particle_mass = 1000.0 * spacing * spacing * spacing;
  frame.meta.rest_density = 1000.0;
  frame.meta.particle_spacing = spacing;
  frame.meta.support_radius = 2.0 * spacing;
  frame.meta.kernel = "cubic_spline";
  frame.meta.scene_name = "test scene";
  frame.meta.scene_hash = "0123456789abcdef";
  return frame;
}

} // namespace tait::test
