// Per-vertex attributes of the reconstructed mesh: outward normals from grad c and the
// kernel-weighted particle velocity, sampled trilinearly from the field; then the vertices move
// from local voxel units to world metres. Not a public header.
#pragma once

#include "field.h"
#include "particles.h"
#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct::detail {

/// Sets mesh.normals (and mesh.velocities when `with_velocity`) and moves the positions to
/// world metres (world = (local + anchor) * voxel).
void set_vertex_attributes(TriangleMesh& mesh, const Field& field, const Prepared& p,
                           bool with_velocity);

/// Writes the colour field as a FloatGrid "density" (fog volume, world transform) to `path`,
/// atomically.
void write_field_file(const std::string& path, Field& field, const Prepared& p);

} // namespace tait::reconstruct::detail
