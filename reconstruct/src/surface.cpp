// The isosurface and its clean-up (surface.h). Marching cubes is OpenVDB's volumeToMesh (dual
// contouring of the sign changes at c = 1/2, quads split into triangles along the shorter
// diagonal); the repair is CGAL's (cgal_mesh.h), used only when the mesh needs it.
#include "surface.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>

#include <openvdb/tools/VolumeToMesh.h>

#include "cgal_mesh.h"
#include "polygons.h"

namespace tait::reconstruct::detail {
namespace {

/// Faces with an area below this (voxel^2) count as degenerate and send the mesh to CGAL.
constexpr double kDegenerateArea = 1e-10;

/// Components enclosing less than this fraction of one particle's volume (spacing^3) are
/// sampling specks, not fluid: an isolated voxel inside the c >= 1/2 band where a thin edge
/// tapers to nothing. The smallest droplet the field can show holds about four particles (one
/// or two particles never reach c = 1/2: their kernels peak at 0.2 and 0.33), so a tenth of a
/// particle removes only specks.
constexpr double kSpeckVolume = 0.1;

/// Removes the components of `mesh` whose enclosed volume (local voxel units) is below
/// `min_volume`; returns how many were removed. Vertices keep their order.
std::size_t remove_specks(TriangleMesh& mesh, double min_volume) {
  const std::size_t nv = mesh.positions.size();
  std::vector<std::uint32_t> parent(nv);
  for (std::size_t i = 0; i < nv; ++i)
    parent[i] = static_cast<std::uint32_t>(i);
  auto find = [&](std::uint32_t x) {
    while (parent[x] != x)
      x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& t : mesh.triangles)
    for (int e = 0; e < 2; ++e) {
      const std::uint32_t a = find(t[e]), b = find(t[e + 1]);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  // Signed volume per component (divergence theorem, origin at the component's first vertex).
  std::vector<double> volume(nv, 0.0);
  for (const auto& t : mesh.triangles) {
    const std::uint32_t root = find(t[0]);
    const auto& o = mesh.positions[root];
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = mesh.positions[t[0]][k] - o[k];
      b[k] = mesh.positions[t[1]][k] - o[k];
      c[k] = mesh.positions[t[2]][k] - o[k];
    }
    volume[root] += (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0])) /
                    6.0;
  }
  // One rule for counting and removing: a component (a root with faces) enclosing less than
  // min_volume, a flat or degenerate one included.
  std::vector<std::uint8_t> has_faces(nv, 0);
  for (const auto& t : mesh.triangles)
    has_faces[find(t[0])] = 1;
  auto speck = [&](std::uint32_t root) { return std::abs(volume[root]) < min_volume; };
  std::size_t removed = 0;
  for (std::size_t i = 0; i < nv; ++i)
    removed += has_faces[i] && speck(static_cast<std::uint32_t>(i));
  if (removed == 0) return 0;
  std::vector<std::array<std::uint32_t, 3>> kept;
  kept.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles)
    if (!speck(find(t[0]))) kept.push_back(t);
  // Drop the vertices no kept face uses; the others keep their order.
  std::vector<std::uint8_t> used(nv, 0);
  for (const auto& t : kept)
    for (auto v : t)
      used[v] = 1;
  std::vector<std::uint32_t> remap(nv, 0);
  std::vector<std::array<double, 3>> positions;
  for (std::size_t i = 0; i < nv; ++i)
    if (used[i]) {
      remap[i] = static_cast<std::uint32_t>(positions.size());
      positions.push_back(mesh.positions[i]);
    }
  for (auto& t : kept)
    for (auto& v : t)
      v = remap[v];
  mesh.positions = std::move(positions);
  mesh.triangles = std::move(kept);
  return removed;
}

/// True when some face has a repeated index or (near) zero area (local voxel units).
bool has_degenerate_faces(const TriangleMesh& mesh) {
  for (const auto& t : mesh.triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return true;
    const auto& a = mesh.positions[t[0]];
    const auto& b = mesh.positions[t[1]];
    const auto& c = mesh.positions[t[2]];
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]};
    if (0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) < kDegenerateArea) return true;
  }
  return false;
}

} // namespace

TriangleMesh isosurface(const Field& field) {
  TriangleMesh mesh;
  std::vector<openvdb::Vec3s> points;
  std::vector<openvdb::Vec3I> tris;
  std::vector<openvdb::Vec4I> quads;
  openvdb::tools::volumeToMesh(*field.colour, points, tris, quads, kIsoValue, 0.0);
  mesh.positions.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    mesh.positions[i] = {points[i][0], points[i][1], points[i][2]};
  append_outward_triangles(points, quads, tris, mesh);
  return mesh;
}

MeshMetrics clean_up(TriangleMesh& mesh, const ReconstructionSettings& s, double voxel_spacings,
                     bool& have_metrics, std::vector<std::string>& warnings) {
  have_metrics = false;
  MeshMetrics metrics;
  if (s.cleanup && !mesh.triangles.empty()) {
    const double particle_volume = 1.0 / (voxel_spacings * voxel_spacings * voxel_spacings);
    const std::size_t specks = remove_specks(mesh, kSpeckVolume * particle_volume);
    if (specks > 0)
      warnings.push_back("clean-up: removed " + std::to_string(specks) +
                         " specks (components under a tenth of a particle's volume)");
  }
  if (s.cleanup && !mesh.triangles.empty()) {
    const MeshMetrics before = compute_metrics(mesh);
    metrics = before;
    have_metrics = true;
    if (!before.manifold || !before.closed || has_degenerate_faces(mesh)) {
      have_metrics = false;
      TriangleMesh original = mesh;
      const cgal::RepairStats stats = cgal::repair(mesh);
      const MeshMetrics after = compute_metrics(mesh);
      std::ostringstream note;
      if ((before.closed && !after.closed) || (before.manifold && !after.manifold)) {
        // Never trade a closed manifold surface for one without degenerate faces.
        mesh = std::move(original);
        note << "clean-up: CGAL repair would have opened the surface; kept it with its "
                "degenerate faces";
      } else {
        note << "clean-up: CGAL repair " << stats.faces_before << " -> " << stats.faces_after
             << " faces, " << stats.non_manifold_vertices_split << " non-manifold vertices split";
      }
      warnings.push_back(note.str());
    }
  }
  if (s.smoothing_iterations > 0) {
    cgal::smooth(mesh, s.smoothing_iterations);
    have_metrics = false;
  }
  if (s.decimation_ratio < 1.0 || s.decimation_error > 0.0) {
    cgal::decimate(mesh, s.decimation_ratio, s.decimation_error / voxel_spacings);
    have_metrics = false;
  }
  return metrics;
}

} // namespace tait::reconstruct::detail
