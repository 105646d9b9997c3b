// Mesh colliders (issue 8): a static wall or obstacle read from any mesh file assimp reads, placed
// in the world, checked (closed, manifold, outward), sampled into boundary particles on its
// surface (Akinci et al. 2012), with an exact inside test for fluid sampling and a narrow-band
// signed distance field for the solver's per-step "no particle inside the solid" guarantee.
//
// CGAL, assimp and OpenVDB stay in this target's .cpp files; this header needs only the standard
// library. Units SI (m), Y-up world.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tait::colliders {

/// Where a unit-sized mesh file goes in the world: p_world = T + R * (scale * p_file), with
/// R = Rz * Ry * Rx (rotate about the fixed x axis first, then y, then z). The scale is uniform
/// (one number, not per axis): a uniform scale keeps the mesh's orientation and its distances
/// proportional, so no normal or distance-field correction is needed.
struct ColliderPlacement {
  std::array<double, 3> translation{};      ///< m
  std::array<double, 3> rotation_degrees{}; ///< about x, then y, then z (fixed axes), degrees
  double scale = 1.0;                       ///< uniform, > 0 (dimensionless, file unit -> m)
};

/// A placed collider mesh: welded vertices in world coordinates and its triangles, with what the
/// checks found. Orientation: a closed mesh is reoriented to bound a volume (CGAL
/// orient_to_bound_a_volume: each connected component outward, a nested one inward; a
/// self-intersecting mesh is only flipped as a whole if its volume is negative), and a change is
/// reported in `warnings`; so `outward` holds for every closed manifold mesh returned.
struct ColliderMesh {
  std::string source;                                  ///< the file it was read from
  std::vector<std::array<double, 3>> vertices;         ///< m, world, placed
  std::vector<std::array<std::uint32_t, 3>> triangles; ///< indices into vertices, CCW outside
  bool closed = false;   ///< no border edge (every edge shared by exactly two triangles)
  bool manifold = false; ///< edge- and vertex-manifold as read (no vertex had to be split)
  bool outward = false;  ///< closed, consistently oriented, bounds a positive volume
  double area = 0.0;     ///< m^2
  double volume = 0.0;   ///< m^3, 0 if not closed
  std::array<double, 3> min{}, max{}; ///< bounding box, m
  std::vector<std::string> warnings;  ///< one line each, naming the file
};

/// Reads a mesh file (OBJ, STL, PLY, glTF/GLB, anything assimp 5.2 reads): all meshes of the
/// file with their node transforms, polygons fanned into triangles, vertices welded by exact
/// position, degenerate triangles dropped, then placed and checked with CGAL
/// (Polygon_mesh_processing). A mesh that is not closed, not manifold, self-intersecting or was
/// reoriented gets a warning line; it is still returned (an open obstacle is allowed).
/// Throws tait::InputError "FILE: cannot read mesh: <reason>" for an unreadable or empty file
/// or a bad placement (scale <= 0, non-finite numbers).
ColliderMesh load_collider(const std::string& path, const ColliderPlacement& placement);

/// Rejection radius of sample_surface as a fraction of the spacing: no two samples are closer.
inline constexpr double kSampleRejectionFraction = 0.7;
/// Candidate lattice step of sample_surface as a fraction of the spacing.
inline constexpr double kSampleCandidateFraction = 0.08;

/// Boundary particles on the mesh surface, evenly spaced at about `spacing` (m): each triangle
/// offers the points of a barycentric lattice of step <= kSampleCandidateFraction * spacing,
/// visited in a fixed hashed order (no RNG state: the same mesh gives the same samples on any
/// machine), and a candidate closer than kSampleRejectionFraction * spacing to an accepted one
/// (hash grid) is dropped (Poisson-disk rejection, maximal up to the lattice). Hence no two
/// samples are closer than 0.7 spacing, and every surface point is within
/// 0.7 + 0.08/sqrt(3) < 0.75 spacing of a sample (largest gap measured: 0.72 spacing on the
/// sphere, 0.71 on the box). About 1.4 * area / spacing^2 samples (measured 1.41 on the sphere,
/// 1.34 on the box): random-order rejection packs like random sequential adsorption.
/// Throws tait::InputError if spacing is not positive and finite.
std::vector<std::array<double, 3>> sample_surface(const ColliderMesh& mesh, double spacing);

/// Exact inside/outside and unsigned distance for a closed mesh (CGAL AABB tree and
/// Side_of_triangle_mesh), for rejecting fluid sample points inside solids. Const queries are
/// thread-safe (the tree and its distance accelerator are built in the constructor).
class SolidTest {
public:
  /// Throws tait::InputError naming mesh.source if the mesh is not closed or not manifold.
  explicit SolidTest(const ColliderMesh& mesh);
  ~SolidTest();
  SolidTest(SolidTest&&) noexcept;
  SolidTest& operator=(SolidTest&&) noexcept;
  SolidTest(const SolidTest&) = delete;
  SolidTest& operator=(const SolidTest&) = delete;

  /// True if p (m, world) is strictly inside the solid or on its surface.
  bool inside(const std::array<double, 3>& p) const;
  /// Unsigned distance from p to the surface, m.
  double distance(const std::array<double, 3>& p) const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A narrow-band signed distance field of a closed mesh (OpenVDB meshToSignedDistanceField on a
/// float grid of the caller's voxel size), sampled trilinearly. Negative inside, m. Beyond the
/// band it returns +band outside and -band inside (the band's half-width in metres, rounded up
/// to whole voxels). Const queries are thread-safe.
/// Accuracy measured (tests/colliders: sphere.obj at R = 0.2 m, voxel 0.01 m, band 0.04 m,
/// points within 3 voxels of the surface): within 0.091 voxel of the analytic sphere's signed
/// distance, which is the icosphere's own deficit (R - r_in = 0.091 voxel); within 0.050 voxel of
/// the exact distance to the mesh (CGAL); gradient within 3.6 degrees of the radial normal.
class SignedDistanceField {
public:
  /// voxel_size and band_half_width in m (band_half_width >= voxel_size). Throws
  /// tait::InputError naming mesh.source if the mesh is not closed or a size is not positive.
  SignedDistanceField(const ColliderMesh& mesh, double voxel_size, double band_half_width);
  ~SignedDistanceField();
  SignedDistanceField(SignedDistanceField&&) noexcept;
  SignedDistanceField& operator=(SignedDistanceField&&) noexcept;
  SignedDistanceField(const SignedDistanceField&) = delete;
  SignedDistanceField& operator=(const SignedDistanceField&) = delete;

  /// Signed distance at p (m, world), negative inside, clamped to +-band.
  double signed_distance(const std::array<double, 3>& p) const;
  /// Unit outward normal estimate at p (central differences of the field, one voxel apart);
  /// {0, 0, 0} where the field is flat (beyond the band).
  std::array<double, 3> gradient(const std::array<double, 3>& p) const;
  /// The band half-width actually used, m (a whole number of voxels).
  double band() const;
  double voxel_size() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace tait::colliders
