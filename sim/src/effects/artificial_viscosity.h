/// @brief Monaghan's artificial viscosity (Monaghan 1992 eq. 4.1 with beta = 0): for approaching
/// pairs Pi_ij = -alpha c h (v_ij . x_ij) / (rho_ij (r^2 + 0.01 h^2)), a_i -= sum_j m Pi_ij
/// grad W_ij, with rho_ij the mean density and c the pressure solver's sound speed (WCSPH's c_s,
/// 0 without pressure; with DFSPH, which has none, the flow speed material.max_speed). The CFL
/// limit it needs is Monaghan 1992's
/// dt <= lambda h / (c (1 + 0.6 alpha) + v_max).
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct ArtificialViscosityTerm : TermDefaults {
  static constexpr Effect effect = Effect::artificial_viscosity;
  static constexpr unsigned needs = effect_bit(Effect::artificial_viscosity);
  static constexpr bool fluid_pairs = true;
  static constexpr bool uses_gradient = true;
  using Sums = LaneSums3<Real>;

  Real m;         ///< particle mass, kg
  Real eps2;      ///< Monaghan 1992's regulariser 0.01 h^2, m^2: Pi_ij stays finite for close pairs
  Real alpha_c_h; ///< alpha c h, m^2/s

  ArtificialViscosityTerm(const SolverCore<Real>& core, const K&)
      : m(Real(core.mass)), eps2(Real(0.01 * core.h * core.h)),
        alpha_c_h(
            Real(core.scene.material.artificial_viscosity * core.viscosity_sound_speed * core.h)) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  [[gnu::always_inline]] void fluid_lane(Sums& s, int l, Lane<Real> p, Real g, const K&,
                                         const Particle<Real>& pi, const FluidView<Real>& f) const {
    const Real vr =
        (pi.vx - f.vx[p.j]) * p.dx + (pi.vy - f.vy[p.j]) * p.dy + (pi.vz - f.vz[p.j]) * p.dz;
    const Real pij = -alpha_c_h * vr * Real(2) / ((pi.rho + f.rho[p.j]) * (p.r2 + eps2));
    const Real t = (p.in && vr < Real(0) ? pij : Real(0)) * g;
    s.x.lane[l] += t * p.dx, s.y.lane[l] += t * p.dy, s.z.lane[l] += t * p.dz;
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums& s, const All&, Accel<Real>& a,
                                     const Particle<Real>&) const {
    a.x -= m * s.x.sum(), a.y -= m * s.y.sum(), a.z -= m * s.z.sum();
  }

  static double step_limit(const StepInputs& in) {
    const double c =
        in.viscosity_sound_speed * (1.0 + 0.6 * in.scene.material.artificial_viscosity);
    return c + in.max_speed > 0 ? in.time.cfl * in.h / (c + in.max_speed)
                                : std::numeric_limits<double>::infinity();
  }
};

} // namespace tait::sim
