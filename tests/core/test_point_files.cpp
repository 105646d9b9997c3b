// Particle files: PLY and VTK exports parse back; foreign PLY/VTK/XYZ files are read; faults
// name the file and the line or element.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>

#include "tait/atomic_file.h"
#include "tait/cache/point_files.h"
#include "test_support.h"

namespace tait {
namespace {

using cache::ParticleFrame;

void expect_float_equal_frames(const ParticleFrame& written, const ParticleFrame& read) {
  ASSERT_EQ(read.size(), written.size());
  ASSERT_EQ(read.velocity.size(), written.size());
  ASSERT_EQ(read.density.size(), written.size());
  ASSERT_EQ(read.pressure.size(), written.size());
  for (std::size_t i = 0; i < written.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      // Particle files store float positions (what ParaView and other tools expect).
      EXPECT_EQ(read.position[i][c],
                static_cast<double>(static_cast<float>(written.position[i][c])));
      EXPECT_EQ(read.velocity[i][c], written.velocity[i][c]);
    }
    EXPECT_EQ(read.density[i], written.density[i]);
    EXPECT_EQ(read.pressure[i], written.pressure[i]);
    EXPECT_EQ(read.id[i], written.id[i]);
  }
  EXPECT_DOUBLE_EQ(read.meta.particle_spacing, written.meta.particle_spacing);
  EXPECT_DOUBLE_EQ(read.meta.rest_density, written.meta.rest_density);
  EXPECT_DOUBLE_EQ(read.meta.particle_mass, written.meta.particle_mass);
}

TEST(PointFiles, PlyExportParsesBack) {
  test::ScratchDir dir("ply");
  const ParticleFrame frame = test::random_frame(1000);
  const std::string path = dir.file("particles.ply");
  cache::write_point_file(path, frame);
  expect_float_equal_frames(frame, cache::read_point_file(path));
}

TEST(PointFiles, VtkExportParsesBack) {
  test::ScratchDir dir("vtk");
  const ParticleFrame frame = test::random_frame(1000);
  const std::string path = dir.file("particles.vtk");
  cache::write_point_file(path, frame);
  expect_float_equal_frames(frame, cache::read_point_file(path));
}

TEST(PointFiles, EmptyFramesExportAndParse) {
  test::ScratchDir dir("empty");
  const ParticleFrame frame = test::random_frame(0);
  for (const char* name : {"e.ply", "e.vtk"}) {
    cache::write_point_file(dir.file(name), frame);
    EXPECT_EQ(cache::read_point_file(dir.file(name)).size(), 0u) << name;
  }
}

TEST(PointFiles, ForeignAsciiPlyWithFacesAndDoubles) {
  test::ScratchDir dir("foreign");
  const std::string path = dir.file("other.ply");
  write_file_atomically(path, "ply\r\nformat ascii 1.0\r\ncomment from another solver\r\n"
                              "element vertex 3\r\nproperty double x\r\nproperty double y\r\n"
                              "property double z\r\nproperty float nx\r\nproperty float density\r\n"
                              "element face 1\r\nproperty list uchar int vertex_indices\r\n"
                              "end_header\r\n0 0 0 1 1000\r\n1.5 0 0 1 990\r\n0 2.25 -1 1 1010\r\n"
                              "3 0 1 2\r\n");
  const ParticleFrame frame = cache::read_point_file(path);
  ASSERT_EQ(frame.size(), 3u);
  EXPECT_EQ(frame.position[2][1], 2.25);
  EXPECT_EQ(frame.position[2][2], -1.0);
  ASSERT_EQ(frame.density.size(), 3u);
  EXPECT_EQ(frame.density[1], 990.f);
  EXPECT_TRUE(frame.velocity.empty());
  EXPECT_EQ(frame.id[2], 2);
}

TEST(PointFiles, ForeignBigEndianPlyWithLeadingElement) {
  // A binary big-endian file whose vertex element comes after a list element.
  test::ScratchDir dir("bigendian");
  std::string bytes = "ply\nformat binary_big_endian 1.0\nelement camera 1\n"
                      "property list uchar float view\nelement vertex 2\nproperty float x\n"
                      "property float y\nproperty float z\nend_header\n";
  auto put = [&](float f) {
    unsigned char b[4];
    std::memcpy(b, &f, 4);
    for (int i = 3; i >= 0; --i)
      bytes.push_back(static_cast<char>(b[i]));
  };
  bytes.push_back(2);
  put(9.f);
  put(8.f);
  for (float f : {1.f, 2.f, 3.f, 4.f, 5.f, 6.f})
    put(f);
  write_file_atomically(dir.file("b.ply"), bytes);
  const ParticleFrame frame = cache::read_point_file(dir.file("b.ply"));
  ASSERT_EQ(frame.size(), 2u);
  EXPECT_EQ(frame.position[1][0], 4.0);
  EXPECT_EQ(frame.position[1][2], 6.0);
}

TEST(PointFiles, AsciiVtkUnstructuredGrid) {
  test::ScratchDir dir("vtkascii");
  write_file_atomically(dir.file("u.vtk"),
                        "# vtk DataFile Version 2.0\nparticles\nASCII\nDATASET UNSTRUCTURED_GRID\n"
                        "POINTS 2 double\n0 0 0\n1 2 3\nCELLS 2 4\n1 0\n1 1\nCELL_TYPES 2\n1\n1\n"
                        "POINT_DATA 2\nSCALARS density float\nLOOKUP_TABLE default\n1000 999\n"
                        "VECTORS velocity float\n1 0 0\n0 -1 0\n");
  const ParticleFrame frame = cache::read_point_file(dir.file("u.vtk"));
  ASSERT_EQ(frame.size(), 2u);
  EXPECT_EQ(frame.position[1][2], 3.0);
  ASSERT_EQ(frame.density.size(), 2u);
  EXPECT_EQ(frame.density[1], 999.f);
  ASSERT_EQ(frame.velocity.size(), 2u);
  EXPECT_EQ(frame.velocity[1][1], -1.f);
}

TEST(PointFiles, XyzReadsAndNamesTheBadLine) {
  test::ScratchDir dir("xyz");
  write_file_atomically(dir.file("p.xyz"), "# x y z\n0 0 0\n1 2 3\n\n4 5 6 extra\n");
  const ParticleFrame frame = cache::read_point_file(dir.file("p.xyz"));
  ASSERT_EQ(frame.size(), 3u);
  EXPECT_EQ(frame.position[2][1], 5.0);
  write_file_atomically(dir.file("bad.xyz"), "0 0 0\n1 two 3\n");
  try {
    cache::read_point_file(dir.file("bad.xyz"));
    ADD_FAILURE() << "malformed XYZ accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
}

TEST(PointFiles, TruncatedFilesAreClearErrors) {
  test::ScratchDir dir("trunc");
  const ParticleFrame frame = test::random_frame(100);
  for (const char* name : {"t.ply", "t.vtk"}) {
    const std::string path = dir.file(name);
    cache::write_point_file(path, frame);
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (double fraction : {0.05, 0.5, 0.9}) {
      write_file_atomically(path,
                            bytes.substr(0, static_cast<std::size_t>(fraction * bytes.size())));
      try {
        cache::read_point_file(path);
        ADD_FAILURE() << name << " truncated to " << fraction << " was accepted";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
      }
    }
  }
}

TEST(PointFiles, InconsistentPlyHeaderNamesTheLine) {
  test::ScratchDir dir("header");
  write_file_atomically(dir.file("h.ply"),
                        "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                        "property quaternion q\nend_header\n0 0\n");
  try {
    cache::read_point_file(dir.file("h.ply"));
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 5"), std::string::npos) << e.what();
  }
  write_file_atomically(dir.file("noz.ply"),
                        "ply\nformat ascii 1.0\nelement vertex 1\n"
                        "property float x\nproperty float y\nend_header\n0 0\n");
  EXPECT_THROW(cache::read_point_file(dir.file("noz.ply")), InputError);
  EXPECT_THROW(cache::read_point_file(dir.file("p.obj")), InputError);
}

} // namespace
} // namespace tait
