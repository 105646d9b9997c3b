// Degenerate input gives finite, valid output (an empty mesh with a warning is valid), never NaN.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "support.h"
#include "tait/errors.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

void expect_valid(const SurfaceResult& r, const std::string& what) {
  for (const auto& p : r.mesh.positions)
    for (double x : p)
      ASSERT_TRUE(std::isfinite(x)) << what;
  for (const auto& n : r.mesh.normals)
    for (float x : n)
      ASSERT_TRUE(std::isfinite(x)) << what;
  for (const auto& v : r.mesh.velocities)
    for (float x : v)
      ASSERT_TRUE(std::isfinite(x)) << what;
  EXPECT_EQ(r.mesh.normals.size(), r.mesh.positions.size()) << what;
  EXPECT_TRUE(r.metrics.closed) << what;
  EXPECT_TRUE(r.metrics.manifold) << what;
  EXPECT_TRUE(std::isfinite(r.metrics.area) && std::isfinite(r.metrics.volume)) << what;
  if (r.mesh.triangles.empty()) {
    EXPECT_FALSE(r.warnings.empty()) << what << ": empty, no warning";
  }
}

cache::ParticleFrame line(int n) {
  cache::ParticleFrame f = test::empty_frame(0.01);
  for (int i = 0; i < n; ++i)
    test::add(f, {0.3 + i * 0.01, 0.2, -0.1});
  return f;
}

class ReconstructDegenerate : public ::testing::TestWithParam<std::string> {};

TEST_P(ReconstructDegenerate, FiniteValidOutput) {
  const std::string kernel = GetParam();
  ReconstructionSettings s;
  s.kernel = parse_kernel(kernel);
  const std::vector<std::pair<std::string, cache::ParticleFrame>> cases = [] {
    std::vector<std::pair<std::string, cache::ParticleFrame>> c;
    c.emplace_back("zero particles", test::empty_frame(0.01));
    c.emplace_back("one particle", line(1));
    c.emplace_back("two particles", line(2));
    c.emplace_back("line of 40", line(40));
    cache::ParticleFrame coincident = test::empty_frame(0.01);
    for (int i = 0; i < 50; ++i)
      test::add(coincident, {1.0, 2.0, 3.0});
    c.emplace_back("50 coincident", coincident);
    cache::ParticleFrame plane = test::empty_frame(0.01);
    for (int i = 0; i < 12; ++i)
      for (int k = 0; k < 12; ++k)
        test::add(plane, {i * 0.01, 0.0, k * 0.01});
    c.emplace_back("12x12 plane", plane);
    cache::ParticleFrame far = test::lattice_sphere(0.01, 4.0, {1.0e4, 0.0, -1.0e4});
    c.emplace_back("10 km away", far);
    return c;
  }();
  for (const auto& [name, frame] : cases) {
    const SurfaceResult r = reconstruct_surface(frame, s);
    std::cout << "[" << kernel << " " << name << "] particles " << frame.size() << " triangles "
              << r.metrics.triangles << " components " << r.metrics.components
              << (r.warnings.empty() ? "" : " warning: " + r.warnings.front()) << "\n";
    expect_valid(r, kernel + " " + name);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, ReconstructDegenerate, ::testing::Values("iso", "aniso"));

TEST(ReconstructBadInput, NonFinitePositionIsAnInputError) {
  cache::ParticleFrame f = line(3);
  f.position[1][2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(reconstruct_surface(f, ReconstructionSettings{}), InputError);
}

TEST(ReconstructBadInput, MissingSpacingIsAnInputError) {
  cache::ParticleFrame f = line(3);
  f.meta.particle_spacing = 0.0;
  EXPECT_THROW(reconstruct_surface(f, ReconstructionSettings{}), InputError);
  ReconstructionSettings s;
  s.particle_spacing = 0.01; // given explicitly: fine
  EXPECT_NO_THROW(reconstruct_surface(f, s));
}

TEST(ReconstructBadInput, UnknownSettingsAreInputErrors) {
  ReconstructionSettings s;
  EXPECT_THROW(parse_kernel("gaussian"), InputError);
  EXPECT_THROW(parse_volume("mass"), InputError);
  s.kernel = static_cast<Kernel>(7); // an enum value outside the table
  EXPECT_THROW(validate_settings(s), InputError);
  s = {};
  s.voxel_size = -1.0;
  EXPECT_THROW(validate_settings(s), InputError);
  s = {};
  s.decimation_ratio = 1.5;
  EXPECT_THROW(validate_settings(s), InputError);
}

} // namespace
} // namespace tait::reconstruct
