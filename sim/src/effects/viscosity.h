/// @brief Viscosity mu laplacian(v) in the (v_j - v_i) form (the lecture; Mueller, Charypar &
/// Gross 2003 eq. 14): a_i += mu m / rho_i sum_j (v_j - v_i) L(r_ij) / rho_j, with the kernel
/// set's Laplacian weight L (kernels.h). Adds the viscous time-step limit
/// dt <= viscous_factor h^2 rho0 / mu (Monaghan 1992; Morris et al. 1997 eq. 23).
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct ViscosityTerm : TermDefaults {
  static constexpr Effect effect = Effect::viscosity;
  static constexpr unsigned needs = effect_bit(Effect::viscosity);
  static constexpr bool fluid_pairs = true;
  using Sums = LaneSums3<Real>;

  Real mu, m; ///< dynamic viscosity, Pa s; particle mass, kg

  ViscosityTerm(const SolverCore<Real>& core, const K&)
      : mu(Real(core.scene.material.viscosity)), m(Real(core.mass)) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void fluid_lane(Sums& s, int l, Lane<Real> p, Real, const K& kernels,
                                         const Particle<Real>& pi, const FluidView<Real>& f) const {
    const Real lap = kernels.laplacian(p.r2, p.r) * f.inv_rho[p.j];
    const Real t = p.in ? lap : Real(0);
    s.x.lane[l] += (f.vx[p.j] - pi.vx) * t, s.y.lane[l] += (f.vy[p.j] - pi.vy) * t,
        s.z.lane[l] += (f.vz[p.j] - pi.vz) * t;
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>& pi) const {
    // a = f / rho_i, f = mu sum_j m_j/rho_j (v_j - v_i) L_ij.
    const Real factor = mu * m * pi.inv_rho;
    a.x += factor * s.x.sum(), a.y += factor * s.y.sum(), a.z += factor * s.z.sum();
  }

  static double step_limit(const StepInputs& in) {
    return in.time.viscous_factor * in.h * in.h * in.rho0 / in.scene.material.viscosity;
  }
};

} // namespace tait::sim
