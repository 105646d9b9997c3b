// Surface comparison metrics against analytic answers: concentric spheres are their radial gap
// apart; a sphere's normals turn at 1/R per metre; a plane has no dihedral angle.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "tait/reconstruct/compare.h"

namespace tait::reconstruct {
namespace {

// Icosphere: an icosahedron subdivided `levels` times, projected onto the sphere (near-uniform
// triangles, closed, outward winding).
TriangleMesh icosphere(double radius, int levels, std::array<double, 3> centre = {0, 0, 0}) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<std::array<double, 3>> p = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                          {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                          {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<std::uint32_t, 3>> f = {
      {0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
      {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
      {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> midpoint;
    auto mid = [&](std::uint32_t a, std::uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      p.push_back({(p[a][0] + p[b][0]) / 2, (p[a][1] + p[b][1]) / 2, (p[a][2] + p[b][2]) / 2});
      return midpoint[key] = static_cast<std::uint32_t>(p.size() - 1);
    };
    std::vector<std::array<std::uint32_t, 3>> next;
    for (const auto& tri : f) {
      const auto a = mid(tri[0], tri[1]), b = mid(tri[1], tri[2]), c = mid(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = next;
  }
  TriangleMesh mesh;
  for (auto& q : p) {
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    mesh.positions.push_back({centre[0] + radius * q[0] / n, centre[1] + radius * q[1] / n,
                              centre[2] + radius * q[2] / n});
  }
  mesh.triangles = f;
  return mesh;
}

TEST(Compare, ConcentricSpheresAreTheirGapApart) {
  const TriangleMesh inner = icosphere(1.0, 5), outer = icosphere(1.1, 5);
  const SurfaceDistances d = surface_distances(inner, outer);
  // Vertices lie on the true spheres; flat facets sit inside by at most R(1 - cos(edge/2R)),
  // about 2e-4 at level 5: the gap is 0.1 within 1e-3.
  EXPECT_NEAR(d.hausdorff, 0.1, 1e-3);
  EXPECT_NEAR(d.mean, 0.1, 1e-3);
  EXPECT_NEAR(d.a_to_b_max, d.b_to_a_max, 2e-3);
  const SurfaceDistances same = surface_distances(inner, inner);
  EXPECT_LT(same.hausdorff, 1e-9);
}

TEST(Compare, ShiftedSphereHausdorffIsTheShift) {
  const TriangleMesh a = icosphere(1.0, 5), b = icosphere(1.0, 5, {0.05, 0, 0});
  const SurfaceDistances d = surface_distances(a, b);
  EXPECT_NEAR(d.hausdorff, 0.05, 1e-3);
  EXPECT_LT(d.mean, 0.05); // most points move less than the shift along the normal
  EXPECT_GT(d.mean, 0.02);
}

TEST(Compare, EmptyMeshes) {
  const TriangleMesh empty, sphere = icosphere(1.0, 2);
  EXPECT_EQ(surface_distances(empty, empty).hausdorff, 0.0);
  EXPECT_TRUE(std::isinf(surface_distances(empty, sphere).hausdorff));
}

TEST(Compare, SphereNormalsTurnAtOneOverRadius) {
  for (double radius : {0.5, 2.0}) {
    const Smoothness s = surface_smoothness(icosphere(radius, 4));
    EXPECT_NEAR(s.normal_change_per_metre, 1.0 / radius, 0.05 / radius) << radius;
    EXPECT_GT(s.dihedral_rms_degrees, 0.0);
    EXPECT_EQ(s.interior_edges, 20u * 256u * 3u / 2u); // every edge of a closed mesh
  }
}

TEST(Compare, PlaneHasNoDihedralAngleAndBumpsRaiseIt) {
  TriangleMesh plane;
  const int n = 20;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      plane.positions.push_back({i * 0.1, 0.0, j * 0.1});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const auto a = static_cast<std::uint32_t>(j * (n + 1) + i);
      plane.triangles.push_back({a, a + n + 1, a + 1});
      plane.triangles.push_back({a + 1, a + n + 1, a + n + 2});
    }
  EXPECT_LT(surface_smoothness(plane).dihedral_rms_degrees, 1e-6);
  TriangleMesh bumpy = plane;
  for (std::size_t v = 0; v < bumpy.positions.size(); ++v)
    bumpy.positions[v][1] = 0.01 * std::sin(13.0 * v);
  EXPECT_GT(surface_smoothness(bumpy).dihedral_rms_degrees, 1.0);
  EXPECT_GT(surface_smoothness(bumpy).normal_change_per_metre,
            10 * surface_smoothness(plane).normal_change_per_metre + 1.0);
}

} // namespace
} // namespace tait::reconstruct
