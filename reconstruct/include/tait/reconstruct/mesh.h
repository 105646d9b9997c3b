// A triangle mesh with shared vertices, as the reconstruction produces it and the exporters and
// metrics consume it, plus the surface metrics every report carries.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace tait::reconstruct {

/// Indexed triangle mesh (vertices shared between faces, not a triangle soup). Positions are in
/// metres (world, Y-up); faces are wound counter-clockwise seen from outside (outward normals).
struct TriangleMesh {
  std::vector<std::array<double, 3>> positions;        ///< m
  std::vector<std::array<float, 3>> normals;           ///< unit, outward; empty or one per vertex
  std::vector<std::array<float, 3>> velocities;        ///< m/s; empty or one per vertex
  std::vector<std::array<std::uint32_t, 3>> triangles; ///< vertex indices, counter-clockwise

  std::size_t vertex_count() const { return positions.size(); }
  std::size_t triangle_count() const { return triangles.size(); }
};

/// Topology and geometry of a mesh, as reported in report.json and by `tait info`.
struct MeshMetrics {
  std::size_t vertices = 0;
  std::size_t triangles = 0;
  bool closed = false;   ///< every edge has exactly two incident faces (an empty mesh is closed)
  bool manifold = false; ///< edge- and vertex-manifold, consistently oriented
  std::size_t components = 0; ///< connected components (by shared vertices)
  double area = 0.0;          ///< m^2
  double volume = 0.0;        ///< enclosed (signed) volume, m^3; positive for outward faces
};

/// Computes the metrics of a mesh (linear time, no CGAL).
MeshMetrics compute_metrics(const TriangleMesh& mesh);

} // namespace tait::reconstruct
