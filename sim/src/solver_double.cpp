// The solver core in double precision (scene "solver": {"precision": "double"}).
#include "solver_impl.h"

namespace tait::sim {

std::unique_ptr<Solver::Impl> make_solver_double(const Scene& scene, InitialState state) {
  return std::make_unique<SolverImpl<double>>(scene, std::move(state));
}

} // namespace tait::sim
