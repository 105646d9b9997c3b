// The command-line contract (docs/architecture.md, docs/pipeline.md): help, exit statuses, one-line
// errors, info and export-particles on caches the tests write.
#include <gtest/gtest.h>

#include "run_command.h"
#include "tait/atomic_file.h"
#include "tait/cache/point_files.h"
#include "test_support.h"

namespace tait {
namespace {

using test::run_tait;

TEST(Cli, HelpListsEveryCommand) {
  test::ScratchDir dir("help");
  const auto result = run_tait("--help", dir.path().string());
  EXPECT_EQ(result.status, 0);
  for (const char* command :
       {"simulate", "reconstruct", "run", "compare", "info", "export-particles"})
    EXPECT_NE(result.out.find(command), std::string::npos) << command;
  for (const char* command :
       {"simulate", "reconstruct", "run", "compare", "info", "export-particles"}) {
    const auto sub = run_tait(std::string(command) + " --help", dir.path().string());
    EXPECT_EQ(sub.status, 0) << command;
    EXPECT_NE(sub.out.find("--threads"), std::string::npos) << command;
    EXPECT_NE(sub.out.find("--quiet"), std::string::npos) << command;
  }
}

TEST(Cli, BadUsageExitsTwoWithOneLine) {
  test::ScratchDir dir("usage");
  for (const char* args : {"", "no-such-command", "info", "info a b c", "export-particles x.vdb",
                           "info --threads minus-one x.vdb"}) {
    const auto result = run_tait(args, dir.path().string());
    EXPECT_EQ(result.status, 2) << "'" << args << "': " << result.err;
    EXPECT_EQ(test::line_count(result.err), 1) << "'" << args << "': " << result.err;
  }
}

TEST(Cli, InfoDescribesACache) {
  test::ScratchDir dir("info");
  cache::ParticleFrame frame = test::random_frame(1234);
  frame.meta.scene_name = "info_test";
  const std::string path = dir.file("frame_00042.vdb");
  cache::write_frame(path, frame);
  const auto text = run_tait("info '" + path + "'", dir.path().string());
  ASSERT_EQ(text.status, 0) << text.err;
  EXPECT_NE(text.out.find("1234"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("info_test"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("cubic_spline"), std::string::npos) << text.out;

  const auto json = run_tait("info --json '" + path + "'", dir.path().string());
  ASSERT_EQ(json.status, 0) << json.err;
  EXPECT_NE(json.out.find("\"particles\": 1234"), std::string::npos) << json.out;
  EXPECT_NE(json.out.find("\"rho\""), std::string::npos) << json.out;

  const auto folder = run_tait("info '" + dir.path().string() + "'", dir.path().string());
  ASSERT_EQ(folder.status, 0) << folder.err;
  EXPECT_NE(folder.out.find("first_frame"), std::string::npos) << folder.out;
}

TEST(Cli, BadInputExitsTwoNamingTheFile) {
  test::ScratchDir dir("badinput");
  const std::string missing = dir.file("missing.vdb");
  auto result = run_tait("info '" + missing + "'", dir.path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find(missing), std::string::npos) << result.err;
  EXPECT_EQ(test::line_count(result.err), 1) << result.err;

  const std::string garbage = dir.file("frame_00000.vdb");
  write_file_atomically(garbage, std::string(4096, 'x'));
  result = run_tait("info '" + garbage + "'", dir.path().string());
  EXPECT_EQ(result.status, 2);
  EXPECT_NE(result.err.find(garbage), std::string::npos) << result.err;
  EXPECT_EQ(test::line_count(result.err), 1) << result.err;

  result = run_tait("export-particles '" + garbage + "' -o '" + dir.file("x.ply") + "'",
                    dir.path().string());
  EXPECT_EQ(result.status, 2) << result.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.ply")));
}

TEST(Cli, ExportParticlesWritesReadablePlyAndVtk) {
  test::ScratchDir dir("export");
  const cache::ParticleFrame frame = test::random_frame(500);
  const std::string path = dir.file("frame_00000.vdb");
  cache::write_frame(path, frame);
  for (const char* name : {"p.ply", "p.vtk"}) {
    const std::string out = dir.file(name);
    const auto result =
        run_tait("export-particles '" + path + "' -o '" + out + "' --quiet", dir.path().string());
    ASSERT_EQ(result.status, 0) << result.err;
    EXPECT_TRUE(result.err.empty()) << "--quiet printed: " << result.err;
    const cache::ParticleFrame back = cache::read_point_file(out);
    ASSERT_EQ(back.size(), frame.size());
    ASSERT_EQ(back.density.size(), frame.size());
    for (std::size_t i = 0; i < frame.size(); ++i) {
      EXPECT_EQ(back.id[i], frame.id[i]);
      EXPECT_EQ(back.density[i], frame.density[i]);
      EXPECT_NEAR(back.position[i][0], frame.position[i][0], 1e-6);
    }
    const auto info = run_tait("info '" + out + "'", dir.path().string());
    EXPECT_EQ(info.status, 0) << info.err;
    EXPECT_NE(info.out.find("500"), std::string::npos);
  }
  const auto bad = run_tait("export-particles '" + path + "' -o '" + dir.file("p.obj") + "'",
                            dir.path().string());
  EXPECT_EQ(bad.status, 2);
}

TEST(Cli, UnwritableOutputExitsOne) {
  test::ScratchDir dir("unwritable");
  const std::string path = dir.file("frame_00000.vdb");
  cache::write_frame(path, test::random_frame(10));
  const auto result =
      run_tait("export-particles '" + path + "' -o /nonexistent-dir/p.ply", dir.path().string());
  EXPECT_EQ(result.status, 1) << result.err;
  EXPECT_NE(result.err.find("/nonexistent-dir/p.ply"), std::string::npos) << result.err;
}

} // namespace
} // namespace tait
