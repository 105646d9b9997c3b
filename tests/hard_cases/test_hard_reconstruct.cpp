// Hard cases for reconstruction (issue 7): thin sheets, a filament, a splash of droplets, clusters
// too small for anisotropy, coincident particles, a frame 10 km from the origin and an empty
// frame. With both kernels, every result must be finite (no NaN vertex, normal or velocity),
// closed and manifold, or an empty mesh with a warning.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "support.h"
#include "tait/numbers.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

using test::add;
using test::empty_frame;

constexpr double kDx = 0.01; // particle spacing of every case, m

struct Outcome {
  SurfaceResult result;
  std::string what;
};

Outcome run(const cache::ParticleFrame& frame, const std::string& kernel, const std::string& name) {
  ReconstructionSettings s;
  s.kernel = parse_kernel(kernel);
  Outcome o{reconstruct_surface(frame, s), kernel + " " + name};
  const SurfaceResult& r = o.result;
  std::cout << "[" << o.what << "] particles " << frame.size() << ", vertices "
            << r.metrics.vertices << ", triangles " << r.metrics.triangles << ", components "
            << r.metrics.components << ", closed " << r.metrics.closed << ", manifold "
            << r.metrics.manifold << ", volume " << r.metrics.volume
            << (r.warnings.empty() ? "" : ", warning: " + r.warnings.front()) << "\n";
  return o;
}

// The contract of every hard case.
void expect_valid(const Outcome& o) {
  const SurfaceResult& r = o.result;
  const std::string& what = o.what;
  for (const auto& p : r.mesh.positions)
    for (double x : p)
      ASSERT_TRUE(std::isfinite(x)) << what << ": non-finite vertex";
  for (const auto& n : r.mesh.normals)
    for (float x : n)
      ASSERT_TRUE(std::isfinite(x)) << what << ": non-finite normal";
  for (const auto& v : r.mesh.velocities)
    for (float x : v)
      ASSERT_TRUE(std::isfinite(x)) << what << ": non-finite velocity";
  for (const auto& t : r.mesh.triangles)
    for (std::uint32_t i : t)
      ASSERT_LT(i, r.mesh.positions.size()) << what << ": face index out of range";
  EXPECT_EQ(r.mesh.normals.size(), r.mesh.positions.size()) << what;
  EXPECT_TRUE(std::isfinite(r.metrics.area) && std::isfinite(r.metrics.volume)) << what;
  EXPECT_GE(r.metrics.volume, 0.0) << what << ": inside out";
  if (r.mesh.triangles.empty()) {
    EXPECT_FALSE(r.warnings.empty()) << what << ": empty mesh without a warning";
  } else {
    EXPECT_TRUE(r.metrics.closed) << what << ": not closed";
    EXPECT_TRUE(r.metrics.manifold) << what << ": not manifold";
  }
}

class HardReconstruct : public ::testing::TestWithParam<std::string> {};

TEST_P(HardReconstruct, ThinSheets) {
  // One layer and two layers of a 24 x 24 lattice sheet, and a one-layer sheet tilted 30
  // degrees (not aligned with the voxel lattice).
  for (int layers : {1, 2}) {
    cache::ParticleFrame f = empty_frame(kDx);
    for (int i = 0; i < 24; ++i)
      for (int k = 0; k < 24; ++k)
        for (int j = 0; j < layers; ++j)
          add(f, {i * kDx, j * kDx, k * kDx});
    const Outcome o = run(f, GetParam(), std::to_string(layers) + "-layer sheet");
    expect_valid(o);
    EXPECT_GT(o.result.metrics.triangles, 0u) << o.what << ": a sheet of fluid vanished";
  }
  cache::ParticleFrame tilted = empty_frame(kDx);
  const double c = std::cos(tait::kPi / 6), s = std::sin(tait::kPi / 6);
  for (int i = 0; i < 24; ++i)
    for (int k = 0; k < 24; ++k)
      add(tilted, {i * kDx * c, i * kDx * s, k * kDx});
  expect_valid(run(tilted, GetParam(), "tilted sheet"));
}

TEST_P(HardReconstruct, SingleFilament) {
  // A straight line of 60 particles and a helix of 80 (curved, one spacing apart).
  cache::ParticleFrame line = empty_frame(kDx);
  for (int i = 0; i < 60; ++i)
    add(line, {i * kDx, 0.0, 0.0});
  expect_valid(run(line, GetParam(), "straight filament"));
  cache::ParticleFrame helix = empty_frame(kDx);
  const double radius = 4 * kDx, pitch = 0.5 * kDx, step = kDx / radius; // arc length ~ dx
  for (int i = 0; i < 80; ++i)
    add(helix, {radius * std::cos(i * step), pitch * i * step, radius * std::sin(i * step)});
  expect_valid(run(helix, GetParam(), "helical filament"));
}

TEST_P(HardReconstruct, SplashOfIsolatedDroplets) {
  // 40 droplets of 1 to 4 particles, at least 6 spacings from each other (kernels never
  // overlap), flying in random directions: every droplet is its own component or vanishes.
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> size(1, 4);
  std::uniform_real_distribution<float> speed(-3.f, 3.f);
  cache::ParticleFrame f = empty_frame(kDx);
  for (int d = 0; d < 40; ++d) {
    const double x = (d % 8) * 6 * kDx, y = ((d / 8) % 5) * 6 * kDx, z = (d % 3) * 0.5 * kDx;
    const std::array<float, 3> v{speed(rng), speed(rng), speed(rng)};
    const int n = size(rng);
    for (int p = 0; p < n; ++p)
      add(f, {x + (p & 1) * kDx, y + ((p >> 1) & 1) * kDx, z}, v);
  }
  const Outcome o = run(f, GetParam(), "splash");
  expect_valid(o);
  EXPECT_LE(o.result.metrics.components, 40u) << o.what;
}

TEST_P(HardReconstruct, ClustersBelowNEps) {
  // Clusters of 1 to N_eps particles packed at one spacing, 10 spacings apart: each particle
  // has fewer neighbours than N_eps, so the anisotropic kernel must fall back to its isotropic
  // k_n kernel without a singular covariance. Then clusters of 5 to 20 (anisotropic kernels of
  // rank-deficient covariances: lines and planes of a few particles) must be valid too.
  const ReconstructionSettings defaults;
  auto clusters = [](const std::vector<int>& sizes) {
    cache::ParticleFrame f = empty_frame(kDx);
    int cluster = 0;
    for (int n : sizes) {
      const double x0 = cluster++ * 10 * kDx;
      for (int p = 0; p < n; ++p)
        add(f, {x0 + (p % 3) * kDx, ((p / 3) % 3) * kDx, (p / 9) * kDx});
    }
    return f;
  };
  std::vector<int> below;
  for (int n = 1; n <= defaults.n_eps; ++n)
    below.push_back(n);
  const Outcome o = run(clusters(below), GetParam(), "clusters below N_eps");
  expect_valid(o);
  if (GetParam() == "aniso") {
    EXPECT_EQ(o.result.anisotropic_particles, 0u) << o.what;
  }
  const Outcome small = run(clusters({5, 8, 12, 20}), GetParam(), "small clusters");
  expect_valid(small);
}

TEST_P(HardReconstruct, CoincidentParticles) {
  // 100 particles at one point, and a sphere of radius 4 spacings with every particle doubled
  // (a covariance of zero spread, and duplicate kernel centres).
  cache::ParticleFrame point = empty_frame(kDx);
  for (int i = 0; i < 100; ++i)
    add(point, {0.25, 0.5, -0.125});
  expect_valid(run(point, GetParam(), "100 coincident"));

  const cache::ParticleFrame sphere = test::lattice_sphere(kDx, 4.0, {0.0, 0.0, 0.0});
  cache::ParticleFrame doubled = empty_frame(kDx);
  for (std::size_t i = 0; i < sphere.size(); ++i)
    for (int copy = 0; copy < 2; ++copy)
      add(doubled, sphere.position[i], sphere.velocity[i]);
  const Outcome o = run(doubled, GetParam(), "doubled sphere");
  expect_valid(o);
  EXPECT_GT(o.result.metrics.triangles, 0u) << o.what;
}

TEST_P(HardReconstruct, TenKilometresFromTheOrigin) {
  // The same sphere near the origin and 10 km away along x and -z must give the same surface up
  // to the translation. The colour-field lattice is fixed in world space (voxel centres at
  // integer multiples of the voxel size), so the near sphere is placed at the same sub-voxel
  // phase as the far one: the far one is the near one moved by a whole number of voxels.
  // Positions are doubles: at 1e4 m they resolve 1e4 * 2.2e-16 = 2e-12 m, so the stated
  // tolerance is 1e-6 of the volume and area, and 1e-6 spacings in the RMS radial error.
  ReconstructionSettings settings;
  settings.kernel = parse_kernel(GetParam());
  const double voxel = effective_voxel_size(settings) * kDx;
  const std::array<double, 3> far{1.0e4, 0.0, -1.0e4};
  std::array<double, 3> near{};
  for (int a = 0; a < 3; ++a)
    near[a] = far[a] - voxel * std::round(far[a] / voxel);
  const cache::ParticleFrame near_frame = test::lattice_sphere(kDx, 5.0, near);
  const cache::ParticleFrame far_frame = test::lattice_sphere(kDx, 5.0, far);
  const Outcome a = run(near_frame, GetParam(), "sphere near the origin");
  const Outcome b = run(far_frame, GetParam(), "sphere 10 km away");
  expect_valid(a);
  expect_valid(b);
  ASSERT_GT(a.result.metrics.triangles, 0u);
  EXPECT_EQ(b.result.metrics.components, 1u) << b.what;
  EXPECT_EQ(b.result.metrics.triangles, a.result.metrics.triangles) << b.what;
  EXPECT_NEAR(b.result.metrics.volume, a.result.metrics.volume, 1e-6 * a.result.metrics.volume);
  EXPECT_NEAR(b.result.metrics.area, a.result.metrics.area, 1e-6 * a.result.metrics.area);
  const double r_near = test::rms_radial_error(a.result.mesh, near, 5.0 * kDx);
  const double r_far = test::rms_radial_error(b.result.mesh, far, 5.0 * kDx);
  EXPECT_NEAR(r_far, r_near, 1e-6 * kDx) << "RMS radial error near " << r_near << " far " << r_far;
}

TEST_P(HardReconstruct, ZeroParticles) {
  const Outcome o = run(empty_frame(kDx), GetParam(), "zero particles");
  expect_valid(o);
  EXPECT_EQ(o.result.metrics.triangles, 0u);
  EXPECT_FALSE(o.result.warnings.empty());
}

INSTANTIATE_TEST_SUITE_P(Kernels, HardReconstruct, ::testing::Values("iso", "aniso"));

} // namespace
} // namespace tait::reconstruct
