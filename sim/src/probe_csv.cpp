// probes.csv: its header and rows (tait/sim/probes.h).
#include <cstdio>

#include "tait/errors.h"
#include "tait/sim/probes.h"

namespace tait::sim {

std::string probe_csv_header(const Scene& scene) {
  std::string header = "time";
  for (const ProbeSpec& probe : scene.probes)
    header += "," + probe.name;
  return header + "\n";
}

std::string probe_csv_rows(const std::vector<ProbeSample>& samples) {
  std::string out;
  char number[32];
  for (const ProbeSample& s : samples) {
    std::snprintf(number, sizeof number, "%.9g", s.time);
    out += number;
    for (double v : s.values) {
      std::snprintf(number, sizeof number, ",%.9g", v);
      out += number;
    }
    out += '\n';
  }
  return out;
}

std::string keep_probe_rows(const std::string& csv, const std::string& header, std::size_t rows,
                            const std::string& file) {
  if (csv.compare(0, header.size(), header) != 0)
    throw InputError(file + ": its header is not this scene's probes (" +
                     header.substr(0, header.size() - 1) + "); rerun without --resume");
  std::size_t end = header.size();
  for (std::size_t r = 0; r < rows; ++r) {
    const std::size_t newline = csv.find('\n', end);
    if (newline == std::string::npos)
      throw InputError(file + ": has " + std::to_string(r) + " rows where the checkpoint took " +
                       std::to_string(rows) + "; rerun without --resume");
    end = newline + 1;
  }
  return csv.substr(0, end);
}

} // namespace tait::sim
