/// @brief Wall friction: the fluid's viscous term against the boundary particles at rest,
/// a_i += mu_w / rho_i sum_b V_b (0 - v_i) L_ib with V_b = psi_b / rho0 (Akinci et al. 2012
/// treat the boundary as fluid of volume V_b; the Laplacian weight L is the fluid's). It is the
/// same diffusion as the viscosity with mu_w, so the same viscous time-step limit applies.
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct WallFrictionTerm : TermDefaults {
  static constexpr Effect effect = Effect::wall_friction;
  static constexpr unsigned needs = effect_bit(Effect::wall_friction);
  static constexpr bool boundary_pairs = true;
  using Sums = LaneSums<Real>;

  Real mu_wall, inv_rho0; ///< Pa s; m^3/kg

  WallFrictionTerm(const SolverCore<Real>& core, const K&)
      : mu_wall(Real(core.scene.material.wall_friction)), inv_rho0(Real(1.0 / core.rho0)) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void boundary_lane(Sums& s, int l, Lane<Real> p, const K& kernels,
                                            const Particle<Real>&,
                                            const BoundaryView<Real>& b) const {
    const Real w = b.psi[p.j] * kernels.laplacian(p.r2, p.r);
    s.lane[l] += p.in ? w : Real(0);
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>& pi) const {
    const Real f = mu_wall * inv_rho0 * pi.inv_rho * s.sum();
    a.x -= f * pi.vx, a.y -= f * pi.vy, a.z -= f * pi.vz;
  }

  static double step_limit(const StepInputs& in) {
    return in.time.viscous_factor * in.h * in.h * in.rho0 / in.scene.material.wall_friction;
  }
};

} // namespace tait::sim
