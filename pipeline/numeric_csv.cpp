#include "numeric_csv.h"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "tait/errors.h"

namespace tait::cli {

std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream in(line);
  std::string cell;
  while (std::getline(in, cell, ','))
    cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

const std::vector<double>& NumericCsv::column(const std::string& name,
                                              const std::string& path) const {
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c] == name) return columns[c];
  throw InputError(path + ": line 1: no column \"" + name + "\"");
}

NumericCsv read_numeric_csv(const std::string& path, const std::string& open_hint,
                            const std::string& first_column) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open " + open_hint);
  NumericCsv table;
  std::string line;
  if (!std::getline(in, line)) throw InputError(path + ": line 1: empty file, no header");
  table.names = split_csv_line(line);
  if (!first_column.empty() && (table.names.empty() || table.names[0] != first_column))
    throw InputError(path + ": line 1: the header must start with \"" + first_column + "\"");
  table.columns.resize(table.names.size());
  for (int number = 2; std::getline(in, line); ++number) {
    const std::vector<std::string> cells = split_csv_line(line);
    if (cells.size() != table.names.size())
      throw InputError(path + ": line " + std::to_string(number) + ": " +
                       std::to_string(cells.size()) + " fields, the header has " +
                       std::to_string(table.names.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      char* end = nullptr;
      const double v = std::strtod(cells[c].c_str(), &end);
      if (cells[c].empty() || *end != '\0')
        throw InputError(path + ": line " + std::to_string(number) + ": column " + table.names[c] +
                         ": not a number: \"" + cells[c] + "\"");
      table.columns[c].push_back(v);
    }
  }
  return table;
}

} // namespace tait::cli
