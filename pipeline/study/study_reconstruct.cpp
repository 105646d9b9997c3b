// Reconstruction sweeps of the study (placeholder; being written).
#include "study/study.h"

namespace tait::study {
std::vector<std::string> run_reconstruction_sweeps(const StudySettings&) {
  return {};
}
} // namespace tait::study
