/// @brief Gravity, the body force rho g: a_i += g (the scene's gravity vector, m/s^2). No pair
/// term; it finishes last, after every pair term has added into the acceleration. It is in every
/// force pass and tested per particle (a branch the predictor always gets right) rather than in
/// the compile-time effect set, which would double the passes compiled.
#pragma once

#include "term.h"

namespace tait::sim {

template <typename Real, class K> struct GravityTerm : TermDefaults {
  static constexpr Effect effect = Effect::gravity;
  static constexpr unsigned needs = 0;
  struct Sums {};

  bool on; ///< the effect is composed now
  Real gx, gy, gz;

  GravityTerm(const SolverCore<Real>& core, const K&)
      : on(core.has(Effect::gravity)), gx(core.gravity[0]), gy(core.gravity[1]),
        gz(core.gravity[2]) {}
  [[gnu::always_inline]] Sums start(const Particle<Real>&, const FluidView<Real>&) const {
    return {};
  }

  template <class All>
  [[gnu::always_inline]] void finish(const Sums&, const All&, Accel<Real>& a,
                                     const Particle<Real>&) const {
    if (on) a.x += gx, a.y += gy, a.z += gz;
  }
};

} // namespace tait::sim
