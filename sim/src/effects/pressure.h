/// @brief The symmetric pressure force between fluid particles, in the scene's form:
/// density-weighted a_i = -sum_j m (p_i/rho_i^2 + p_j/rho_j^2) grad W_ij (Monaghan 1992 eq. 3.3,
/// Becker & Teschner 2007 eq. 6), or the lecture's average f_i = -sum_j (p_i + p_j)/2 m/rho_j
/// grad W_ij (Mueller, Charypar & Gross 2003 eq. 10). The pressure term p/rho^2 (or p) comes
/// from the pressure solve (pressure_solver.h); the wall half of the force is
/// BoundaryPressureTerm's sum, added here before the two are applied.
#pragma once

#include "boundary_pressure.h"
#include "term.h"

namespace tait::sim {

template <typename Real, class K, PressureForm F> struct PressureTerm : TermDefaults {
  static constexpr Effect effect = Effect::pressure;
  static constexpr unsigned needs = effect_bit(Effect::pressure) | kPressureForceBit;
  static constexpr bool fluid_pairs = true;
  static constexpr bool uses_gradient = true;
  using Sums = LaneSums3<Real>;

  Real m; ///< particle mass, kg

  PressureTerm(const SolverCore<Real>& core, const K&) : m(Real(core.mass)) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void fluid_lane(Sums& s, int l, Lane<Real> p, Real g, const K&,
                                         const Particle<Real>& pi, const FluidView<Real>& f) const {
    Real t;
    if constexpr (F == PressureForm::density_weighted)
      t = (pi.pterm + f.pterm[p.j]) * g;
    else
      t = (pi.pterm + f.pterm[p.j]) * f.inv_rho[p.j] * g;
    t = p.in ? t : Real(0);
    s.x.lane[l] += t * p.dx, s.y.lane[l] += t * p.dy, s.z.lane[l] += t * p.dz;
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All& all, Accel<Real>& a,
                                     const Particle<Real>& pi) const {
    // The wall term carries the same factor as the fluid pair term of the form. The
    // density-weighted pair term is what the summation density's change implies
    // (p_i/rho_i^2 drho_i/dt summed = the work of the forces), so energy is conserved. The
    // average form's pair term is about half of that (sum_j V_j (p_i + p_j)/2 grad W ~ grad p / 2
    // in the interior): with a full wall term, fluid compressed by fluid and released by a wall
    // gains half the difference each time (measured in the 2-D dam break: kinetic energy above
    // the potential energy released by 8x the initial potential energy within 0.5 s). With the
    // half wall term the energy excess stays below 0.3% (deep slab) and 6% (4-layer slab) of
    // it; tests/sim.
    Real wx = 0, wy = 0, wz = 0;
    using Wall = BoundaryPressureTerm<Real, K>;
    if constexpr (All::template has<Wall>()) {
      const typename Wall::Sums& w = all.template get<Wall>();
      wx = w.x.sum(), wy = w.y.sum(), wz = w.z.sum();
    }
    const Real pb = F == PressureForm::density_weighted
                        ? pi.pterm
                        : Real(0.5) * pi.pterm * pi.inv_rho * pi.inv_rho;
    const Real pf = F == PressureForm::density_weighted ? m : Real(0.5) * m * pi.inv_rho;
    a.x -= fused_multiply_add(pf, s.x.sum(), pb * wx);
    a.y -= fused_multiply_add(pf, s.y.sum(), pb * wy);
    a.z -= fused_multiply_add(pf, s.z.sum(), pb * wz);
  }
};

} // namespace tait::sim
