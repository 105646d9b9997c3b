// Reading a CSV file of numbers with a header row: OUT/probes.csv and the reference curves a
// probe plot draws beside it (tait probes), and the measured data of the study's validation
// sweep (data/reference/*.csv).
#pragma once

#include <string>
#include <vector>

namespace tait::cli {

/// The cells of one CSV line split at commas (no quoting); a trailing comma gives an empty last
/// cell.
std::vector<std::string> split_csv_line(const std::string& line);

/// A CSV file of numbers: its header's column names and one vector of values per column.
struct NumericCsv {
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;
  /// The column called `name`; InputError naming `path` when the header has none.
  const std::vector<double>& column(const std::string& name, const std::string& path) const;
};

/// Reads `path`: a header row, then rows of as many numbers. `open_hint` follows "cannot open"
/// in the error for a file that cannot be opened; `first_column`, when not empty, is the name the
/// header must start with. Throws InputError "PATH: line N: ..." naming the line (and the column)
/// at fault.
NumericCsv read_numeric_csv(const std::string& path, const std::string& open_hint,
                            const std::string& first_column = "");

} // namespace tait::cli
