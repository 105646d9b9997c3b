// Shared pieces of the study: CSV writing and sweep selection.
#include "study/study.h"

#include <cmath>
#include <sstream>

#include "tait/atomic_file.h"

namespace tait::study {

std::string cell(double value) {
  if (std::isnan(value)) return "nan";
  std::ostringstream s;
  s.precision(17);
  s << value;
  // Prefer a short form when it round-trips.
  for (int digits = 6; digits < 17; ++digits) {
    std::ostringstream t;
    t.precision(digits);
    t << value;
    if (std::stod(t.str()) == value) return t.str();
  }
  return s.str();
}

bool selected(const StudySettings& settings, const std::string& name) {
  return settings.only.empty() || name.compare(0, settings.only.size(), settings.only) == 0;
}

void write_csv(const std::string& path, const CsvTable& table) {
  std::ostringstream s;
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    s << (c ? "," : "") << table.columns[c];
  s << '\n';
  for (const auto& row : table.rows) {
    for (std::size_t c = 0; c < row.size(); ++c)
      s << (c ? "," : "") << row[c];
    s << '\n';
  }
  write_file_atomically(path, s.str());
}

} // namespace tait::study
