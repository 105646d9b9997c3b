// The OpenVDB baseline surfacer on a lattice sphere: closed, outward, about the right size.
#include <gtest/gtest.h>

#include <cmath>

#include "tait/cache/lattice.h"
#include "tait/numbers.h"
#include "tait/reconstruct/openvdb_surfacer.h"

namespace tait::reconstruct {
namespace {

using cache::lattice_sphere;

TEST(OpenVdbSurfacer, LatticeSphereIsClosedOutwardAndNearTheParticleVolume) {
  const double dx = 0.01, radius = 12.0;
  const std::array<double, 3> centre{0.3, 0.2, -0.1};
  const auto frame = lattice_sphere(dx, radius, centre);
  const SurfaceResult result = reconstruct_openvdb_surfacer(frame, {});
  ASSERT_GT(result.mesh.triangle_count(), 1000u);
  EXPECT_TRUE(result.metrics.closed);
  EXPECT_EQ(result.metrics.components, 1u);
  const double particle_volume = frame.size() * dx * dx * dx;
  EXPECT_GT(result.metrics.volume, 0.0) << "faces wound inwards";
  // Bounds of a union of spheres of radius r: it holds every particle's cell except the corners
  // r does not reach (volume at least the particles'), and no point lies farther than r beyond
  // the outermost particle centre.
  double outermost = 0.0;
  for (const auto& p : frame.position)
    outermost =
        std::max(outermost, std::hypot(p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]));
  const double r = OpenVdbSurfacerSettings{}.radius * dx;
  const double ball = 4.0 / 3.0 * tait::kPi * std::pow(outermost + r, 3);
  EXPECT_GT(result.metrics.volume, particle_volume);
  EXPECT_LT(result.metrics.volume, ball);
  // Gradient normals agree with the faces around each vertex (area-weighted face normals).
  const auto& mesh = result.mesh;
  std::vector<std::array<double, 3>> face_sum(mesh.vertex_count(), {0, 0, 0});
  for (const auto& t : mesh.triangles) {
    const auto &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                         u[0] * w[1] - u[1] * w[0]};
    for (auto v : t)
      for (int k = 0; k < 3; ++k)
        face_sum[v][k] += n[k];
  }
  std::size_t disagree = 0;
  double outward = 0.0;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const auto& p = mesh.positions[v];
    const auto& n = mesh.normals[v];
    const double d[3] = {p[0] - centre[0], p[1] - centre[1], p[2] - centre[2]};
    const double distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    EXPECT_LE(distance, outermost + r + 1e-9);
    outward += (n[0] * d[0] + n[1] * d[1] + n[2] * d[2]) / distance;
    // Vertices only on zero-area triangles (coincident points volumeToMesh emits) have no face
    // normal to agree with.
    const bool on_faces = face_sum[v][0] != 0 || face_sum[v][1] != 0 || face_sum[v][2] != 0;
    disagree +=
        on_faces && n[0] * face_sum[v][0] + n[1] * face_sum[v][1] + n[2] * face_sum[v][2] <= 0;
  }
  EXPECT_EQ(disagree, 0u);
  // On a sphere the normals point away from the centre; the bumps of the union tilt them (the
  // mean cosine measured is about 0.88), but never on average towards the inside.
  EXPECT_GT(outward / mesh.vertex_count(), 0.5);
}

TEST(OpenVdbSurfacer, EmptyFrameAndMissingSpacing) {
  cache::ParticleFrame empty;
  empty.meta.particle_spacing = 0.01;
  const SurfaceResult result = reconstruct_openvdb_surfacer(empty, {});
  EXPECT_EQ(result.mesh.triangle_count(), 0u);
  EXPECT_FALSE(result.warnings.empty());
  empty.meta.particle_spacing = 0.0;
  EXPECT_THROW(reconstruct_openvdb_surfacer(empty, {}), InputError);
}

} // namespace
} // namespace tait::reconstruct
