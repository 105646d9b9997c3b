// volumeToMesh's quads and triangles as outward (counter-clockwise seen from outside) triangles.
#pragma once

#include <vector>

#include <openvdb/openvdb.h>

#include "tait/reconstruct/mesh.h"

namespace tait::reconstruct::detail {

/// Appends `quads` and `tris` (indices into `points`) to mesh.triangles. OpenVDB winds its
/// polygons clockwise seen from outside, for tait's colour field and for a level set alike (the
/// signed-volume tests of both check it), so the order is reversed; each quad is split along its
/// shorter diagonal, which avoids slivers.
inline void append_outward_triangles(const std::vector<openvdb::Vec3s>& points,
                                     const std::vector<openvdb::Vec4I>& quads,
                                     const std::vector<openvdb::Vec3I>& tris, TriangleMesh& mesh) {
  mesh.triangles.reserve(mesh.triangles.size() + quads.size() * 2 + tris.size());
  for (const auto& q : quads) {
    if ((points[q[0]] - points[q[2]]).lengthSqr() <= (points[q[1]] - points[q[3]]).lengthSqr()) {
      mesh.triangles.push_back({q[0], q[2], q[1]});
      mesh.triangles.push_back({q[0], q[3], q[2]});
    } else {
      mesh.triangles.push_back({q[0], q[3], q[1]});
      mesh.triangles.push_back({q[1], q[3], q[2]});
    }
  }
  for (const auto& t : tris)
    mesh.triangles.push_back({t[0], t[2], t[1]});
}

} // namespace tait::reconstruct::detail
