// The pressure solvers a scene can choose (solver.pressure_solver) and the factory that picks one.
#pragma once

#include <memory>

#include "dfsph.h"
#include "pressure_solver.h"
#include "wcsph.h"

namespace tait::sim {

template <typename Real>
std::unique_ptr<PressureSolver<Real>> make_pressure_solver(const Scene& scene) {
  if (scene.solver.pressure_solver == PressureSolverKind::dfsph)
    return std::make_unique<DfsphSolver<Real>>(scene);
  return std::make_unique<WcsphSolver<Real>>(scene);
}

} // namespace tait::sim
