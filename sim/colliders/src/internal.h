// Shared between the translation units of tait_colliders (not installed, not public).
#pragma once

#include "tait/colliders/collider.h"

namespace tait::colliders::detail {

/// Checks a placed triangle soup with CGAL: fills closed, manifold, outward, area, volume,
/// reorients a consistently orientable or inverted closed mesh, adds warnings. Replaces
/// vertices/triangles by those of the checked mesh.
void check_mesh(ColliderMesh& mesh);

} // namespace tait::colliders::detail
