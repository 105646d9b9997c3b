// The pressure solve behind a small interface. It owns the part of a step that depends on how
// pressure is found: WCSPH (wcsph.h) takes it from the Tait equation between the density pass
// and the force pass and integrates with kick-drift-kick; DFSPH (dfsph.h) solves for it, once to
// keep the density constant before the particles move and once to make the velocity field
// divergence-free after. Both are built from the stages of step.h.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>

#include "core.h"

namespace tait::sim {

/// What the last step's solves did (zeros for WCSPH, which does not iterate).
struct SolveReport {
  std::uint64_t density_iterations = 0;    ///< constant-density solve: velocity corrections
  std::uint64_t divergence_iterations = 0; ///< divergence-free solve: velocity corrections
  double density_error = 0;     ///< mean predicted compression the density solve ended with
  double density_error_max = 0; ///< its largest predicted compression
  double divergence_error =
      0; ///< mean compression rate x dt / rho0 the divergence solve ended with
  bool density_capped = false; ///< the density solve stopped at its cap above its tolerance
  bool divergence_capped = false;
};

/// The pressure solve. One instance per solver, chosen from the scene.
template <typename Real> class PressureSolver {
public:
  virtual ~PressureSolver() = default;
  /// The method's name ("wcsph", "dfsph").
  virtual const char* name() const = 0;
  /// The signal speed of the CFL condition dt <= lambda h / (c + v_max), m/s (WCSPH: the
  /// speed of sound of its equation of state; DFSPH: 0, the flow speed alone).
  virtual double signal_speed() const = 0;
  /// The sound speed c of the artificial viscosity's alpha c h, m/s.
  virtual double viscosity_sound_speed() const = 0;
  /// Whether the fused force pass applies the pressure force (WCSPH) or the solver itself does.
  virtual bool pressure_in_force_pass() const = 0;
  /// Per-particle columns the solver keeps from step to step (FluidParticles::solver_state:
  /// sorted, emitted, removed and checkpointed with the particles).
  virtual std::size_t state_columns() const = 0;
  /// The density stage of the current (sorted) state: rho and 1/rho (WCSPH: density_stage over
  /// the cell grid; DFSPH: builds its neighbour lists of the new positions and sums over them).
  virtual void density(SolverCore<Real>& core) = 0;
  /// The stage after the density pass: fills core.fluid.pterm (WCSPH: the Tait equation; DFSPH:
  /// the factors alpha and, once a step has been taken, the divergence-free solve).
  virtual void solve(SolverCore<Real>& core) = 0;
  /// After a restore: what solve() derives from the state (WCSPH: the pressure; DFSPH: the
  /// factors and the frames' pressure), without changing the state.
  virtual void refresh(SolverCore<Real>& core) = 0;
  /// The start of an interval the frames' pressure covers (Solver::advance_to): DFSPH reports
  /// the mean pressure over the steps since, WCSPH the pressure of the state.
  virtual void begin_interval(SolverCore<Real>&) {}
  /// The pressure of fluid particle i in the last step, Pa (what a pressure probe averages over
  /// its sample's steps): WCSPH's from the Tait equation of its density, DFSPH's from both
  /// solves' kappa of that step.
  virtual double step_pressure(const SolverCore<Real>& core, std::size_t i) const = 0;
  /// One step of dt seconds (the caller advances the time and checks the result).
  virtual void advance(SolverCore<Real>& core, double dt) = 0;
  /// What the last step's solves did.
  virtual const SolveReport& last_solve() const = 0;
  /// Memory the solver holds beside the particles' columns (DFSPH: its neighbour lists), bytes.
  virtual std::size_t bytes() const { return 0; }
  /// The largest next step the method's own accuracy allows, s (infinity: no bound of its own).
  virtual double step_limit() const { return std::numeric_limits<double>::infinity(); }
};

/// The pressure solver the scene asks for (pressure_solvers.h).
template <typename Real> std::unique_ptr<PressureSolver<Real>> make_pressure_solver(const Scene&);

} // namespace tait::sim
