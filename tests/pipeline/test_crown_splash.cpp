// The shipped crown splash (data/scenes/crown_splash.json) through the real binary: simulated to
// 6 ms, when the crown's rim is a sheet one to two particles thick, and meshed with the scene's
// own reconstruction block. The rim must stay one piece with the pool: the largest component
// holds at least 90% of the surface above the pool, and what else there is are droplets (each
// under 20 particle volumes), not fragments of the sheet.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numeric>

#include <nlohmann/json.hpp>

#include "run_command.h"
#include "tait/cache/frame.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait {
namespace {

namespace fs = std::filesystem;

/// The frame meshed: 15 of 2500 fps = 6 ms after the drop touches.
constexpr int kFrame = 15;
/// Height above which the surface counts as the crown, m: the pool is 2 mm deep.
constexpr double kCrownHeight = 0.003;
/// Largest detached piece that counts as a droplet, in particle volumes.
constexpr double kDropletVolume = 20.0;
/// Least share of the crown's surface in the largest component.
constexpr double kRimShare = 0.90;

struct Pieces {
  std::size_t components = 0;
  double crown_share = 0.0;      ///< of the area above kCrownHeight, in the largest piece
  double largest_detached = 0.0; ///< volume of the biggest other piece, m^3
};

Pieces pieces(const reconstruct::TriangleMesh& mesh) {
  const std::size_t nv = mesh.positions.size();
  std::vector<std::size_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  std::vector<double> volume(nv, 0.0), crown_area(nv, 0.0);
  double crown_total = 0.0;
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    const std::size_t root = find(t[0]);
    volume[root] += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0])) /
                    6.0;
    if ((a[1] + b[1] + c[1]) / 3.0 > kCrownHeight) {
      const double area = 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      crown_area[root] += area;
      crown_total += area;
    }
  }
  Pieces p;
  std::size_t largest = 0;
  for (std::size_t i = 0; i < nv; ++i)
    if (find(i) == i && volume[i] != 0.0) {
      ++p.components;
      if (std::abs(volume[i]) > std::abs(volume[largest]) || find(largest) != largest) largest = i;
    }
  for (std::size_t i = 0; i < nv; ++i)
    if (find(i) == i && i != largest) p.largest_detached = std::max(p.largest_detached, volume[i]);
  p.crown_share = crown_total > 0.0 ? crown_area[largest] / crown_total : 0.0;
  return p;
}

TEST(CrownSplash, TheRimSheetStaysOnePiece) {
  const fs::path dir = fs::path(TAIT_BINARY_DIR) / "tests" / "crown_splash";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string scene = std::string(TAIT_SOURCE_DIR) + "/data/scenes/crown_splash.json";
  const auto sim = test::run_tait("simulate '" + scene + "' -o '" + (dir / "run").string() +
                                      "' --frames " + std::to_string(kFrame + 1) + " --quiet",
                                  dir.string());
  ASSERT_EQ(sim.status, 0) << sim.err;
  const cache::ParticleFrame frame =
      cache::read_frame((dir / "run" / "cache" / cache::frame_file_name(kFrame)).string());
  std::ifstream in(scene);
  const nlohmann::json doc = nlohmann::json::parse(in);
  const reconstruct::MeshingSettings shipped =
      reconstruct::parse_meshing_settings(doc.at("reconstruction").dump(), scene);
  const double particle = std::pow(frame.meta.particle_spacing, 3);

  const reconstruct::SurfaceResult r = reconstruct::reconstruct_surface(frame, shipped.surface);
  const Pieces p = pieces(r.mesh);
  std::cout << "[crown splash frame " << kFrame << ", the scene's settings] components "
            << p.components << ", crown surface in the largest " << p.crown_share
            << ", biggest detached piece " << p.largest_detached / particle
            << " particle volumes, refinement " << r.refinement << " (band " << r.thinnest_band
            << " spacings), " << r.metrics.triangles << " triangles, " << r.seconds.total << " s\n";
  EXPECT_TRUE(r.metrics.closed);
  EXPECT_TRUE(r.metrics.manifold);
  EXPECT_GE(p.crown_share, kRimShare);
  EXPECT_LT(p.largest_detached, kDropletVolume * particle);

  // The same frame without the refinement, as figures.
  reconstruct::ReconstructionSettings off = shipped.surface;
  off.thin_features = reconstruct::ThinFeatures::off;
  const reconstruct::SurfaceResult o = reconstruct::reconstruct_surface(frame, off);
  const Pieces q = pieces(o.mesh);
  std::cout << "[crown splash frame " << kFrame << ", thin_features off] components "
            << q.components << ", crown surface in the largest " << q.crown_share << ", "
            << o.seconds.total << " s\n";
}

} // namespace
} // namespace tait
