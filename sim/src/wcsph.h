// WCSPH (Becker & Teschner 2007): no solve at all, the Tait equation of state
// p = k ((rho/rho0)^gamma - 1) (eq. 7) gives each particle's pressure from its density, with
// the stiffness k chosen for the scene's density error (docs/scene-format.md), and the fused
// force pass applies it. The step is kick-drift-kick leapfrog (integrate.h).
#pragma once

#include <cmath>
#include <memory>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "core.h"
#include "density.h"
#include "integrate.h"
#include "pressure_solver.h"
#include "step.h"

namespace tait::sim {

/// The Tait equation (Becker & Teschner 2007, eq. 7), evaluated in double.
class TaitEquation {
public:
  explicit TaitEquation(const Material& m)
      : rho0_(m.rest_density), k_(m.stiffness), gamma_(m.exponent),
        gamma_int_(std::abs(gamma_ - std::round(gamma_)) < 1e-12),
        clamp_(m.clamp_negative_pressure) {}

  /// p(rho), Pa; 0 instead of a negative (tensile) pressure when the scene clamps it.
  double operator()(double rho) const {
    const double ratio = rho / rho0_;
    double power;
    if (gamma_int_) {
      // Integer gamma (7 by default): exponentiation by squaring, exact and ~10x cheaper
      // than std::pow.
      int e = static_cast<int>(std::lround(gamma_));
      double base = ratio;
      power = 1.0;
      while (e > 0) {
        if (e & 1) power *= base;
        base *= base;
        e >>= 1;
      }
    } else {
      power = std::pow(ratio, gamma_);
    }
    double p = k_ * (power - 1.0);
    if (clamp_ && p < 0) p = 0;
    return p;
  }

private:
  double rho0_, k_, gamma_;
  bool gamma_int_, clamp_;
};

/// Weakly compressible SPH: the pressure term from the Tait equation, particle by particle.
/// Without the effect "pressure" the force pass applies no pressure and the CFL condition has
/// no sound speed, but the frames still carry the equation of state's pressure of the state.
template <typename Real> class WcsphSolver final : public PressureSolver<Real> {
public:
  explicit WcsphSolver(const Scene& scene)
      : tait_(scene.material),
        speed_of_sound_(scene.effects.has(Effect::pressure) ? scene.material.speed_of_sound : 0.0) {
  }
  const char* name() const override { return "wcsph"; }
  double signal_speed() const override { return speed_of_sound_; }
  double viscosity_sound_speed() const override { return speed_of_sound_; }
  bool pressure_in_force_pass() const override { return true; }
  std::size_t state_columns() const override { return 0; }
  const SolveReport& last_solve() const override { return report_; }
  void refresh(SolverCore<Real>& core) override { solve(core); }
  double step_pressure(const SolverCore<Real>& core, std::size_t i) const override {
    return core.pressure_of(i);
  }
  void density(SolverCore<Real>& core) override { density_stage(core); }

  /// v += a dt/2; x += v dt; sort; density, pressure and forces; v += a dt/2.
  void advance(SolverCore<Real>& core, double dt) override {
    kick_and_drift(core, Real(dt));
    after_drift(core, dt);
    evaluate_forces(core);
    kick(core, Real(0.5) * Real(dt)); // the final half kick
  }

  void solve(SolverCore<Real>& core) override {
    FluidParticles<Real>& f = core.fluid;
    const bool weighted = core.density_weighted();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, f.n, kGrain * 4),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t i = r.begin(); i != r.end(); ++i) {
                          const Real rho = f.rho[i];
                          const Real p = Real(tait_(double(rho)));
                          f.pterm[i] = weighted ? p / (rho * rho) : p;
                        }
                      });
  }

private:
  TaitEquation tait_;
  double speed_of_sound_;
  SolveReport report_;
};

} // namespace tait::sim
