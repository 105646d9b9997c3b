// The solver core in single precision (the default: half the memory traffic of double).
#include "solver_impl.h"

namespace tait::sim {

std::unique_ptr<Solver::Impl> make_solver_float(const Scene& scene, InitialState state) {
  return std::make_unique<SolverImpl<float>>(scene, std::move(state));
}

} // namespace tait::sim
