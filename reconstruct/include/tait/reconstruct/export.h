// Mesh export: binary PLY (with per-vertex velocity), OBJ, binary glTF 2.0 (.glb) and binary STL.
#pragma once

#include <string>

#include "tait/reconstruct/mesh.h"
#include "tait/reconstruct/settings.h"

namespace tait::reconstruct {

/// File extension without the dot ("ply", "obj", "glb", "stl").
std::string mesh_format_extension(MeshFormat format);

/// Writes the mesh atomically (temporary file, then rename). PLY is binary little-endian with
/// x y z, nx ny nz and vx vy vz (when present) per vertex. GLB is binary glTF 2.0 written by
/// tait (assimp's exporter is slow and cannot write custom attributes): POSITION, NORMAL and the
/// application-specific attribute _VELOCITY (m/s, when present), UNSIGNED_INT indices. OBJ
/// carries normals, STL face normals only (the format has no vertex sharing or attributes); both
/// go through assimp (exporter ids "objnomtl", "stlb"). Throws tait::RunError when the file
/// cannot be written, tait::InputError for a mesh with non-finite values.
void export_mesh(const std::string& path, const TriangleMesh& mesh, MeshFormat format);

} // namespace tait::reconstruct
