// Comparing surfaces (for `tait compare` and the accuracy study): how smooth a mesh is, and how
// far apart two meshes are.
#pragma once

#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct {

/// Smoothness of a mesh, from the angles between the normals of faces that share an edge.
struct Smoothness {
  /// RMS dihedral angle between neighbouring faces, degrees (0 for a plane). Falls as a surface
  /// gets smoother but also as triangles get smaller; compare meshes at equal voxel size.
  double dihedral_rms_degrees = 0.0;
  /// RMS of (angle between neighbouring face normals) / (distance between their centroids),
  /// radians per metre: the normal's rate of turn, independent of triangle size (1/R on a
  /// sphere of radius R, larger where the surface is bumpy).
  double normal_change_per_metre = 0.0;
  std::size_t interior_edges = 0; ///< edges with exactly two faces that entered the RMS
};

/// Smoothness of `mesh` (faces that share an edge; boundary and non-manifold edges are skipped).
Smoothness surface_smoothness(const TriangleMesh& mesh);

/// Distances between two surfaces, m.
struct SurfaceDistances {
  double hausdorff = 0.0; ///< two-sided (symmetric) Hausdorff distance
  double mean = 0.0;      ///< mean of the two one-sided mean distances
  double a_to_b_max = 0.0, b_to_a_max = 0.0;
  double a_to_b_mean = 0.0, b_to_a_mean = 0.0;
};

/// Distances between `a` and `b`, sampling each at its vertices and face centroids and measuring
/// the exact distance to the other's triangles (CGAL AABB tree). Both meshes empty: zeros; one
/// empty: infinite.
SurfaceDistances surface_distances(const TriangleMesh& a, const TriangleMesh& b);

} // namespace tait::reconstruct
