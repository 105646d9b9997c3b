// Export, read-back, vertex attributes, scale invariance, thread-count determinism, resume.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include "support.h"
#include "tait/cache/frame.h"
#include "tait/reconstruct/export.h"
#include "tait/reconstruct/frame_job.h"
#include "tait/reconstruct/mesh_info.h"
#include "tait/reconstruct/reconstruct.h"

namespace tait::reconstruct {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir = fs::path(TAIT_BINARY_DIR) / "test_scratch" / "reconstruct" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

const std::array<double, 3> kCentre{0.0062, -0.0034, 0.0046};

TEST(ReconstructExport, EveryFormatReadsBackWithTheSameCounts) {
  const cache::ParticleFrame frame = test::lattice_sphere(0.02, 8.0, kCentre);
  const SurfaceResult r = reconstruct_surface(frame, ReconstructionSettings{});
  ASSERT_GT(r.metrics.triangles, 0u);
  const fs::path dir = scratch("formats");
  for (MeshFormat format : {MeshFormat::ply, MeshFormat::obj, MeshFormat::glb, MeshFormat::stl}) {
    const fs::path path = dir / ("sphere." + mesh_format_extension(format));
    export_mesh(path.string(), r.mesh, format);
    const MeshSummary m = summarize_mesh_file(path.string());
    SCOPED_TRACE(path.string());
    EXPECT_EQ(m.vertices, r.metrics.vertices);
    EXPECT_EQ(m.triangles, r.metrics.triangles);
    EXPECT_TRUE(m.closed);
    EXPECT_TRUE(m.manifold);
    EXPECT_NEAR(m.volume, r.metrics.volume, 1e-5 * r.metrics.volume);
    if (format != MeshFormat::stl) {
      EXPECT_TRUE(m.has_normals);
    }
    if (format == MeshFormat::ply) {
      const auto& a = m.vertex_attributes;
      EXPECT_NE(std::find(a.begin(), a.end(), "velocity"), a.end());
    }
  }
  // glTF 2.0, not 1.0 (assimp's "glb" exporter id would write version 1).
  const std::string glb = bytes(dir / "sphere.glb");
  ASSERT_GE(glb.size(), 12u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  EXPECT_EQ(static_cast<int>(glb[4]), 2);
}

std::uint32_t u32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4); // the test hosts are little-endian, as GLB is
  return v;
}

// The GLB tait writes itself: container structure (glTF 2.0 specification, section 4.4), every
// accessor inside its bufferView and the buffer, and the _VELOCITY attribute holding the
// mesh's velocities bit for bit.
TEST(ReconstructExport, GlbIsWellFormedAndCarriesVelocity) {
  const cache::ParticleFrame frame = test::lattice_sphere(0.02, 8.0, kCentre);
  const SurfaceResult r = reconstruct_surface(frame, ReconstructionSettings{});
  ASSERT_GT(r.metrics.triangles, 0u);
  ASSERT_EQ(r.mesh.velocities.size(), r.mesh.positions.size());
  const fs::path path = scratch("glb") / "sphere.glb";
  export_mesh(path.string(), r.mesh, MeshFormat::glb);
  const std::string b = bytes(path);

  // Header and chunks.
  ASSERT_GE(b.size(), 28u);
  EXPECT_EQ(b.substr(0, 4), "glTF");
  EXPECT_EQ(u32(b, 4), 2u);
  EXPECT_EQ(u32(b, 8), b.size());
  const std::uint32_t json_length = u32(b, 12);
  EXPECT_EQ(b.substr(16, 4), "JSON");
  EXPECT_EQ(json_length % 4, 0u);
  ASSERT_LE(20 + json_length + 8, b.size());
  const std::size_t bin_at = 20 + json_length;
  const std::uint32_t bin_length = u32(b, bin_at);
  EXPECT_EQ(b.substr(bin_at + 4, 4), std::string("BIN\0", 4));
  EXPECT_EQ(bin_length % 4, 0u);
  EXPECT_EQ(bin_at + 8 + bin_length, b.size());
  const std::string bin = b.substr(bin_at + 8, bin_length);

  const auto doc = nlohmann::json::parse(b.substr(20, json_length));
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  ASSERT_EQ(doc["buffers"].size(), 1u);
  EXPECT_LE(doc["buffers"][0]["byteLength"].get<std::size_t>(), bin.size());
  EXPECT_FALSE(doc["buffers"][0].contains("uri")); // the GLB-stored buffer
  const std::size_t buffer_length = doc["buffers"][0]["byteLength"];
  for (const auto& view : doc["bufferViews"]) {
    const std::size_t offset = view.value("byteOffset", 0), length = view["byteLength"];
    EXPECT_EQ(offset % 4, 0u);
    EXPECT_LE(offset + length, buffer_length);
  }
  // Accessors: count matches the mesh, fits in its view.
  const std::size_t nv = r.mesh.positions.size();
  for (const auto& a : doc["accessors"]) {
    const auto& view = doc["bufferViews"][a["bufferView"].get<std::size_t>()];
    const std::size_t components = a["type"] == "VEC3" ? 3 : 1;
    EXPECT_EQ(a["componentType"].get<int>() == 5126 || a["componentType"].get<int>() == 5125, true);
    EXPECT_LE(a.value("byteOffset", 0) + a["count"].get<std::size_t>() * components * 4,
              view["byteLength"].get<std::size_t>());
  }
  ASSERT_EQ(doc["meshes"].size(), 1u);
  const auto& prim = doc["meshes"][0]["primitives"][0];
  EXPECT_EQ(prim.value("mode", 4), 4);
  const auto& attributes = prim["attributes"];
  ASSERT_TRUE(attributes.contains("POSITION"));
  ASSERT_TRUE(attributes.contains("NORMAL"));
  ASSERT_TRUE(attributes.contains("_VELOCITY"));
  const auto accessor = [&](const nlohmann::json& index) {
    return doc["accessors"][index.get<std::size_t>()];
  };
  const auto indices = accessor(prim["indices"]);
  EXPECT_EQ(indices["count"].get<std::size_t>(), 3 * r.mesh.triangles.size());
  EXPECT_EQ(indices["componentType"], 5125);
  EXPECT_EQ(indices["type"], "SCALAR");
  const auto position = accessor(attributes["POSITION"]);
  EXPECT_EQ(position["count"].get<std::size_t>(), nv);
  ASSERT_TRUE(position.contains("min") && position.contains("max"));
  for (const char* name : {"NORMAL", "_VELOCITY"}) {
    EXPECT_EQ(accessor(attributes[name])["count"].get<std::size_t>(), nv) << name;
    EXPECT_EQ(accessor(attributes[name])["type"], "VEC3") << name;
  }

  // Reads a float VEC3 accessor back from the BIN chunk.
  const auto read_vec3 = [&](const nlohmann::json& a) {
    const auto& view = doc["bufferViews"][a["bufferView"].get<std::size_t>()];
    const std::size_t at = view.value("byteOffset", 0) + a.value("byteOffset", 0);
    const std::size_t stride = view.value("byteStride", 12);
    std::vector<std::array<float, 3>> out(a["count"].get<std::size_t>());
    for (std::size_t v = 0; v < out.size(); ++v)
      std::memcpy(out[v].data(), bin.data() + at + v * stride, 12);
    return out;
  };
  const auto velocity = read_vec3(accessor(attributes["_VELOCITY"]));
  double speed = 0.0;
  for (std::size_t v = 0; v < nv; ++v) {
    for (int a = 0; a < 3; ++a)
      ASSERT_EQ(velocity[v][a], r.mesh.velocities[v][a]) << "vertex " << v;
    speed = std::max(speed, std::hypot(double(velocity[v][0]), double(velocity[v][2])));
  }
  EXPECT_GT(speed, 1.0); // the sphere rotates: the attribute is not all zeros
  // POSITION: the mesh's positions (as floats), min/max their bounds; indices the triangles.
  const auto positions = read_vec3(position);
  for (int a = 0; a < 3; ++a) {
    float lo = positions[0][a], hi = positions[0][a];
    for (std::size_t v = 0; v < nv; ++v) {
      ASSERT_EQ(positions[v][a], static_cast<float>(r.mesh.positions[v][a]));
      lo = std::min(lo, positions[v][a]);
      hi = std::max(hi, positions[v][a]);
    }
    EXPECT_EQ(position["min"][a].get<float>(), lo);
    EXPECT_EQ(position["max"][a].get<float>(), hi);
  }
  const auto& index_view = doc["bufferViews"][indices["bufferView"].get<std::size_t>()];
  const std::size_t index_at = index_view.value("byteOffset", 0) + indices.value("byteOffset", 0);
  for (std::size_t f = 0; f < r.mesh.triangles.size(); ++f)
    for (int k = 0; k < 3; ++k)
      ASSERT_EQ(u32(bin, index_at + 4 * (3 * f + k)), r.mesh.triangles[f][k]);

  // `tait info` reports the attribute.
  const MeshSummary m = summarize_mesh_file(path.string());
  EXPECT_NE(std::find(m.vertex_attributes.begin(), m.vertex_attributes.end(), "velocity"),
            m.vertex_attributes.end());
}

TEST(ReconstructExport, EmptyMeshGivesAValidGlb) {
  const fs::path path = scratch("glb_empty") / "empty.glb";
  export_mesh(path.string(), TriangleMesh{}, MeshFormat::glb);
  const std::string b = bytes(path);
  ASSERT_GE(b.size(), 20u);
  EXPECT_EQ(u32(b, 8), b.size());
  EXPECT_EQ(20 + u32(b, 12), b.size()); // JSON chunk only: no buffer
  const auto doc = nlohmann::json::parse(b.substr(20));
  EXPECT_EQ(doc["asset"]["version"], "2.0");
  EXPECT_FALSE(doc.contains("meshes"));
}

TEST(ReconstructExport, UnreadableMeshIsAnInputError) {
  const fs::path dir = scratch("unreadable");
  EXPECT_THROW(summarize_mesh_file((dir / "missing.glb").string()), InputError);
  std::ofstream((dir / "junk.ply").string()) << "this is not a mesh\n";
  EXPECT_THROW(summarize_mesh_file((dir / "junk.ply").string()), InputError);
}

TEST(ReconstructAttributes, VelocityIsInterpolatedFromTheParticles) {
  // Rigid rotation about the sphere's vertical axis: v = (k, 0, -i) per spacing offset, i.e.
  // v = omega x r with |v| = horizontal distance / dx. Check at the vertices.
  const double dx = 0.02;
  const cache::ParticleFrame frame = test::lattice_sphere(dx, 10.0, {0.0, 0.0, 0.0});
  const SurfaceResult r = reconstruct_surface(frame, ReconstructionSettings{});
  ASSERT_EQ(r.mesh.velocities.size(), r.mesh.positions.size());
  double err = 0.0;
  for (std::size_t v = 0; v < r.mesh.positions.size(); ++v) {
    const auto& p = r.mesh.positions[v];
    const double ex = p[2] / dx, ez = -p[0] / dx;
    err += std::pow(r.mesh.velocities[v][0] - ex, 2) + std::pow(r.mesh.velocities[v][2] - ez, 2) +
           std::pow(r.mesh.velocities[v][1], 2);
  }
  err = std::sqrt(err / r.mesh.positions.size());
  std::cout << "[velocity] RMS error " << err << " (speeds up to ~10.5)\n";
  EXPECT_LT(err, 1.0); // Shepard-type average over particles inside the surface: a bit slower
}

class ReconstructScale : public ::testing::TestWithParam<std::string> {};

TEST_P(ReconstructScale, ScaledSceneGivesTheScaledMesh) {
  ReconstructionSettings s;
  s.kernel = parse_kernel(GetParam());
  const double dx = 0.02;
  const SurfaceResult base = reconstruct_surface(test::lattice_sphere(dx, 12.0, kCentre), s);
  double extent = 0.0;
  for (const auto& p : base.mesh.positions)
    extent = std::max({extent, std::abs(p[0]), std::abs(p[1]), std::abs(p[2])});
  for (double factor : {10.0, 0.01}) {
    const std::array<double, 3> c{kCentre[0] * factor, kCentre[1] * factor, kCentre[2] * factor};
    const SurfaceResult scaled = reconstruct_surface(test::lattice_sphere(dx * factor, 12.0, c), s);
    ASSERT_EQ(scaled.mesh.positions.size(), base.mesh.positions.size()) << factor;
    ASSERT_EQ(scaled.mesh.triangles.size(), base.mesh.triangles.size()) << factor;
    double worst = 0.0;
    for (std::size_t v = 0; v < base.mesh.positions.size(); ++v)
      for (int a = 0; a < 3; ++a)
        worst = std::max(
            worst, std::abs(scaled.mesh.positions[v][a] / factor - base.mesh.positions[v][a]));
    std::cout << "[scale " << to_string(s.kernel) << " x" << factor << "] worst vertex difference "
              << worst / extent << " of the extent\n";
    EXPECT_LT(worst, 1e-4 * extent) << factor;
    EXPECT_EQ(scaled.metrics.closed, base.metrics.closed);
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, ReconstructScale, ::testing::Values("iso", "aniso"));

class ReconstructDeterminism : public ::testing::TestWithParam<std::string> {};

TEST_P(ReconstructDeterminism, SameBytesWithOneAndTwoThreads) {
  cache::ParticleFrame frame = test::jittered_box(0.02, 20, 14, 18, 0.25, 11);
  for (std::size_t i = 0; i < frame.size(); ++i)
    frame.velocity[i] = {float(i % 7), 0.5f, -1.0f};
  ReconstructionSettings s;
  s.kernel = parse_kernel(GetParam());
  const fs::path dir = scratch("threads_" + to_string(s.kernel));
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    const SurfaceResult r = reconstruct_surface(frame, s);
    export_mesh((dir / ("t" + std::to_string(threads) + ".ply")).string(), r.mesh, MeshFormat::ply);
    export_mesh((dir / ("t" + std::to_string(threads) + ".glb")).string(), r.mesh, MeshFormat::glb);
  }
  EXPECT_EQ(bytes(dir / "t1.ply"), bytes(dir / "t2.ply"));
  EXPECT_EQ(bytes(dir / "t1.glb"), bytes(dir / "t2.glb"));
  EXPECT_GT(bytes(dir / "t1.ply").size(), 1000u);
}

INSTANTIATE_TEST_SUITE_P(Kernels, ReconstructDeterminism, ::testing::Values("iso", "aniso"));

TEST(ReconstructFrameJob, WritesMeshAndFieldAndResumes) {
  const fs::path dir = scratch("job");
  cache::ParticleFrame frame = test::lattice_sphere(0.02, 6.0, kCentre);
  frame.meta.frame = 3;
  const std::string in = (dir / cache::frame_file_name(3)).string();
  cache::write_frame(in, frame);
  FrameJob job;
  job.frame = 3;
  job.input = in;
  job.output = (dir / "frame_00003.glb").string();
  job.field_output = (dir / "frame_00003_field.vdb").string();
  EXPECT_FALSE(output_is_current(job));
  const FrameOutcome o = run_frame_job(job, ReconstructionSettings{});
  EXPECT_EQ(o.particles, frame.size());
  EXPECT_TRUE(o.metrics.closed);
  EXPECT_TRUE(fs::exists(job.output));
  EXPECT_TRUE(fs::exists(job.field_output));
  EXPECT_TRUE(output_is_current(job));
  // Only whole files: no temporaries left behind.
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

} // namespace
} // namespace tait::reconstruct
