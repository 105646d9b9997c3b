// Bad cache frames (for `tait reconstruct` and `tait info`) and bad point files (PLY, VTK, XYZ):
// exit status 2, one line naming the file and the field, line, element or frame at fault, and no
// output created or changed.
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/AttributeArray.h>
#include <openvdb/points/PointAttribute.h>
#include <openvdb/points/PointDataGrid.h>

#include "bad_input_support.h"
#include "tait/atomic_file.h"
#include "tait/cache/point_files.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
namespace vp = openvdb::points;
using test::expect_error;
using test::FolderSnapshot;
using test::q;

// Rewrites a valid cache frame with OpenVDB itself after `edit` changed its grid: files that are
// valid VDB PointDataGrids but break the tait cache contract (tait's writer refuses to make them).
void rewrite_frame(const std::string& from, const std::string& to,
                   const std::function<void(vp::PointDataGrid&)>& edit) {
  openvdb::initialize();
  openvdb::io::File in(from);
  in.open();
  openvdb::GridPtrVecPtr grids = in.getGrids();
  in.close();
  auto grid = openvdb::gridPtrCast<vp::PointDataGrid>(grids->at(0));
  ASSERT_TRUE(grid);
  edit(*grid);
  openvdb::io::File out(to);
  out.write({grid});
  out.close();
}

std::string bytes_of(const std::string& path) {
  return test::slurp(path);
}

// The folder every reconstruct case writes into, holding an earlier run's outputs.
fs::path prepared_output(const test::ScratchDir& dir) {
  const fs::path out = dir.path() / "meshes";
  fs::create_directories(out);
  write_file_atomically((out / "frame_00099.glb").string(), "an earlier mesh");
  write_file_atomically((out / "report.json").string(), "{\"earlier\": true}\n");
  return out;
}

// `tait info FILE` and `tait reconstruct FILE -o OUT [extra]` both refuse the file with the
// needles in one line; OUT (with an earlier run's files) is unchanged, and an absent OUT is not
// created.
void expect_file_refused(const test::ScratchDir& dir, const std::string& file,
                         std::initializer_list<std::string> needles, const std::string& what,
                         const std::string& extra = {}) {
  auto r = test::run_tait("info " + q(file), dir.path().string());
  std::cout << "[" << what << "] info: exit " << r.status << ": " << r.err;
  expect_error(r, 2, {file}, what + " (info)");
  for (const std::string& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos) << what << " (info) lacks '" << n << "': " << r.err;

  const fs::path out = prepared_output(dir);
  const FolderSnapshot before = FolderSnapshot::of(out);
  r = test::run_tait("reconstruct " + q(file) + " -o " + q(out.string()) + " --quiet" + extra,
                     dir.path().string());
  std::cout << "[" << what << "] reconstruct: exit " << r.status << ": " << r.err;
  expect_error(r, 2, {file}, what + " (reconstruct)");
  for (const std::string& n : needles)
    EXPECT_NE(r.err.find(n), std::string::npos)
        << what << " (reconstruct) lacks '" << n << "': " << r.err;
  EXPECT_TRUE(before == FolderSnapshot::of(out)) << what << ": output folder changed";

  const fs::path fresh = dir.path() / "fresh" / "meshes";
  r = test::run_tait("reconstruct " + q(file) + " -o " + q(fresh.string()) + " --quiet" + extra,
                     dir.path().string());
  EXPECT_EQ(r.status, 2) << what << ": " << r.err;
  EXPECT_FALSE(fs::exists(dir.path() / "fresh")) << what << ": created the output folder";
}

class BadCache : public ::testing::Test {
protected:
  void SetUp() override {
    cache::ParticleFrame frame = test::random_frame(300);
    for (int f = 0; f < 2; ++f) {
      frame.meta.frame = f;
      cache::write_frame(dir_.file(cache::frame_file_name(f)), frame);
    }
    good_ = dir_.file(cache::frame_file_name(0));
    fs::create_directories(dir_.path() / "bad");
  }
  std::string bad(const std::string& name, const std::string& bytes) {
    const std::string path = (dir_.path() / "bad" / name).string();
    write_file_atomically(path, bytes);
    return path;
  }
  // A cache folder: the two good frames and `bad_frame` as frame 2. Header faults are found
  // before anything is written: the output folder is not even created.
  void expect_folder_refused_up_front(const std::string& bad_frame, const std::string& what) {
    const fs::path folder = dir_.path() / ("cache_" + what);
    fs::create_directories(folder);
    for (int f = 0; f < 2; ++f)
      fs::copy_file(dir_.file(cache::frame_file_name(f)), folder / cache::frame_file_name(f));
    fs::copy_file(bad_frame, folder / cache::frame_file_name(2));
    const fs::path out = dir_.path() / ("meshes_" + what);
    const auto r = test::run_tait("reconstruct " + q(folder.string()) + " -o " + q(out.string()),
                                  dir_.path().string());
    std::cout << "[" << what << "] reconstruct folder: exit " << r.status << ": " << r.err;
    expect_error(r, 2, {(folder / cache::frame_file_name(2)).string()}, what + " (folder)");
    EXPECT_FALSE(fs::exists(out)) << what << ": a batch with a damaged frame wrote output";
  }
  test::ScratchDir dir_{"bad_cache"};
  std::string good_;
};

TEST_F(BadCache, Truncated) {
  const std::string bytes = bytes_of(good_);
  const std::string half = bad("frame_00007.vdb", bytes.substr(0, bytes.size() / 2));
  expect_file_refused(dir_, half, {"file truncated", "ends at byte"}, "truncated half");
  expect_folder_refused_up_front(half, "truncated_half");
  const std::string header = bad("frame_00008.vdb", bytes.substr(0, 100));
  expect_file_refused(dir_, header, {"truncated in its header"}, "truncated header");
  const std::string tail = bad("frame_00009.vdb", bytes.substr(0, bytes.size() - 1));
  expect_file_refused(dir_, tail, {"file truncated"}, "last byte missing");
  expect_file_refused(dir_, bad("frame_00010.vdb", ""), {"wrong magic"}, "empty file");
}

TEST_F(BadCache, WrongMagic) {
  std::string bytes = bytes_of(good_);
  bytes.replace(0, 8, "NOTAVDB!");
  const std::string path = bad("frame_00003.vdb", bytes);
  expect_file_refused(dir_, path, {"not an OpenVDB file (wrong magic number)"}, "wrong magic");
  expect_folder_refused_up_front(path, "wrong_magic");
  // A valid VDB whose tait_format metadata is another program's.
  const std::string foreign = (dir_.path() / "bad" / "frame_00004.vdb").string();
  rewrite_frame(good_, foreign, [](vp::PointDataGrid& grid) {
    grid.insertMeta("tait_format", openvdb::StringMetadata("someone-elses-cache"));
  });
  expect_file_refused(dir_, foreign, {"not a tait cache", "tait_format"}, "wrong tait magic");
  expect_folder_refused_up_front(foreign, "wrong_tait_magic");
}

TEST_F(BadCache, MissingAttribute) {
  for (const char* attribute : {"rho", "v", "id"}) {
    const std::string path =
        (dir_.path() / "bad" / (std::string("frame_") + attribute + ".vdb")).string();
    rewrite_frame(good_, path,
                  [&](vp::PointDataGrid& grid) { vp::dropAttribute(grid.tree(), attribute); });
    expect_file_refused(dir_, path, {std::string("attribute '") + attribute + "' is missing"},
                        std::string("missing ") + attribute);
  }
}

TEST_F(BadCache, NaNValues) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::string position = (dir_.path() / "bad" / "frame_nan_p.vdb").string();
  rewrite_frame(good_, position, [&](vp::PointDataGrid& grid) {
    auto leaf = grid.tree().beginLeaf();
    vp::AttributeWriteHandle<openvdb::Vec3f> p(leaf->attributeArray("P"));
    p.set(0, openvdb::Vec3f(nan, 0.f, 0.f));
  });
  expect_file_refused(dir_, position, {"attribute 'P' of particle id", "is not finite"},
                      "NaN position");
  const std::string density = (dir_.path() / "bad" / "frame_nan_rho.vdb").string();
  rewrite_frame(good_, density, [&](vp::PointDataGrid& grid) {
    auto leaf = grid.tree().beginLeaf();
    vp::AttributeWriteHandle<float> rho(leaf->attributeArray("rho"));
    rho.set(0, std::numeric_limits<float>::infinity());
  });
  expect_file_refused(dir_, density, {"attribute 'rho' of particle id", "is not finite"},
                      "infinite density");
}

TEST_F(BadCache, FaultFoundOnlyByAFullReadStopsTheBatchCleanly) {
  // A NaN is found only when the frame is read in full, so a folder batch meshes the frames
  // before it: it stops at the bad frame with exit 2 and one line naming it, leaving only whole
  // outputs (no temporary files).
  const fs::path folder = dir_.path() / "cache_nan";
  fs::create_directories(folder);
  for (int f = 0; f < 2; ++f)
    fs::copy_file(dir_.file(cache::frame_file_name(f)), folder / cache::frame_file_name(f));
  rewrite_frame(good_, (folder / cache::frame_file_name(2)).string(), [](vp::PointDataGrid& g) {
    auto leaf = g.tree().beginLeaf();
    vp::AttributeWriteHandle<openvdb::Vec3f> p(leaf->attributeArray("P"));
    p.set(0, openvdb::Vec3f(std::numeric_limits<float>::quiet_NaN()));
  });
  const fs::path out = dir_.path() / "meshes_nan";
  const auto r = test::run_tait("reconstruct " + q(folder.string()) + " -o " + q(out.string()) +
                                    " --format ply --quiet",
                                dir_.path().string());
  expect_error(r, 2, {(folder / cache::frame_file_name(2)).string(), "not finite"}, "NaN batch");
  if (fs::exists(out))
    for (const auto& entry : fs::directory_iterator(out)) {
      const std::string name = entry.path().filename().string();
      EXPECT_EQ(name.find(".tmp."), std::string::npos) << "temporary file left: " << name;
      EXPECT_NE(name, "frame_00002.ply");
      if (entry.path().extension() == ".ply") {
        const auto info = test::run_tait("info " + q(entry.path().string()), dir_.path().string());
        EXPECT_EQ(info.status, 0) << name << " is not a whole mesh: " << info.err;
      }
    }
}

// ---------------------------------------------------------------- point files

class BadPointFile : public ::testing::Test {
protected:
  void SetUp() override {
    const cache::ParticleFrame frame = test::random_frame(50, 0.04);
    ply_ = dir_.file("good.ply");
    vtk_ = dir_.file("good.vtk");
    cache::write_ply(ply_, frame);
    cache::write_vtk(vtk_, frame);
  }
  std::string file(const std::string& name, const std::string& bytes) {
    const std::string path = dir_.file(name);
    write_file_atomically(path, bytes);
    return path;
  }
  void refused(const std::string& path, std::initializer_list<std::string> needles,
               const std::string& what) {
    expect_file_refused(dir_, path, needles, what, " --particle-spacing 0.04");
  }
  test::ScratchDir dir_{"bad_points"};
  std::string ply_, vtk_;
};

TEST_F(BadPointFile, GoodFilesAreAccepted) {
  // Guards the cases below: the untouched files reconstruct.
  for (const std::string& path : {ply_, vtk_}) {
    const auto r = test::run_tait("reconstruct " + q(path) + " -o " + q(dir_.file("ok")) +
                                      " --particle-spacing 0.04 --quiet",
                                  dir_.path().string());
    EXPECT_EQ(r.status, 0) << path << ": " << r.err;
  }
}

TEST_F(BadPointFile, PlyTruncated) {
  const std::string bytes = bytes_of(ply_);
  const std::size_t header_end = bytes.find("end_header\n") + 11;
  refused(file("cut_data.ply", bytes.substr(0, header_end + 100)),
          {"element 'vertex'", "truncated"}, "PLY cut in the data");
  refused(file("cut_last_byte.ply", bytes.substr(0, bytes.size() - 1)),
          {"element 'vertex'", "truncated"}, "PLY last byte missing");
  refused(file("cut_header.ply", bytes.substr(0, header_end - 30)), {"line "},
          "PLY cut in the header");
  refused(file("ascii_cut.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                "property float y\nproperty float z\nend_header\n0 0 0\n1 1 1\n"),
          {"element 'vertex'", "truncated"}, "PLY ascii missing a line");
}

TEST_F(BadPointFile, PlyInconsistentHeader) {
  std::string bytes = bytes_of(ply_);
  const auto at = bytes.find("element vertex 50");
  ASSERT_NE(at, std::string::npos);
  refused(file("count_too_big.ply", std::string(bytes).replace(at, 17, "element vertex 51")),
          {"element 'vertex'", "51"}, "PLY count one too many");
  refused(file("count_absurd.ply",
               std::string(bytes).replace(at, 17, "element vertex 900000000000000")),
          {"element 'vertex'", "900000000000000", "more than the rest of the file"},
          "PLY absurd count");
  refused(file("short_line.ply", "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
                                 "property float y\nproperty float z\nend_header\n0 0 0\n1 1\n"),
          {"line 9", "property 'z'"}, "PLY ascii line short of a value");
  refused(file("no_z.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                           "property float y\nend_header\n0 0\n"),
          {"x, y and z"}, "PLY without z");
  refused(file("bad_type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty floot x\n"
                               "end_header\n0\n"),
          {"line 4", "property floot x"}, "PLY unknown property type");
  refused(file("bad_format.ply", "ply\nformat binary_middle_endian 1.0\nend_header\n"),
          {"line 2", "binary_middle_endian"}, "PLY unknown format");
  refused(file("no_magic.ply", "PLY?\n"), {"line 1", "not a PLY file"}, "PLY magic");
}

TEST_F(BadPointFile, VtkTruncated) {
  const std::string bytes = bytes_of(vtk_);
  refused(file("cut.vtk", bytes.substr(0, bytes.find("POINTS") + 300)),
          {"line 5", "POINTS declares 50 points", "truncated"}, "VTK cut in the points");
  refused(file("cut_late.vtk", bytes.substr(0, bytes.size() - 20)), {"section id", "truncated"},
          "VTK cut in the last array");
  refused(file("ascii_cut.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"
                                "POINTS 3 float\n0 0 0 1 1 1\n"),
          {"section POINTS", "entry 2"}, "VTK ascii missing a point");
  refused(file("header_only.vtk", "# vtk DataFile Version 3.0\n"), {"line 1", "title"},
          "VTK cut after the version line");
}

TEST_F(BadPointFile, VtkInconsistentHeader) {
  refused(file("point_data.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"
                                 "POINTS 2 float\n0 0 0 1 1 1\nPOINT_DATA 3\n"
                                 "SCALARS rho float 1\nLOOKUP_TABLE default\n1 2 3\n"),
          {"line 7", "POINT_DATA 3 does not match POINTS 2"}, "VTK POINT_DATA count");
  refused(file("huge.vtk", "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET POLYDATA\n"
                           "POINTS 20000000000 float\n0 0 0 1 1 1\n"),
          {"line 5", "POINTS declares 20000000000"}, "VTK absurd POINTS count");
  refused(file("components.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"
                                 "POINTS 1 float\n0 0 0\nPOINT_DATA 1\n"
                                 "SCALARS rho float 2000000000\n1\n"),
          {"line 8", "SCALARS rho"}, "VTK absurd component count");
  refused(file("grid.vtk", "# vtk DataFile Version 3.0\nt\nBINARY\nDATASET STRUCTURED_POINTS\n"),
          {"line 4", "STRUCTURED_POINTS"}, "VTK dataset that is not a point set");
  refused(file("no_points.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA\n"),
          {"no POINTS section"}, "VTK without points");
}

TEST_F(BadPointFile, Xyz) {
  refused(file("short.xyz", "0 0 0\n1 1\n"), {"line 2", "three numbers"}, "XYZ line of two");
  refused(file("cut.xyz", "# x y z\n0 0 0\n1 1 1\n2 2 2.5e"), {"line 4"}, "XYZ cut in a number");
  refused(file("word.xyz", "0 0 0\n1 abc 1\n"), {"line 2"}, "XYZ word");
  refused(file("inf.xyz", "0 0 0\n1 1 inf\n"), {"line 2"}, "XYZ infinity");
}

// ---------------------------------------------------------------- fuzzer findings

TEST(FuzzFindings, EveryInputTheFuzzerFoundIsACleanInputError) {
  // Every file in tests/data/fuzz/ (inputs scripts/fuzz found): a cache frame (.vdb) for
  // `tait info` and `tait reconstruct`, a point file for both, a scene (.json) for
  // `tait simulate`; each must give exit 2 and one line naming the file, and no output.
  test::ScratchDir dir("fuzz_findings");
  int checked = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(TAIT_SOURCE_DIR) / "tests" / "data" / "fuzz")) {
    const std::string path = entry.path().string(), ext = entry.path().extension().string();
    const fs::path out = dir.path() / ("out_" + entry.path().stem().string());
    std::vector<std::string> commands;
    if (ext == ".json") {
      commands.push_back("simulate " + q(path) + " -o " + q(out.string()));
    } else if (ext == ".vdb" || ext == ".ply" || ext == ".vtk" || ext == ".xyz") {
      commands.push_back("info " + q(path));
      commands.push_back("reconstruct " + q(path) + " -o " + q(out.string()) +
                         " --particle-spacing 0.01");
    } else {
      continue;
    }
    for (const std::string& command : commands) {
      const auto r = test::run_tait(command + " --quiet", dir.path().string());
      std::cout << "[" << entry.path().filename().string() << "] " << command.substr(0, 12)
                << ": exit " << r.status << ": " << r.err;
      expect_error(r, 2, {path}, command);
      EXPECT_FALSE(fs::exists(out)) << command << ": created output";
    }
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

} // namespace
} // namespace tait
