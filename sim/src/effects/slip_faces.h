/// @brief The container faces that give no wall shear (container.slip): the symmetry planes of a
/// slab that stands for a 2-D flow. The law of the wall (wall_law.h) leaves out the boundary
/// particles that lie on such a face (edges included); the walls' pressure is unchanged. A
/// collider's boundary particle that happens to lie in such a face's plane is left out too.
/// wall_friction does not test it: in its lane loop the test cost 28% more instructions in the
/// walls + wall_friction compositions of sim_fingerprint, slip faces or not.
#pragma once

#include <cmath>

#include "term.h"

namespace tait::sim {

template <typename Real> struct SlipFaces {
  bool any = false;
  bool face[6] = {false, false, false, false, false, false}; ///< 2 axis + side
  Real max_plane[3] = {0, 0, 0}; ///< local coordinate of each axis's max face, m (min: 0)
  Real tolerance = 0;            ///< m: the wall lattice's points lie on the planes to rounding

  explicit SlipFaces(const SolverCore<Real>& core) : any(core.scene.any_face_slip()) {
    for (int f = 0; f < 6; ++f)
      face[f] = core.scene.slip_faces[f];
    for (int a = 0; a < 3; ++a)
      max_plane[a] = Real(core.extent[a]);
    // The walls' lattice points sit on the planes up to the rounding of i * step (and of the
    // float columns): a thousandth of a spacing is far above that and far below a spacing.
    tolerance = Real(1e-3 * core.scene.particle_spacing);
  }
  /// True when boundary particle j lies on a slip face. Branch-free (bitwise on the comparisons'
  /// masks, no short-circuit), so the boundary lane loop that calls it stays vectorised.
  [[gnu::always_inline]] bool holds(const BoundaryView<Real>& b, std::size_t j) const {
    const Real c[3] = {b.x[j], b.y[j], b.z[j]};
    bool on = false;
    for (int a = 0; a < 3; ++a)
      on = on | (face[2 * a] & (std::abs(c[a]) <= tolerance)) |
           (face[2 * a + 1] & (std::abs(c[a] - max_plane[a]) <= tolerance));
    return on;
  }
};

} // namespace tait::sim
