// The pressure-solve stage of a step, behind a small interface: between the density pass and
// the force pass it turns the densities into the pressure term the pressure force applies
// (FluidParticles::pterm). Its first implementation is the weakly compressible one (wcsph.h,
// the Tait equation); an incompressible solver is a second implementation of this interface.
#pragma once

#include <memory>

#include "core.h"

namespace tait::sim {

/// The pressure solve. One instance per solver, chosen from the scene.
template <typename Real> class PressureSolver {
public:
  virtual ~PressureSolver() = default;
  /// The method's name ("wcsph").
  virtual const char* name() const = 0;
  /// The signal speed of the CFL condition dt <= lambda h / (c + v_max), m/s (WCSPH: the
  /// speed of sound of its equation of state).
  virtual double signal_speed() const = 0;
  /// Fills core.fluid.pterm for every fluid particle from the density pass's core.fluid.rho.
  virtual void solve(SolverCore<Real>& core) = 0;
};

/// The pressure solver the scene asks for (WCSPH, wcsph.h).
template <typename Real> std::unique_ptr<PressureSolver<Real>> make_pressure_solver(const Scene&);

} // namespace tait::sim
