// The accuracy-versus-cost study (docs/accuracy.md): sweeps that measure error against wall time
// for both stages. Each sweep writes one CSV file into the output folder; scripts/study/report.py
// turns the CSVs into plots and accuracy.md. `tait study` (pipeline/cmd_study.cpp) drives it.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace tait::study {

/// What a study run does.
struct StudySettings {
  /// The quick subset (under 10 minutes on 2 cores, run by the slow ctest) instead of the full
  /// study.
  bool quick = false;
  /// Folder for the CSV files (created by the caller).
  std::string out_dir;
  /// Run only the sweeps whose name starts with this prefix ("" = every sweep).
  std::string only;
  /// Receives one line per finished case (progress and log); may be empty.
  std::function<void(const std::string& line)> log;
};

/// One CSV table: a header and rows of already formatted cells.
struct CsvTable {
  std::vector<std::string> columns;
  std::vector<std::vector<std::string>> rows;
};

/// Writes a table as CSV (comma separated, header first) atomically to `path`.
void write_csv(const std::string& path, const CsvTable& table);

/// Formats a number for a CSV cell (shortest round-trip form, "nan" for NaN).
std::string cell(double value);

/// True when the sweep `name` is selected by settings.only.
bool selected(const StudySettings& settings, const std::string& name);

/// The solver sweeps (dam break against Martin & Moyce, compressibility, CFL, kernels and forms,
/// hydrostatic pressure). Returns the paths of the CSV files written.
std::vector<std::string> run_solver_sweeps(const StudySettings& settings);

/// The reconstruction sweeps (voxel size x kernel x anisotropic smoothing on analytic shapes and
/// a dam-break frame). Returns the paths of the CSV files written.
std::vector<std::string> run_reconstruction_sweeps(const StudySettings& settings);

} // namespace tait::study
