// Probes through the command line: OUT/probes.csv of `tait simulate` (its rows, their times), kept
// whole across kills and equal byte for byte after --resume, and `tait probes` (the summary, the
// plot, bad files named with their line).
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "run_command.h"
#include "tait/atomic_file.h"
#include "test_support.h"
#include "tiny_scene.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
using test::run_tait;

constexpr int kProbeRate = 200; // Hz: 61 samples over the tiny scene's 0.3 s, 10 per frame

std::string probe_scene() {
  std::string scene = test::kTinyScene;
  const std::string anchor = "\"effects\"";
  scene.insert(scene.find(anchor),
               "\"probe_rate\": " + std::to_string(kProbeRate) + R"(, "probes": [
      {"name": "P_wall", "type": "pressure", "at": [0.4, 0.01, 0.1]},
      {"name": "P_back", "type": "pressure", "at": [0.0, 0.05, 0.1]},
      {"name": "H_mid", "type": "height", "at": [0.3, 0, 0.1]},
      {"name": "front", "type": "front", "axis": "x"}],
  )");
  return scene;
}

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);)
    out.push_back(line);
  return out;
}

TEST(ProbesCli, CsvRowsLandOnTheirTimesAndSurviveKillsByteForByte) {
  test::ScratchDir dir("probes_cli");
  const std::string scene = dir.file("probes.json");
  write_file_atomically(scene, probe_scene());
  const std::string whole = dir.file("whole"), killed = dir.file("killed");
  auto result =
      run_tait("simulate '" + scene + "' -o '" + whole + "' --quiet", dir.path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  const std::string csv = test::slurp(whole + "/probes.csv");
  const std::vector<std::string> rows = lines(csv);
  ASSERT_EQ(rows.size(), 1u + 61u);
  EXPECT_EQ(rows[0], "time,P_wall,P_back,H_mid,front");
  for (std::size_t k = 1; k < rows.size(); ++k) {
    const double t = std::stod(rows[k].substr(0, rows[k].find(',')));
    EXPECT_NEAR(t, double(k - 1) / kProbeRate, 1e-12) << rows[k];
  }
  // The front starts at the column's face (0.2 m) and runs out; the back wall's pressure is
  // positive while the column stands; the gauge beyond the column is dry at first.
  auto cell = [&](std::size_t row, int column) {
    std::stringstream in(rows[row]);
    std::string c;
    for (int i = 0; i <= column; ++i)
      std::getline(in, c, ',');
    return std::stod(c);
  };
  EXPECT_NEAR(cell(1, 4), 0.2, 0.011);
  EXPECT_GT(cell(rows.size() - 1, 4), 0.3);
  EXPECT_GT(cell(5, 2), 100.0);
  EXPECT_EQ(cell(1, 3), 0.0);
  const auto report = nlohmann::json::parse(test::slurp(whole + "/cache/run.json"));
  EXPECT_EQ(report["probe_rate"].get<double>(), kProbeRate);
  ASSERT_EQ(report["probes"].size(), 4u);
  EXPECT_EQ(report["probes"][0]["unit"], "Pa");
  EXPECT_EQ(report["frames"].back()["probe_samples"].get<int>(), 61);

  // Killed after frame 3's file (before its checkpoint), then after a checkpoint, then resumed.
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --quiet", dir.path().string(),
                    "TAIT_FAULT_KILL_AFTER_FRAMES=3");
  ASSERT_EQ(result.status, -1) << result.err;
  const std::vector<std::string> partial = lines(test::slurp(killed + "/probes.csv"));
  EXPECT_EQ(partial.size(), 1u + 21u); // frames 0-2 were whole: 21 samples
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --resume --quiet",
                    dir.path().string(), "TAIT_FAULT_KILL_AFTER_CHECKPOINTS=2");
  ASSERT_EQ(result.status, -1) << result.err;
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --resume --quiet",
                    dir.path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(test::slurp(killed + "/probes.csv"), csv);
  for (const auto& name : test::files_in(whole + "/cache", ".vdb"))
    EXPECT_EQ(test::slurp(whole + "/cache/" + name), test::slurp(killed + "/cache/" + name))
        << name;

  // Resuming with the file gone or damaged is refused with one line naming it.
  fs::remove(killed + "/probes.csv");
  result = run_tait("simulate '" + scene + "' -o '" + killed + "' --resume --quiet",
                    dir.path().string());
  EXPECT_EQ(result.status, 2) << result.err;
  EXPECT_EQ(test::line_count(result.err), 1) << result.err;
  EXPECT_NE(result.err.find("probes.csv: missing"), std::string::npos) << result.err;

  // tait probes: one line per probe, and the plot with a reference beside it.
  result = run_tait("probes '" + whole + "'", dir.path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_EQ(test::line_count(result.out), 5) << result.out;
  EXPECT_NE(result.out.find("P_back"), std::string::npos);
  const std::string reference = dir.file("reference.csv");
  write_file_atomically(reference, "time,P_back,other\n0,1000,1\n0.1,800,2\n");
  const std::string png = dir.file("probes.png");
  result = run_tait("probes '" + whole + "' --plot '" + png + "' --reference '" + reference +
                        "' --quiet",
                    dir.path().string());
  ASSERT_EQ(result.status, 0) << result.err;
  EXPECT_GT(fs::file_size(png), 10000u);
  // A damaged file: one line naming the file and the line.
  write_file_atomically(reference, "time,P_back\n0,1000\n0.1\n");
  result = run_tait("probes '" + whole + "' --reference '" + reference + "'", dir.path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_EQ(test::line_count(result.err), 1) << result.err;
  EXPECT_NE(result.err.find("reference.csv: line 3: 1 fields"), std::string::npos) << result.err;
}

} // namespace
} // namespace tait
