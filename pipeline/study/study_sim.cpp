// Solver sweeps of the study (placeholder; being written).
#include "study/study.h"

namespace tait::study {
std::vector<std::string> run_solver_sweeps(const StudySettings&) {
  return {};
}
} // namespace tait::study
