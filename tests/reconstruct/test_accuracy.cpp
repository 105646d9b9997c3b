// Accuracy on shapes with known answers: a lattice sphere (volume, radial error, topology,
// orientation) for both kernels and both volume choices, a jittered box's flat top, a sheet.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "support.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

using test::equivalent_radius;
using test::lattice_sphere;

/// Sphere radius of the issue: 12 spacings.
constexpr double kSphereRadius = 12.0;
/// An off-lattice centre, so the particle lattice and the voxel lattice are not aligned.
constexpr std::array<double, 3> kCentre{0.31, -0.17, 0.23};

struct SphereCase {
  std::string kernel;
  std::string volume;
};

class ReconstructSphere : public ::testing::TestWithParam<SphereCase> {};

TEST_P(ReconstructSphere, VolumeRadiusTopologyOrientation) {
  const double dx = 0.02;
  const std::array<double, 3> centre{kCentre[0] * dx * 10, kCentre[1] * dx * 10,
                                     kCentre[2] * dx * 10};
  cache::ParticleFrame frame = lattice_sphere(dx, kSphereRadius, centre);
  // "summation": no cached density, so the reconstruction sums the kernel itself and the
  // free-surface deficiency shows (as it would with a solver's summation density).
  if (GetParam().volume == "summation") frame.density.clear();
  ReconstructionSettings s;
  s.kernel = parse_kernel(GetParam().kernel);
  s.volume = parse_volume(GetParam().volume);
  const SurfaceResult r = reconstruct_surface(frame, s);
  const double particle_volume = frame.size() * dx * dx * dx; // N m / rho0
  const double volume_error = r.metrics.volume / particle_volume - 1.0;
  const double radius = equivalent_radius(frame.size()) * dx;
  const double rms = test::rms_radial_error(r.mesh, centre, radius) / dx;
  std::cout << "[sphere " << to_string(s.kernel) << " " << to_string(s.volume) << "] particles "
            << frame.size() << " vertices " << r.metrics.vertices << " volume error "
            << volume_error * 100 << " % rms radial " << rms << " spacings closed "
            << r.metrics.closed << " manifold " << r.metrics.manifold << " components "
            << r.metrics.components << " outward normals "
            << test::outward_normal_fraction(r.mesh, centre) << " outward faces "
            << test::outward_face_fraction(r.mesh, centre) << " seconds " << r.seconds.total
            << "\n";
  RecordProperty("volume_error_percent", std::to_string(volume_error * 100));
  RecordProperty("rms_radial_spacings", std::to_string(rms));
  EXPECT_TRUE(r.metrics.closed);
  EXPECT_TRUE(r.metrics.manifold);
  EXPECT_EQ(r.metrics.components, 1u);
  EXPECT_GT(r.metrics.volume, 0.0);
  EXPECT_EQ(test::outward_face_fraction(r.mesh, centre), 1.0);
  EXPECT_EQ(test::outward_normal_fraction(r.mesh, centre), 1.0);
  if (s.volume == ParticleVolume::rest) {
    EXPECT_LT(std::abs(volume_error), 0.02);
    EXPECT_LT(rms, 0.15);
  } else {
    // The deficient surface densities inflate the surface: more volume than the rest choice.
    ReconstructionSettings rest = s;
    rest.volume = ParticleVolume::rest;
    EXPECT_GT(r.metrics.volume, reconstruct_surface(frame, rest).metrics.volume);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, ReconstructSphere,
                         ::testing::Values(SphereCase{"iso", "rest"}, SphereCase{"aniso", "rest"},
                                           SphereCase{"iso", "summation"},
                                           SphereCase{"aniso", "summation"}),
                         [](const auto& info) {
                           return info.param.kernel + "_" + info.param.volume;
                         });

} // namespace
} // namespace tait::reconstruct

namespace tait::reconstruct {
namespace {

/// RMS deviation (m) of the vertices on the top face of a box from their mean height, taking
/// only vertices above y_min and at least `margin` from the side walls; also returns the mean.
std::pair<double, double> top_face_rms(const TriangleMesh& mesh, double y_min, double x_lo,
                                       double x_hi, double z_lo, double z_hi) {
  double sum = 0.0, sum2 = 0.0;
  std::size_t n = 0;
  for (const auto& p : mesh.positions)
    if (p[1] > y_min && p[0] > x_lo && p[0] < x_hi && p[2] > z_lo && p[2] < z_hi) {
      sum += p[1];
      ++n;
    }
  const double mean = n ? sum / n : 0.0;
  for (const auto& p : mesh.positions)
    if (p[1] > y_min && p[0] > x_lo && p[0] < x_hi && p[2] > z_lo && p[2] < z_hi)
      sum2 += (p[1] - mean) * (p[1] - mean);
  return {n ? std::sqrt(sum2 / n) : 0.0, mean};
}

TEST(ReconstructBox, AnisotropicTopIsFlatter) {
  const double dx = 0.02;
  const int nx = 24, ny = 16, nz = 24;
  const cache::ParticleFrame frame = test::jittered_box(dx, nx, ny, nz, 0.25, 7);
  double rms[2], mean[2];
  const char* kernels[2] = {"iso", "aniso"};
  for (int k = 0; k < 2; ++k) {
    ReconstructionSettings s;
    s.kernel = parse_kernel(kernels[k]);
    const SurfaceResult r = reconstruct_surface(frame, s);
    EXPECT_TRUE(r.metrics.closed) << kernels[k];
    EXPECT_TRUE(r.metrics.manifold) << kernels[k];
    EXPECT_EQ(r.metrics.components, 1u) << kernels[k];
    // The top face, 5 spacings in from every side wall (away from the rounded edges).
    const auto [d, m] =
        top_face_rms(r.mesh, (ny - 4) * dx, 5 * dx, (nx - 5) * dx, 5 * dx, (nz - 5) * dx);
    rms[k] = d / dx;
    mean[k] = m / dx - ny;
    std::cout << "[box " << kernels[k] << "] top-face RMS height deviation " << rms[k]
              << " spacings, mean height " << mean[k] << " spacings from the particle top\n";
  }
  std::cout << "[box] flatness ratio aniso/iso " << rms[1] / rms[0] << "\n";
  RecordProperty("flatness_ratio", std::to_string(rms[1] / rms[0]));
  EXPECT_LE(rms[1], 0.5 * rms[0]);
}

TEST(ReconstructSheet, AnisotropicSheetIsOneClosedSurface) {
  // One layer of particles, 40 x 40 spacings, in the x-z plane.
  const double dx = 0.02;
  cache::ParticleFrame frame = test::empty_frame(dx);
  for (int i = 0; i < 40; ++i)
    for (int k = 0; k < 40; ++k)
      test::add(frame, {(i + 0.3) * dx, 0.17 * dx, (k + 0.2) * dx});
  for (const char* kernel : {"iso", "aniso"}) {
    ReconstructionSettings s;
    s.kernel = parse_kernel(kernel);
    const SurfaceResult r = reconstruct_surface(frame, s);
    const MeshMetrics& m = r.metrics;
    // Euler characteristic V - E + F (E = 3F/2 for a closed triangle mesh): 2 per sphere-like
    // component; a hole through the sheet lowers it by 2.
    const long euler = static_cast<long>(m.vertices) - static_cast<long>(3 * m.triangles / 2) +
                       static_cast<long>(m.triangles);
    std::cout << "[sheet " << kernel << "] vertices " << m.vertices << " triangles " << m.triangles
              << " closed " << m.closed << " manifold " << m.manifold << " components "
              << m.components << " euler " << euler << " volume "
              << m.volume / (frame.size() * dx * dx * dx) << " x particle volume\n";
    if (std::string(kernel) == "aniso") {
      EXPECT_TRUE(m.closed);
      EXPECT_TRUE(m.manifold);
      EXPECT_EQ(m.components, 1u);
      EXPECT_EQ(euler, 2); // one closed sheet, no holes
    }
  }
}

} // namespace
} // namespace tait::reconstruct

namespace tait::reconstruct {
namespace {

TEST(ReconstructCgal, SmoothingAndDecimationKeepAClosedManifoldSphere) {
  const double dx = 0.02;
  const std::array<double, 3> c{0.0062, -0.0034, 0.0046};
  const cache::ParticleFrame frame = lattice_sphere(dx, 10.0, c);
  ReconstructionSettings s;
  const SurfaceResult base = reconstruct_surface(frame, s);
  s.smoothing_iterations = 3;
  s.decimation_ratio = 0.5;
  const SurfaceResult r = reconstruct_surface(frame, s);
  std::cout << "[cgal] triangles " << base.metrics.triangles << " -> " << r.metrics.triangles
            << ", volume " << base.metrics.volume << " -> " << r.metrics.volume << "\n";
  EXPECT_TRUE(r.metrics.closed);
  EXPECT_TRUE(r.metrics.manifold);
  EXPECT_EQ(r.metrics.components, 1u);
  EXPECT_LE(r.metrics.triangles, base.metrics.triangles * 0.55);
  EXPECT_NEAR(r.metrics.volume, base.metrics.volume, 0.01 * base.metrics.volume);
  EXPECT_EQ(r.mesh.normals.size(), r.mesh.positions.size());
  EXPECT_EQ(test::outward_normal_fraction(r.mesh, c), 1.0);

  // Error-bounded decimation: fewer triangles, no vertex moved off the surface by more than the
  // bound (checked against the sphere fit of the undecimated mesh: its RMS plus the bound).
  ReconstructionSettings e;
  e.decimation_error = 0.1; // spacings
  const SurfaceResult d = reconstruct_surface(frame, e);
  const double radius = test::equivalent_radius(frame.size()) * dx;
  std::cout << "[cgal] error-bounded: triangles " << base.metrics.triangles << " -> "
            << d.metrics.triangles << ", rms radial "
            << test::rms_radial_error(d.mesh, c, radius) / dx << " (undecimated "
            << test::rms_radial_error(base.mesh, c, radius) / dx << ")\n";
  EXPECT_TRUE(d.metrics.closed && d.metrics.manifold);
  EXPECT_LT(d.metrics.triangles, base.metrics.triangles);
  EXPECT_LT(test::rms_radial_error(d.mesh, c, radius),
            test::rms_radial_error(base.mesh, c, radius) + 0.1 * dx);
}

} // namespace
} // namespace tait::reconstruct
