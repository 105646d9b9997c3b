// Surface smoothness from neighbouring face normals (no CGAL needed).
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "tait/numbers.h"
#include "tait/reconstruct/compare.h"

namespace tait::reconstruct {
namespace {

using Vec3 = std::array<double, 3>;

Vec3 face_normal(const TriangleMesh& mesh, const std::array<std::uint32_t, 3>& t, double& area) {
  const auto &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
  const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
  Vec3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  const double length = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  area = 0.5 * length;
  if (length > 0)
    for (double& x : n)
      x /= length;
  return n;
}

} // namespace

Smoothness surface_smoothness(const TriangleMesh& mesh) {
  // Faces around each undirected edge, keyed by (smaller, larger) vertex index.
  std::unordered_map<std::uint64_t, std::array<std::int64_t, 3>> edges; // two faces + count
  edges.reserve(mesh.triangles.size() * 2);
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const std::uint64_t a = t[k], b = t[(k + 1) % 3];
      const std::uint64_t key = (std::min(a, b) << 32) | std::max(a, b);
      auto& entry = edges.try_emplace(key, std::array<std::int64_t, 3>{-1, -1, 0}).first->second;
      if (entry[2] < 2) entry[entry[2]] = static_cast<std::int64_t>(f);
      ++entry[2];
    }
  }
  std::vector<Vec3> normals(mesh.triangles.size()), centroids(mesh.triangles.size());
  std::vector<bool> usable(mesh.triangles.size());
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    double area = 0;
    normals[f] = face_normal(mesh, mesh.triangles[f], area);
    usable[f] = area > 0;
    const auto& t = mesh.triangles[f];
    for (int d = 0; d < 3; ++d)
      centroids[f][d] =
          (mesh.positions[t[0]][d] + mesh.positions[t[1]][d] + mesh.positions[t[2]][d]) / 3.0;
  }
  // Sum in a fixed order (sorted edge keys) so the figures do not depend on hash-map order.
  std::vector<std::uint64_t> keys;
  keys.reserve(edges.size());
  for (const auto& [key, entry] : edges)
    if (entry[2] == 2) keys.push_back(key);
  std::sort(keys.begin(), keys.end());
  double angle_squares = 0, rate_squares = 0;
  std::size_t used = 0;
  for (std::uint64_t key : keys) {
    const auto& entry = edges.at(key);
    const auto f = static_cast<std::size_t>(entry[0]), g = static_cast<std::size_t>(entry[1]);
    if (!usable[f] || !usable[g]) continue;
    const double cosine = std::clamp(normals[f][0] * normals[g][0] + normals[f][1] * normals[g][1] +
                                         normals[f][2] * normals[g][2],
                                     -1.0, 1.0);
    const double angle = std::acos(cosine);
    const Vec3 d{centroids[f][0] - centroids[g][0], centroids[f][1] - centroids[g][1],
                 centroids[f][2] - centroids[g][2]};
    const double distance = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    angle_squares += angle * angle;
    if (distance > 0) rate_squares += (angle / distance) * (angle / distance);
    ++used;
  }
  Smoothness s;
  s.interior_edges = used;
  if (used > 0) {
    s.dihedral_rms_degrees = std::sqrt(angle_squares / used) * kDegreesPerRadian;
    s.normal_change_per_metre = std::sqrt(rate_squares / used);
  }
  return s;
}

} // namespace tait::reconstruct
