// What a mesh file holds, for `tait info`: read with assimp, vertices welded by position, then
// the same metrics as the reconstruction reports.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace tait::reconstruct {

/// Summary of one mesh file (all meshes of the file merged).
struct MeshSummary {
  std::size_t vertices = 0; ///< distinct vertex positions (STL's triangle soup is welded)
  std::size_t triangles = 0;
  bool closed = false;
  bool manifold = false;
  std::size_t components = 0;
  double area = 0.0;   ///< file units squared (tait writes metres)
  double volume = 0.0; ///< enclosed signed volume, file units cubed
  std::array<double, 3> bounds_min{0.0, 0.0, 0.0};
  std::array<double, 3> bounds_max{0.0, 0.0, 0.0};
  bool has_normals = false;
  /// Per-vertex attributes the file carries besides position, e.g. "normal", "velocity",
  /// "color", "texcoord".
  std::vector<std::string> vertex_attributes;
};

/// Reads a mesh file (PLY, OBJ, glTF/GLB, STL, anything assimp reads) and summarises it.
/// Throws tait::InputError naming the file when it is missing or unreadable.
MeshSummary summarize_mesh_file(const std::string& path);

} // namespace tait::reconstruct
