/// @brief The boundary particles' pressure force on the fluid (walls and mesh colliders): Akinci
/// et al. 2012 eq. 10, a_i -= sum_b psi_b p_i/rho_i^2 grad W_ib, the fluid particle's own
/// pressure acting on the wall. Its sum is the wall half of the pressure gradient: PressureTerm
/// adds it to the fluid half before applying both, so this term has no finish of its own.
/// Full mirroring of the density-weighted pair term (twice this) was measured unstable at rest:
/// the hydrostatic tank test never settles (KE stays at 40% of its peak, densities -10%).
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct BoundaryPressureTerm : TermDefaults {
  static constexpr Effect effect = Effect::walls;
  static constexpr unsigned needs =
      effect_bit(Effect::pressure) | effect_bit(Effect::walls) | kPressureForceBit;
  static constexpr bool boundary_pairs = true;
  using Sums = LaneSums3<Real>;

  BoundaryPressureTerm(const SolverCore<Real>&, const K&) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void boundary_lane(Sums& s, int l, Lane<Real> p, const K& kernels,
                                            const Particle<Real>&,
                                            const BoundaryView<Real>& b) const {
    const Real w = b.psi[p.j] * kernels.gradient_factor(p.r2, p.r);
    const Real t = p.in ? w : Real(0);
    s.x.lane[l] += t * p.dx, s.y.lane[l] += t * p.dy, s.z.lane[l] += t * p.dz;
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums&, const All&, Accel<Real>&,
                                     const Particle<Real>&) const {}
};

} // namespace tait::sim
