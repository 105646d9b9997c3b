/// @brief Wall friction: the fluid's viscous term against the boundary particles,
/// a_i += mu_w / rho_i sum_b V_b (v_b - v_i) L_ib with V_b = psi_b / rho0 (Akinci et al. 2012
/// treat the boundary as fluid of volume V_b; the Laplacian weight L is the fluid's; v_b is 0 but
/// on a moving collider). It is the same diffusion as the viscosity with mu_w, so the same
/// viscous time-step limit applies.
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct WallFrictionTerm : TermDefaults {
  static constexpr Effect effect = Effect::wall_friction;
  static constexpr unsigned needs = effect_bit(Effect::wall_friction);
  static constexpr bool boundary_pairs = true;
  /// sum_b psi_b L_ib, and sum_b psi_b L_ib v_b (the wall's own motion).
  struct Sums {
    LaneSums<Real> weight;
    LaneSums3<Real> moving;
  };

  Real mu_wall, inv_rho0; ///< Pa s; m^3/kg

  WallFrictionTerm(const SolverCore<Real>& core, const K&)
      : mu_wall(Real(core.scene.material.wall_friction)), inv_rho0(Real(1.0 / core.rho0)) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void boundary_lane(Sums& s, int l, Lane<Real> p, const K& kernels,
                                            const Particle<Real>&,
                                            const BoundaryView<Real>& b) const {
    const Real w = p.in ? b.psi[p.j] * kernels.laplacian(p.r2, p.r) : Real(0);
    s.weight.lane[l] += w;
    // Lanes past the candidates read whatever follows the columns: select, never multiply by 0.
    s.moving.x.lane[l] += p.in ? w * b.vx[p.j] : Real(0);
    s.moving.y.lane[l] += p.in ? w * b.vy[p.j] : Real(0);
    s.moving.z.lane[l] += p.in ? w * b.vz[p.j] : Real(0);
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>& pi) const {
    const Real c = mu_wall * inv_rho0 * pi.inv_rho, f = c * s.weight.sum();
    a.x -= f * pi.vx, a.y -= f * pi.vy, a.z -= f * pi.vz;
    // + c sum_b psi_b L v_b: exactly 0 at walls at rest, so a static scene's result is unchanged.
    a.x += c * s.moving.x.sum(), a.y += c * s.moving.y.sum(), a.z += c * s.moving.z.sum();
  }

  static double step_limit(const StepInputs& in) {
    return in.time.viscous_factor * in.h * in.h * in.rho0 / in.scene.material.wall_friction;
  }
};

} // namespace tait::sim
