// Thin sheets and filaments at any tilt and lattice offset (docs/reconstruction.md, "Thin
// features"): a one-particle sheet and a line of particles, which the colour field holds
// together, must come out as one closed, manifold, outward component with the default settings.
// The isotropic kernel's results on the same sets are printed as figures (it is expected to
// break them: its field barely reaches 1/2 on a sheet and never on a line).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "support.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

using test::add;
using test::empty_frame;

constexpr double kDx = 0.01; ///< spacing, m
constexpr int kSide = 40;    ///< particles along a sheet's side (the issue's 40 x 40 at 1 cm)
constexpr int kLine = 40;    ///< particles in the line
/// The sheet's area tolerance: twice its area N^2 dx^2 (both faces), within 10% (the issue's).
constexpr double kAreaTolerance = 0.10;

using Vec = std::array<double, 3>;

/// A kSide x kSide sheet one particle thick (x-z plane), rotated (cache::tilt_rotation: about z,
/// or a generic orientation for degrees < 0), shifted by `offset` spacings.
cache::ParticleFrame sheet(double degrees, const Vec& offset) {
  return cache::rotated_lattice(kDx, {kSide, 1, kSide}, degrees, offset);
}

/// A line of kLine particles along x, rotated and shifted as the sheet.
cache::ParticleFrame line(double degrees, const Vec& offset) {
  return cache::rotated_lattice(kDx, {kLine, 1, 1}, degrees, offset);
}

/// Lattice offsets (spacings) against the world-fixed voxel lattice, the aligned one included.
const Vec kOffsets[] = {{0.0, 0.0, 0.0}, {0.13, 0.37, 0.21}, {0.5, 0.5, 0.5}, {0.71, 0.29, 0.83}};

/// Fraction of vertices whose normal (from grad c) agrees with the faces around them. With a
/// positive enclosed volume (outward faces) this says the normals point outwards too; a thin
/// body has no centre to test against.
double normals_agreeing_with_faces(const TriangleMesh& mesh) {
  std::vector<Vec> face_sum(mesh.positions.size(), Vec{0.0, 0.0, 0.0});
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const Vec u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec n{u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    for (auto v : t)
      for (int k = 0; k < 3; ++k)
        face_sum[v][k] += n[k];
  }
  std::size_t agree = 0;
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    const auto& n = mesh.normals[v];
    agree += face_sum[v][0] * n[0] + face_sum[v][1] * n[1] + face_sum[v][2] * n[2] > 0.0;
  }
  return mesh.positions.empty() ? 0.0 : double(agree) / mesh.positions.size();
}

struct Tilt {
  double degrees; ///< about z; negative: a random orientation
  const char* name;
};

class ThinSheet : public ::testing::TestWithParam<Tilt> {};

TEST_P(ThinSheet, IsOneClosedOutwardComponentAtEveryOffset) {
  const double sheet_area = 2.0 * kSide * kSide * kDx * kDx;
  for (const Vec& offset : kOffsets) {
    const cache::ParticleFrame frame = sheet(GetParam().degrees, offset);
    const SurfaceResult r = reconstruct_surface(frame, ReconstructionSettings{});
    const MeshMetrics& m = r.metrics;
    const std::string what = std::string("sheet ") + GetParam().name + " offset (" +
                             std::to_string(offset[0]) + ", " + std::to_string(offset[1]) + ", " +
                             std::to_string(offset[2]) + ")";
    std::cout << "[" << what << "] aniso: components " << m.components << " closed " << m.closed
              << " manifold " << m.manifold << " area / 2A " << m.area / sheet_area
              << " thinnest band " << r.thinnest_band << " spacings, refinement " << r.refinement
              << ", " << r.seconds.total << " s\n";
    EXPECT_EQ(m.components, 1u) << what;
    EXPECT_TRUE(m.closed) << what;
    EXPECT_TRUE(m.manifold) << what;
    EXPECT_GT(m.volume, 0.0) << what << ": faces must wind outwards";
    EXPECT_GT(normals_agreeing_with_faces(r.mesh), 0.99) << what;
    EXPECT_NEAR(m.area / sheet_area, 1.0, kAreaTolerance) << what;

    ReconstructionSettings iso;
    iso.kernel = Kernel::iso;
    const SurfaceResult ri = reconstruct_surface(frame, iso);
    std::cout << "[" << what << "] iso (figures only): components " << ri.metrics.components
              << " volume / particle volume "
              << ri.metrics.volume / (frame.size() * kDx * kDx * kDx) << "\n";
  }
}

INSTANTIATE_TEST_SUITE_P(Tilts, ThinSheet,
                         ::testing::Values(Tilt{0.0, "0deg"}, Tilt{10.0, "10deg"},
                                           Tilt{30.0, "30deg"}, Tilt{45.0, "45deg"},
                                           Tilt{-1.0, "random"}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(ThinFeatures, WithoutRefinementTheGridCutsTheSheet) {
  // The mechanism the refinement removes: at the coarse default voxel the 45 degree sheet at
  // the aligned offsets falls apart (a beat between the tilted lattice and the voxel grid).
  ReconstructionSettings off;
  off.thin_features = ThinFeatures::off;
  std::size_t worst = 0;
  for (const Vec& offset : kOffsets)
    worst = std::max(worst, reconstruct_surface(sheet(45.0, offset), off).metrics.components);
  std::cout << "[45deg sheet, thin_features off] most components over the offsets: " << worst
            << "\n";
  EXPECT_GT(worst, 1u);
}

TEST(ThinFeatures, ALineOfParticlesIsOneClosedTube) {
  for (double degrees : {0.0, 30.0, 45.0, -1.0})
    for (const Vec& offset : kOffsets) {
      const SurfaceResult r = reconstruct_surface(line(degrees, offset), ReconstructionSettings{});
      const MeshMetrics& m = r.metrics;
      const std::string what = "line at " + std::to_string(degrees) + " deg";
      EXPECT_EQ(m.components, 1u) << what;
      EXPECT_TRUE(m.closed) << what;
      EXPECT_TRUE(m.manifold) << what;
      EXPECT_GT(m.volume, 0.0) << what;
      // A tube at least as long as the line: lateral area > 2 pi r L with r > 0.2 spacings.
      EXPECT_GT(m.area, 2.0 * kPi * 0.2 * kDx * (kLine - 1) * kDx) << what;
      ReconstructionSettings iso;
      iso.kernel = Kernel::iso;
      std::cout << "[" << what << "] aniso area " << m.area * 1e4 << " cm^2, band "
                << r.thinnest_band << " spacings, refinement " << r.refinement
                << "; iso components (figures only) "
                << reconstruct_surface(line(degrees, offset), iso).metrics.components << "\n";
    }
}

TEST(ThinFeatures, AThickBodyKeepsTheCoarseVoxel) {
  // No thin feature in a dense block: the measurement must not refine (the cost of thick
  // scenes stays what it was).
  const cache::ParticleFrame box = test::jittered_box(kDx, 16, 12, 16, 0.25, 11);
  const SurfaceResult r = reconstruct_surface(box, ReconstructionSettings{});
  EXPECT_EQ(r.refinement, 1);
  EXPECT_DOUBLE_EQ(r.voxel_size, effective_voxel_size(ReconstructionSettings{}) * kDx);
  EXPECT_EQ(r.metrics.components, 1u);
}

TEST(ThinFeatures, ASmallDropletIsNotASpeck) {
  // The speck clean-up removes only sampling specks: a compact droplet of 3 x 3 x 3 particles
  // stays.
  cache::ParticleFrame f = empty_frame(kDx);
  for (int i = 0; i < 27; ++i)
    add(f, {(i % 3) * kDx, ((i / 3) % 3) * kDx, (i / 9) * kDx});
  const SurfaceResult r = reconstruct_surface(f, ReconstructionSettings{});
  EXPECT_EQ(r.metrics.components, 1u);
  EXPECT_GT(r.metrics.volume, 5 * kDx * kDx * kDx);
}

} // namespace
} // namespace tait::reconstruct
