// Mesh export: binary PLY (with per-vertex velocity), OBJ, binary glTF 2.0 (.glb) and binary STL.
#pragma once

#include <string>

#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct {

/// Output formats. GLB is the default: Blender (and Houdini, three.js, the Khronos validator)
/// read its vertex normals, so the surface renders smooth with no fix-up, glTF is Y-up like
/// tait's world, and it is binary and compact. Blender 3.4 ignores PLY normals (renders faceted).
enum class MeshFormat { ply, obj, glb, stl };

/// The default output format (see MeshFormat).
inline constexpr MeshFormat kDefaultMeshFormat = MeshFormat::glb;

/// "ply" | "obj" | "glb" | "stl" -> format; throws tait::InputError for anything else.
MeshFormat parse_mesh_format(const std::string& name);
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
