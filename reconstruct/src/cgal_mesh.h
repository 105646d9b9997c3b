// Mesh operations done with CGAL (target tait_reconstruct_cgal, the only place CGAL is compiled).
// They act on positions and triangles; the caller recomputes per-vertex attributes afterwards.
#pragma once

#include <cstddef>

#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct::cgal {

/// What cgal_repair changed.
struct RepairStats {
  std::size_t faces_before = 0;
  std::size_t faces_after = 0;
  std::size_t non_manifold_vertices_split = 0;
  bool degenerate_removed = true; ///< PMP::remove_degenerate_faces succeeded
};

/// Polygon-soup repair (duplicate points and faces), orientation kept, non-manifold vertices
/// split, degenerate (zero-area) faces removed by edge collapse and flips
/// (CGAL::Polygon_mesh_processing::repair_polygon_soup, remove_degenerate_faces).
RepairStats repair(TriangleMesh& mesh);

/// Tangential angle-and-area smoothing (PMP::angle_and_area_smoothing), `iterations` passes,
/// vertices kept on the original surface (projection onto it).
void smooth(TriangleMesh& mesh, int iterations);

/// Garland-Heckbert edge-collapse decimation to `ratio` of the triangles (0 < ratio <= 1); with
/// max_error > 0 (mesh units) no collapse moves a vertex farther than that from the input
/// surface (Bounded_distance_placement), collapsing continues
/// until the ratio or the bound stops it.
void decimate(TriangleMesh& mesh, double ratio, double max_error);

} // namespace tait::reconstruct::cgal
