// Probes (scene "probes", docs/scene-format.md "Probes"): the rows of OUT/probes.csv. The solver
// samples them (Solver::advance_to lands a step on every sample time); this header says what a
// sample is and how the file is written, so the run, the pipeline and tests agree on its bytes.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "tait/sim/scene.h"

namespace tait::sim {

/// One row of probes.csv: the sample's time (s, exactly k / probe_rate) and one value per scene
/// probe, in scene order (pressure Pa, height m above the container floor, front m world).
struct ProbeSample {
  double time = 0;
  std::vector<double> values;
};

/// "time,<name>,<name>,...\n" for the scene's probes.
std::string probe_csv_header(const Scene& scene);

/// The rows of `samples`, one line each ("%.9g" for every number: the same state gives the same
/// bytes, and a float's value is kept whole).
std::string probe_csv_rows(const std::vector<ProbeSample>& samples);

/// The first `rows` data rows of probes.csv text `csv` with its header (what a resumed run keeps
/// of the file: the rows its checkpoint had taken). Throws InputError naming `file` when the text
/// has fewer rows or another header than `header`.
std::string keep_probe_rows(const std::string& csv, const std::string& header, std::size_t rows,
                            const std::string& file);

} // namespace tait::sim
