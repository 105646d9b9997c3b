// The particle cache: round trips, metadata, faults (truncation, wrong files, interrupted writes).
#include <gtest/gtest.h>

#include <signal.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <tbb/global_control.h>

#include "tait/atomic_file.h"
#include "tait/cache/frame.h"
#include "test_support.h"

namespace tait {
namespace {

namespace fs = std::filesystem;
using cache::ParticleFrame;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Positions within 1e-6 of the spacing (the bound), all other attributes exact.
void expect_same_particles(const ParticleFrame& written, const ParticleFrame& read) {
  ASSERT_EQ(read.size(), written.size());
  const double tolerance = 1e-6 * written.meta.particle_spacing;
  double worst = 0;
  for (std::size_t i = 0; i < written.size(); ++i) {
    ASSERT_EQ(read.id[i], written.id[i]) << "at " << i;
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, std::abs(read.position[i][c] - written.position[i][c]));
      ASSERT_EQ(read.velocity[i][c], written.velocity[i][c]) << "particle " << i;
    }
    ASSERT_EQ(read.density[i], written.density[i]) << "particle " << i;
    ASSERT_EQ(read.pressure[i], written.pressure[i]) << "particle " << i;
  }
  EXPECT_LE(worst, tolerance);
}

class RoundTrip : public ::testing::TestWithParam<std::size_t> {};

TEST_P(RoundTrip, PositionsWithinMicroSpacingOtherAttributesExact) {
  test::ScratchDir dir("roundtrip");
  const std::size_t n = GetParam();
  ParticleFrame frame = test::random_frame(n);
  // Store in shuffled id order: the reader must give them back in id order.
  std::vector<std::int32_t> ids(frame.id);
  std::mt19937 rng(7);
  std::shuffle(ids.begin(), ids.end(), rng);
  ParticleFrame shuffled = frame;
  for (std::size_t i = 0; i < n; ++i) {
    const auto j = static_cast<std::size_t>(ids[i]);
    shuffled.position[i] = frame.position[j];
    shuffled.velocity[i] = frame.velocity[j];
    shuffled.density[i] = frame.density[j];
    shuffled.pressure[i] = frame.pressure[j];
    shuffled.id[i] = frame.id[j];
  }
  const std::string path = dir.file(cache::frame_file_name(3));
  cache::write_frame(path, shuffled);
  const ParticleFrame back = cache::read_frame(path);
  expect_same_particles(frame, back);
  const auto [meta, count] = cache::read_frame_header(path);
  EXPECT_EQ(count, n);
  EXPECT_EQ(meta.frame, 42);
}

INSTANTIATE_TEST_SUITE_P(Sizes, RoundTrip, ::testing::Values(0, 1, 7, 1000000));

TEST(Cache, MetadataPreserved) {
  test::ScratchDir dir("metadata");
  ParticleFrame frame = test::random_frame(100);
  frame.meta.frame = 1234;
  frame.meta.time = 12.340000000000001;
  frame.meta.particle_mass = 1.2345678901234567e-3;
  frame.meta.rest_density = 998.2;
  frame.meta.particle_spacing = 0.0125;
  frame.meta.support_radius = 0.025;
  frame.meta.kernel = "poly6_spiky_viscosity";
  frame.meta.scene_name = "corner dam break";
  frame.meta.scene_hash = "fnv1a64:deadbeefcafef00d";
  const std::string path = dir.file("frame_01234.vdb");
  cache::write_frame(path, frame);
  const ParticleFrame back = cache::read_frame(path);
  EXPECT_EQ(back.meta.format_version, cache::kFormatVersion);
  EXPECT_EQ(back.meta.frame, frame.meta.frame);
  EXPECT_EQ(back.meta.time, frame.meta.time);
  EXPECT_EQ(back.meta.particle_mass, frame.meta.particle_mass);
  EXPECT_EQ(back.meta.rest_density, frame.meta.rest_density);
  EXPECT_EQ(back.meta.particle_spacing, frame.meta.particle_spacing);
  EXPECT_EQ(back.meta.support_radius, frame.meta.support_radius);
  EXPECT_EQ(back.meta.kernel, frame.meta.kernel);
  EXPECT_EQ(back.meta.scene_name, frame.meta.scene_name);
  EXPECT_EQ(back.meta.scene_hash, frame.meta.scene_hash);
}

TEST(Cache, FarFromOriginKeepsPrecision) {
  // 10 km from the origin: voxel-relative float offsets keep positions at the micro-spacing level.
  test::ScratchDir dir("far");
  const ParticleFrame frame = test::random_frame(5000, 0.01, {10000.0, -2500.0, 10000.0});
  const std::string path = dir.file("frame_00000.vdb");
  cache::write_frame(path, frame);
  expect_same_particles(frame, cache::read_frame(path));
}

TEST(Cache, GridIsReadableByPlainOpenVDB) {
  // Houdini and vdb_print see a PointDataGrid named "particles" with the contract's attributes.
  test::ScratchDir dir("plain");
  const std::string path = dir.file("frame_00000.vdb");
  cache::write_frame(path, test::random_frame(50));
  openvdb::initialize();
  openvdb::io::File file(path);
  file.open();
  auto base = file.readGrid("particles");
  auto grid = openvdb::gridPtrCast<openvdb::points::PointDataGrid>(base);
  ASSERT_TRUE(grid);
  auto leaf = grid->tree().cbeginLeaf();
  ASSERT_TRUE(leaf);
  const auto& descriptor = leaf->attributeSet().descriptor();
  for (const char* name : {"P", "v", "rho", "p", "id"})
    EXPECT_NE(descriptor.find(name), openvdb::points::AttributeSet::INVALID_POS) << name;
}

TEST(Cache, IdenticalBytesForOneAndTwoThreads) {
  test::ScratchDir dir("threads");
  const ParticleFrame frame = test::random_frame(200000);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    cache::write_frame(dir.file("frame_00001.vdb"), frame);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    cache::write_frame(dir.file("frame_00002.vdb"), frame);
  }
  EXPECT_EQ(read_bytes(dir.file("frame_00001.vdb")), read_bytes(dir.file("frame_00002.vdb")));
}

TEST(Cache, TruncatedFileIsAClearErrorAtEveryLength) {
  test::ScratchDir dir("truncated");
  const std::string whole = dir.file("frame_00000.vdb");
  cache::write_frame(whole, test::random_frame(20000));
  const std::string bytes = read_bytes(whole);
  ASSERT_GT(bytes.size(), 1000u);
  const std::string cut = dir.file("frame_00001.vdb");
  for (double fraction : {0.0, 0.001, 0.01, 0.1, 0.25, 0.5, 0.75, 0.9, 0.99, 0.999}) {
    const auto length = static_cast<std::size_t>(fraction * bytes.size());
    {
      std::ofstream out(cut, std::ios::binary | std::ios::trunc);
      out.write(bytes.data(), static_cast<std::streamsize>(length));
    }
    try {
      cache::read_frame(cut);
      ADD_FAILURE() << "a file truncated to " << length << " of " << bytes.size()
                    << " bytes was accepted";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(cut), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
    }
  }
}

TEST(Cache, NotACacheIsAClearError) {
  test::ScratchDir dir("notcache");
  const std::string text = dir.file("frame_00000.vdb");
  write_file_atomically(text, "this is not an OpenVDB file\n");
  EXPECT_THROW(cache::read_frame(text), InputError);
  EXPECT_THROW(cache::read_frame(dir.file("missing.vdb")), InputError);

  // A valid VDB file without tait's magic (a plain FloatGrid called "particles").
  openvdb::initialize();
  const std::string other = dir.file("frame_00001.vdb");
  auto grid = openvdb::FloatGrid::create();
  grid->setName("particles");
  openvdb::io::File(other).write({grid});
  try {
    cache::read_frame(other);
    ADD_FAILURE() << "a FloatGrid was accepted as a cache";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("PointDataGrid"), std::string::npos) << e.what();
  }
}

TEST(Cache, NonFiniteValuesAreNeverWritten) {
  test::ScratchDir dir("nan");
  ParticleFrame frame = test::random_frame(10);
  frame.velocity[4][1] = std::nanf("");
  const std::string path = dir.file("frame_00000.vdb");
  try {
    cache::write_frame(path, frame);
    ADD_FAILURE() << "a NaN velocity was written";
  } catch (const RunError& e) {
    EXPECT_NE(std::string(e.what()).find("'v' of particle id 4"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(Cache, InterruptedWriteLeavesNoFrame) {
  test::ScratchDir dir("interrupted");
  const std::string path = dir.file("frame_00007.vdb");
  cache::WriteSettings settings;
  std::string seen_temporary;
  settings.before_rename = [&](const std::string& temporary) {
    seen_temporary = temporary;
    EXPECT_TRUE(fs::exists(temporary));
    throw RunError("simulated failure before rename");
  };
  EXPECT_THROW(cache::write_frame(path, test::random_frame(1000), settings), RunError);
  EXPECT_FALSE(seen_temporary.empty());
  EXPECT_FALSE(fs::exists(seen_temporary)) << "temporary file left behind";
  EXPECT_TRUE(cache::list_frames(dir.path().string()).empty());
}

TEST(CacheDeathTest, KilledBeforeRenameLeavesNoFrame) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  test::ScratchDir dir("killed");
  const std::string path = dir.file("frame_00000.vdb");
  EXPECT_EXIT(
      {
        cache::WriteSettings settings;
        settings.before_rename = [](const std::string&) { raise(SIGKILL); };
        cache::write_frame(path, test::random_frame(1000), settings);
      },
      ::testing::KilledBySignal(SIGKILL), "");
  EXPECT_TRUE(cache::list_frames(dir.path().string()).empty());
  // The killed process may leave its hidden temporary file; it never looks like a frame.
  for (const auto& entry : fs::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string().rfind('.', 0), 0u) << entry.path();
}

TEST(Cache, ListFramesSortsByIndexAndIgnoresOtherFiles) {
  test::ScratchDir dir("list");
  const ParticleFrame frame = test::random_frame(3);
  for (int f : {10, 2, 0})
    cache::write_frame(dir.file(cache::frame_file_name(f)), frame);
  write_file_atomically(dir.file("run.json"), "{}");
  write_file_atomically(dir.file(".frame_00003.vdb.tmp.1"), "partial");
  const auto frames = cache::list_frames(dir.path().string());
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].first, 0);
  EXPECT_EQ(frames[1].first, 2);
  EXPECT_EQ(frames[2].first, 10);
  EXPECT_EQ(cache::frame_file_name(7), "frame_00007.vdb");
}

TEST(Cache, VdbPrintListsTheFile) {
  if (std::system("command -v vdb_print > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "vdb_print (libopenvdb-tools) not installed";
  test::ScratchDir dir("vdbprint");
  const std::string path = dir.file("frame_00000.vdb");
  cache::write_frame(path, test::random_frame(1000));
  const std::string listing = dir.file("listing.txt");
  ASSERT_EQ(std::system(("vdb_print -l '" + path + "' > '" + listing + "' 2>&1").c_str()), 0);
  const std::string text = read_bytes(listing);
  EXPECT_NE(text.find("particles"), std::string::npos) << text;
  EXPECT_NE(text.find("ptdataidx"), std::string::npos) << text; // PointDataGrid value type
}

} // namespace
} // namespace tait

namespace tait {
namespace {

// Inputs the fuzzer (scripts/fuzz) found; each must stay a clean InputError.
TEST(CacheFuzzFindings, DamagedBloscSizeIsAnInputError) {
  // A cache whose blosc block header claims 0x62d000136400 bytes: OpenVDB would allocate that
  // much from the damaged size.
  const std::string path =
      std::string(TAIT_SOURCE_DIR) + "/tests/data/fuzz/cache_reader_huge_blosc_size.vdb";
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_THROW(cache::read_frame(path), InputError);
}

TEST(CacheFuzzFindings, DamagedGridMetadataLengthIsRefusedBeforeOpenVdbReads) {
  // A cache whose grid metadata entry 'file_compression' claims a type name of 1.9e9 bytes:
  // OpenVDB allocated and read that much (24 s, mostly page faults) before refusing it. The
  // layout check refuses it first, naming the field.
  const std::string path =
      std::string(TAIT_SOURCE_DIR) + "/tests/data/fuzz/cache_reader_damaged_grid_metadata.vdb";
  ASSERT_TRUE(std::filesystem::exists(path));
  try {
    cache::read_frame(path);
    ADD_FAILURE() << "read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("grid metadata type too long"), std::string::npos)
        << e.what();
  }
}

} // namespace
} // namespace tait
