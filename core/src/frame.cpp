#include "tait/cache/frame.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numeric>
#include <regex>

#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>
#include <openvdb/points/PointConversion.h>
#include <openvdb/points/PointCount.h>
#include <openvdb/points/PointDataGrid.h>
#include <openvdb/tools/PointIndexGrid.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "tait/atomic_file.h"

namespace tait::cache {
namespace {

namespace fs = std::filesystem;
namespace vp = openvdb::points;

// Metadata keys (docs/architecture.md, "The contracts"). Part of the format: renaming one is a
// version bump.
constexpr const char* kKeyMagic = "tait_format";
constexpr const char* kKeyVersion = "tait_format_version";
constexpr const char* kKeyFrame = "frame";
constexpr const char* kKeyTime = "time";
constexpr const char* kKeyMass = "particle_mass";
constexpr const char* kKeyRestDensity = "rest_density";
constexpr const char* kKeySpacing = "particle_spacing";
constexpr const char* kKeySupport = "support_radius";
constexpr const char* kKeyKernel = "kernel";
constexpr const char* kKeyScene = "scene_name";
constexpr const char* kKeySceneHash = "scene_hash";
constexpr const char* kKeyCount = "particle_count";

// Fallback voxel size when a frame carries no spacing (an imported point set), m.
constexpr double kFallbackVoxelSize = 0.1;

void initialise_openvdb() {
  openvdb::initialize();
} // idempotent and thread-safe in OpenVDB 10

template <typename T> bool all_finite(const T& value) {
  if constexpr (std::is_floating_point_v<T>) {
    return std::isfinite(value);
  } else {
    for (auto component : value)
      if (!std::isfinite(component)) return false;
    return true;
  }
}

// Index of the first non-finite entry, or npos.
template <typename T> std::size_t first_non_finite(const std::vector<T>& values) {
  for (std::size_t i = 0; i < values.size(); ++i)
    if (!all_finite(values[i])) return i;
  return std::string::npos;
}

// "attribute 'v' of particle id 17 is not finite", or empty when every value is finite.
std::string describe_non_finite(const ParticleFrame& frame) {
  auto describe = [&](const char* attribute, std::size_t i) {
    return std::string("attribute '") + attribute + "' of particle id " +
           std::to_string(frame.id[i]) + " is not finite";
  };
  if (auto i = first_non_finite(frame.position); i != std::string::npos) return describe("P", i);
  if (auto i = first_non_finite(frame.velocity); i != std::string::npos) return describe("v", i);
  if (auto i = first_non_finite(frame.density); i != std::string::npos) return describe("rho", i);
  if (auto i = first_non_finite(frame.pressure); i != std::string::npos) return describe("p", i);
  return {};
}

// Adapts a std::vector of 3-arrays to OpenVDB's PointAttributeVector interface.
template <typename Array3> class AttributeList {
public:
  using value_type = openvdb::math::Vec3<typename Array3::value_type>;
  using PosType = value_type;
  explicit AttributeList(const std::vector<Array3>& data) : data_(data) {}
  std::size_t size() const { return data_.size(); }
  void getPos(std::size_t n, PosType& xyz) const { get(xyz, n); }
  void get(value_type& value, std::size_t n) const {
    value = value_type(data_[n][0], data_[n][1], data_[n][2]);
  }
  void get(value_type& value, std::size_t n, openvdb::Index) const { get(value, n); }

private:
  const std::vector<Array3>& data_;
};

template <typename Scalar> class ScalarList {
public:
  using value_type = Scalar;
  explicit ScalarList(const std::vector<Scalar>& data) : data_(data) {}
  std::size_t size() const { return data_.size(); }
  void get(value_type& value, std::size_t n) const { value = data_[n]; }
  void get(value_type& value, std::size_t n, openvdb::Index) const { value = data_[n]; }

private:
  const std::vector<Scalar>& data_;
};

// ---- The file's own layout (OpenVDB io::File, file format version 224 and later):
//   int64 magic 0x56444220, uint32 file version, uint32 x2 library version, uint8 has-offsets,
//   36-char UUID, file metadata (int32 count, then per entry: string name, string type,
//   uint32 size, bytes), int32 grid count, then per grid a descriptor: string name, string type,
//   string instance parent, int64 grid, block and end offsets. Strings are uint32 length + chars.
// OpenVDB trusts these numbers when it reads; checking them first turns a truncated file into a
// clear error instead of a huge allocation from a size read out of the missing part.
constexpr std::int64_t kVdbMagic = 0x56444220;
constexpr std::size_t kUuidOffset = 8 + 4 + 4 + 4 + 1;
constexpr std::size_t kUuidLength = 36;

struct VdbLayout {
  std::size_t file_size = 0;
  struct Grid {
    std::string name;
    std::int64_t begin = 0, block = 0, end = 0;
  };
  std::vector<Grid> grids;
};

class ByteReader {
public:
  ByteReader(const std::string& path, std::ifstream& in) : path_(path), in_(in) {}
  template <typename T> T value(const char* what) {
    T v{};
    if (!in_.read(reinterpret_cast<char*>(&v), sizeof(T)))
      throw InputError(path_ + ": file truncated in its header (" + what + ")");
    return v;
  }
  std::string text(const char* what, std::size_t limit) {
    const auto length = value<std::uint32_t>(what);
    if (length > limit) throw InputError(path_ + ": not a valid VDB file (" + what + " too long)");
    std::string s(length, '\0');
    if (length > 0 && !in_.read(s.data(), length))
      throw InputError(path_ + ": file truncated in its header (" + what + ")");
    return s;
  }
  void skip(std::size_t n, const char* what) {
    in_.seekg(static_cast<std::streamoff>(n), std::ios::cur);
    if (!in_) throw InputError(path_ + ": file truncated in its header (" + what + ")");
  }

private:
  const std::string& path_;
  std::ifstream& in_;
};

// Names, type names and metadata values in a tait cache are short; anything longer is damage.
constexpr std::size_t kMaxHeaderString = 1 << 16;

VdbLayout read_layout(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open cache file");
  VdbLayout layout;
  in.seekg(0, std::ios::end);
  layout.file_size = static_cast<std::size_t>(in.tellg());
  in.seekg(0);
  ByteReader read(path, in);
  if (layout.file_size < 8 || read.value<std::int64_t>("magic") != kVdbMagic)
    throw InputError(path + ": not an OpenVDB file (wrong magic number)");
  const auto version = read.value<std::uint32_t>("file version");
  if (version < 222)
    throw InputError(path + ": OpenVDB file version " + std::to_string(version) +
                     " is too old for a tait cache");
  read.skip(8 + 1 + kUuidLength, "library version and UUID");
  const auto meta_count = read.value<std::int32_t>("file metadata count");
  if (meta_count < 0 || meta_count > 4096) throw InputError(path + ": damaged file metadata");
  for (int i = 0; i < meta_count; ++i) {
    read.text("metadata name", kMaxHeaderString);
    read.text("metadata type", kMaxHeaderString);
    read.skip(read.value<std::uint32_t>("metadata size"), "metadata value");
  }
  const auto grid_count = read.value<std::int32_t>("grid count");
  if (grid_count < 0 || grid_count > 4096) throw InputError(path + ": damaged grid count");
  for (int g = 0; g < grid_count; ++g) {
    VdbLayout::Grid grid;
    grid.name = read.text("grid name", kMaxHeaderString);
    read.text("grid type", kMaxHeaderString);
    read.text("instance parent", kMaxHeaderString);
    grid.begin = read.value<std::int64_t>("grid offset");
    grid.block = read.value<std::int64_t>("block offset");
    grid.end = read.value<std::int64_t>("end offset");
    if (grid.end > static_cast<std::int64_t>(layout.file_size))
      throw InputError(path + ": file truncated: grid '" + grid.name + "' ends at byte " +
                       std::to_string(grid.end) + " but the file has " +
                       std::to_string(layout.file_size) + " bytes");
    // A grid's data starts after its descriptor; all-zero offsets are what OpenVDB leaves when
    // the offsets could not be written back (a write that failed part-way).
    const std::int64_t descriptor_end = static_cast<std::int64_t>(in.tellg());
    if (grid.begin < descriptor_end || grid.block < grid.begin || grid.end < grid.block)
      throw InputError(path + ": damaged offsets for grid '" + grid.name + "'");
    // The grid's own metadata (uint32 compression flags, then entries as the file's) sits
    // between its descriptor and its block offset; a damaged length there made OpenVDB
    // allocate and read gigabytes (a fuzzed frame took 24 s to be refused).
    in.seekg(grid.begin);
    read.value<std::uint32_t>("grid compression");
    const auto grid_meta_count = read.value<std::int32_t>("grid metadata count");
    if (grid_meta_count < 0 || grid_meta_count > 4096)
      throw InputError(path + ": damaged metadata of grid '" + grid.name + "'");
    const std::size_t grid_meta_limit = static_cast<std::size_t>(grid.block - grid.begin);
    for (int i = 0; i < grid_meta_count; ++i) {
      read.text("grid metadata name", std::min(kMaxHeaderString, grid_meta_limit));
      read.text("grid metadata type", std::min(kMaxHeaderString, grid_meta_limit));
      const auto size = read.value<std::uint32_t>("grid metadata size");
      if (size > grid_meta_limit)
        throw InputError(path + ": damaged metadata of grid '" + grid.name + "' (entry " +
                         std::to_string(i) + " claims " + std::to_string(size) + " bytes)");
      read.skip(size, "grid metadata value");
    }
    if (static_cast<std::int64_t>(in.tellg()) > grid.block)
      throw InputError(path + ": damaged metadata of grid '" + grid.name +
                       "' (runs past its data)");
    layout.grids.push_back(grid);
    in.seekg(grid.end); // descriptors follow each grid's data
    if (!in) throw InputError(path + ": file truncated after grid '" + grid.name + "'");
  }
  return layout;
}

// A 64-bit hash of everything a frame file is made from (attributes, metadata, voxel size).
// Word-wise mixing (splitmix64 finaliser): about 1 ns per particle attribute.
class ContentHash {
public:
  void add_bytes(const void* data, std::size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    std::size_t i = 0;
    for (; i + 8 <= size; i += 8) {
      std::uint64_t word;
      std::memcpy(&word, bytes + i, 8);
      mix(word);
    }
    std::uint64_t tail = size;
    for (; i < size; ++i)
      tail = (tail << 8) | bytes[i];
    mix(tail);
  }
  template <typename T> void add(const std::vector<T>& values) {
    add_bytes(values.data(), values.size() * sizeof(T));
  }
  void add(const std::string& text) { add_bytes(text.data(), text.size()); }
  template <typename T> void add_value(T value) { add_bytes(&value, sizeof value); }
  std::uint64_t first() const { return state_; }
  std::uint64_t second() const { return finalise(state_ ^ 0x9e3779b97f4a7c15ULL); }

private:
  static std::uint64_t finalise(std::uint64_t z) {
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  void mix(std::uint64_t word) { state_ = finalise(state_ ^ word) + 0x9e3779b97f4a7c15ULL; }
  std::uint64_t state_ = 0x243f6a8885a308d3ULL;
};

void hash_frame(const ParticleFrame& frame, double voxel_size, ContentHash& hash) {
  hash.add(frame.position);
  hash.add(frame.velocity);
  hash.add(frame.density);
  hash.add(frame.pressure);
  hash.add(frame.id);
  const FrameMetadata& m = frame.meta;
  for (double v :
       {m.time, m.particle_mass, m.rest_density, m.particle_spacing, m.support_radius, voxel_size})
    hash.add_value(v);
  hash.add_value(m.frame);
  hash.add(m.kernel);
  hash.add(m.scene_name);
  hash.add(m.scene_hash);
}

// OpenVDB stamps every file with a random UUID; tait replaces it with one derived from the
// frame's contents, so the same frame gives the same bytes (determinism tests, rsync,
// render-farm caches) and a changed frame a different UUID (what readers that cache by UUID
// rely on). Formatted as an RFC 9562 version-8 (custom) UUID.
void stamp_uuid(const std::string& path, const ContentHash& hash) {
  const std::uint64_t h1 = hash.first(), h2 = hash.second();
  char uuid[kUuidLength + 1];
  std::snprintf(uuid, sizeof uuid, "%08x-%04x-8%03x-%04x-%012llx", static_cast<unsigned>(h1 >> 32),
                static_cast<unsigned>((h1 >> 16) & 0xffff), static_cast<unsigned>(h1 & 0xfff),
                static_cast<unsigned>(0x8000 | ((h2 >> 48) & 0x3fff)),
                static_cast<unsigned long long>(h2 & 0xffffffffffffULL));
  std::fstream file(path, std::ios::binary | std::ios::in | std::ios::out);
  char existing[kUuidLength];
  file.seekg(static_cast<std::streamoff>(kUuidOffset));
  // Only overwrite what is where OpenVDB puts its UUID (36 chars with dashes at 8, 13, 18, 23).
  if (!file.read(existing, kUuidLength) || existing[8] != '-' || existing[13] != '-' ||
      existing[18] != '-' || existing[23] != '-')
    throw RunError(path + ": unexpected OpenVDB file layout (no UUID at byte 21)");
  file.seekp(static_cast<std::streamoff>(kUuidOffset));
  file.write(uuid, kUuidLength);
  if (!file) throw RunError(path + ": cannot finalise cache file");
}

// OpenVDB's io::File::write does not check its stream: a disk that fills up, a quota or a
// file-size limit leaves a short file and no error. The layout of a whole file ends exactly
// where its last grid ends, with every offset filled in; anything else is an incomplete write.
void verify_written(const std::string& path, const std::string& temporary) {
  VdbLayout layout;
  try {
    layout = read_layout(temporary);
  } catch (const InputError&) {
    layout.grids.clear();
  }
  const bool whole = !layout.grids.empty() &&
                     layout.grids.back().end == static_cast<std::int64_t>(layout.file_size);
  std::error_code ec;
  const auto size = fs::file_size(temporary, ec);
  if (!whole)
    throw RunError(path + ": cannot write cache frame: the file came out incomplete (" +
                   std::to_string(ec ? 0 : size) +
                   " bytes written; disk full, quota or file-size limit?)");
}

openvdb::GridPtrVecPtr read_grids(const std::string& path, bool metadata_only) {
  initialise_openvdb();
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw InputError(path + ": no such cache file");
  read_layout(path); // throws a clear InputError for truncated or foreign files
  try {
    openvdb::io::File file(path);
    // Delayed loading memory-maps the file and reads leaves later, where a truncated file would
    // fail far from here; reading everything now turns truncation into an error at open.
    file.open(/*delayLoad=*/false);
    openvdb::GridPtrVecPtr grids = metadata_only ? file.readAllGridMetadata() : file.getGrids();
    file.close();
    return grids;
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable OpenVDB file (" + std::string(e.what()) + ")");
  }
}

vp::PointDataGrid::Ptr find_particles(const std::string& path,
                                      const openvdb::GridPtrVecPtr& grids) {
  for (const auto& base : *grids) {
    if (base->getName() != kGridName) continue;
    auto grid = openvdb::gridPtrCast<vp::PointDataGrid>(base);
    if (!grid) throw InputError(path + ": grid 'particles' is not a PointDataGrid");
    return grid;
  }
  throw InputError(path + ": not a tait cache (no PointDataGrid named 'particles')");
}

template <typename MetaT, typename T>
T required_meta(const std::string& path, const openvdb::GridBase& grid, const char* key) {
  auto meta = grid.getMetadata<MetaT>(key);
  if (!meta) throw InputError(path + ": metadata '" + key + "' is missing or of the wrong type");
  return static_cast<T>(meta->value());
}

FrameMetadata parse_metadata(const std::string& path, const openvdb::GridBase& grid) {
  auto magic = grid.getMetadata<openvdb::StringMetadata>(kKeyMagic);
  if (!magic || magic->value() != kFormatMagic)
    throw InputError(path + ": not a tait cache (metadata '" + kKeyMagic + "' is not '" +
                     kFormatMagic + "')");
  FrameMetadata meta;
  meta.format_version = required_meta<openvdb::Int32Metadata, int>(path, grid, kKeyVersion);
  if (meta.format_version != kFormatVersion)
    throw InputError(path + ": cache format version " + std::to_string(meta.format_version) +
                     " is not supported (this tait reads version " +
                     std::to_string(kFormatVersion) + ")");
  meta.frame = required_meta<openvdb::Int32Metadata, int>(path, grid, kKeyFrame);
  meta.time = required_meta<openvdb::DoubleMetadata, double>(path, grid, kKeyTime);
  meta.particle_mass = required_meta<openvdb::DoubleMetadata, double>(path, grid, kKeyMass);
  meta.rest_density = required_meta<openvdb::DoubleMetadata, double>(path, grid, kKeyRestDensity);
  meta.particle_spacing = required_meta<openvdb::DoubleMetadata, double>(path, grid, kKeySpacing);
  meta.support_radius = required_meta<openvdb::DoubleMetadata, double>(path, grid, kKeySupport);
  meta.kernel = required_meta<openvdb::StringMetadata, std::string>(path, grid, kKeyKernel);
  meta.scene_name = required_meta<openvdb::StringMetadata, std::string>(path, grid, kKeyScene);
  meta.scene_hash = required_meta<openvdb::StringMetadata, std::string>(path, grid, kKeySceneHash);
  return meta;
}

template <typename T>
void require_attribute(const std::string& path, const vp::AttributeSet::Descriptor& descriptor,
                       const char* name) {
  const std::size_t index = descriptor.find(name);
  if (index == vp::AttributeSet::INVALID_POS)
    throw InputError(path + ": attribute '" + name + "' is missing");
  if (descriptor.valueType(index) != openvdb::typeNameAsString<T>())
    throw InputError(path + ": attribute '" + name + "' has type " + descriptor.valueType(index) +
                     ", expected " + openvdb::typeNameAsString<T>());
}

} // namespace

void ParticleFrame::resize(std::size_t n) {
  position.resize(n);
  velocity.resize(n);
  density.resize(n);
  pressure.resize(n);
  id.resize(n);
}

void ParticleFrame::check_consistent(const std::string& where) const {
  const std::size_t n = position.size();
  auto check = [&](std::size_t size, const char* name, bool optional) {
    if (size == n || (optional && size == 0)) return;
    throw InputError(where + ": attribute '" + name + "' has " + std::to_string(size) +
                     " values for " + std::to_string(n) + " particles");
  };
  check(id.size(), "id", false);
  check(velocity.size(), "v", true);
  check(density.size(), "rho", true);
  check(pressure.size(), "p", true);
}

std::string frame_file_name(int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.vdb", frame);
  return name;
}

std::vector<std::pair<int, std::string>> list_frames(const std::string& directory) {
  std::vector<std::pair<int, std::string>> frames;
  std::error_code ec;
  if (!fs::is_directory(directory, ec)) throw InputError(directory + ": not a folder");
  static const std::regex pattern(R"(frame_(\d{5,})\.vdb)");
  for (const auto& entry : fs::directory_iterator(directory)) {
    std::smatch match;
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && std::regex_match(name, match, pattern))
      frames.emplace_back(std::stoi(match[1].str()), entry.path().string());
  }
  std::sort(frames.begin(), frames.end());
  return frames;
}

void write_frame(const std::string& path, const ParticleFrame& frame,
                 const WriteSettings& settings) {
  initialise_openvdb();
  frame.check_consistent(path);
  if (frame.velocity.empty() || frame.density.empty() || frame.pressure.empty()) {
    if (frame.size() > 0)
      throw InputError(path + ": a cache frame needs v, rho and p for every particle");
  }
  if (const std::string fault = describe_non_finite(frame); !fault.empty())
    throw RunError(path + ": frame " + std::to_string(frame.meta.frame) + ": " + fault +
                   "; the frame is not written");

  double voxel_size = settings.voxel_size;
  if (voxel_size <= 0.0)
    voxel_size = frame.meta.particle_spacing > 0.0 ? kVoxelsPerSpacing * frame.meta.particle_spacing
                                                   : kFallbackVoxelSize;
  auto transform = openvdb::math::Transform::createLinearTransform(voxel_size);

  const AttributeList<Vec3d> positions(frame.position);
  auto index_grid =
      openvdb::tools::createPointIndexGrid<openvdb::tools::PointIndexGrid>(positions, *transform);
  // Positions as full 32-bit float offsets within their voxel (NullCodec): 16-bit fixed point
  // would quantise to voxel/65536 = 3e-5 spacings (too coarse for resumable, bit-exact caches),
  // float gives about 6e-8 voxels at any distance from the origin, for 12 bytes a particle.
  auto grid =
      vp::createPointDataGrid<vp::NullCodec, vp::PointDataGrid>(*index_grid, positions, *transform);
  grid->setName(kGridName);
  auto& tree = grid->tree();
  const auto& index_tree = index_grid->tree();
  if (frame.size() > 0) {
    vp::appendAttribute<openvdb::Vec3f>(tree, "v");
    vp::appendAttribute<float>(tree, "rho");
    vp::appendAttribute<float>(tree, "p");
    vp::appendAttribute<int32_t>(tree, "id");
    vp::populateAttribute(tree, index_tree, "v", AttributeList<Vec3f>(frame.velocity));
    vp::populateAttribute(tree, index_tree, "rho", ScalarList<float>(frame.density));
    vp::populateAttribute(tree, index_tree, "p", ScalarList<float>(frame.pressure));
    vp::populateAttribute(tree, index_tree, "id", ScalarList<int32_t>(frame.id));
  }

  const FrameMetadata& m = frame.meta;
  grid->insertMeta(kKeyMagic, openvdb::StringMetadata(kFormatMagic));
  grid->insertMeta(kKeyVersion, openvdb::Int32Metadata(kFormatVersion));
  grid->insertMeta(kKeyFrame, openvdb::Int32Metadata(m.frame));
  grid->insertMeta(kKeyTime, openvdb::DoubleMetadata(m.time));
  grid->insertMeta(kKeyMass, openvdb::DoubleMetadata(m.particle_mass));
  grid->insertMeta(kKeyRestDensity, openvdb::DoubleMetadata(m.rest_density));
  grid->insertMeta(kKeySpacing, openvdb::DoubleMetadata(m.particle_spacing));
  grid->insertMeta(kKeySupport, openvdb::DoubleMetadata(m.support_radius));
  grid->insertMeta(kKeyKernel, openvdb::StringMetadata(m.kernel));
  grid->insertMeta(kKeyScene, openvdb::StringMetadata(m.scene_name));
  grid->insertMeta(kKeySceneHash, openvdb::StringMetadata(m.scene_hash));
  grid->insertMeta(kKeyCount, openvdb::Int64Metadata(static_cast<int64_t>(frame.size())));

  ContentHash hash;
  hash_frame(frame, voxel_size, hash);
  write_atomically(
      path,
      [&](const std::string& temporary) {
        try {
          openvdb::io::File file(temporary);
          // Blosc when OpenVDB has it (the codec it uses for point attributes, chosen for
          // speed on the solver's path; not yet measured against zlib here), zlib otherwise.
          file.setCompression(openvdb::io::Archive::hasBloscCompression()
                                  ? openvdb::io::COMPRESS_BLOSC
                                  : openvdb::io::COMPRESS_ZIP);
          file.write({grid});
          file.close();
          verify_written(path, temporary);
          stamp_uuid(temporary, hash);
        } catch (const openvdb::Exception& e) {
          throw RunError(path + ": cannot write cache frame: " + e.what());
        }
      },
      settings.before_rename);
}

std::pair<FrameMetadata, std::size_t> read_frame_header(const std::string& path) {
  auto grids = read_grids(path, /*metadata_only=*/true);
  auto grid = find_particles(path, grids);
  FrameMetadata meta = parse_metadata(path, *grid);
  const auto count = required_meta<openvdb::Int64Metadata, int64_t>(path, *grid, kKeyCount);
  return {meta, static_cast<std::size_t>(count)};
}

ParticleFrame read_frame(const std::string& path) {
  auto grids = read_grids(path, /*metadata_only=*/false);
  auto grid = find_particles(path, grids);
  ParticleFrame frame;
  frame.meta = parse_metadata(path, *grid);
  const auto& tree = grid->constTree();
  const auto& transform = grid->transform();

  // Leaves in tree order and each leaf's first point: the layout of the flat arrays below.
  std::vector<const vp::PointDataTree::LeafNodeType*> leaves;
  std::vector<std::size_t> first{0};
  for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
    leaves.push_back(leaf.getLeaf());
    first.push_back(first.back() + leaf->pointCount());
  }
  const std::size_t n = first.back();
  const auto expected = required_meta<openvdb::Int64Metadata, int64_t>(path, *grid, kKeyCount);
  if (static_cast<int64_t>(n) != expected)
    throw InputError(path + ": holds " + std::to_string(n) + " particles, metadata '" + kKeyCount +
                     "' says " + std::to_string(expected));
  if (n == 0) return frame;

  const auto& descriptor = leaves.front()->attributeSet().descriptor();
  require_attribute<openvdb::Vec3f>(path, descriptor, "P");
  require_attribute<openvdb::Vec3f>(path, descriptor, "v");
  require_attribute<float>(path, descriptor, "rho");
  require_attribute<float>(path, descriptor, "p");
  require_attribute<int32_t>(path, descriptor, "id");
  const std::size_t iP = descriptor.find("P"), iv = descriptor.find("v"),
                    irho = descriptor.find("rho"), ip = descriptor.find("p"),
                    iid = descriptor.find("id");

  // Each leaf's ids first: when they fill a range exactly (a solver's cache without removals)
  // every particle's place in id order is its id minus the smallest, and the attributes are
  // read straight into place; otherwise into leaf order, then sorted by id.
  std::vector<int32_t> ids(n);
  tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t l) {
    vp::AttributeHandle<int32_t> id(leaves[l]->constAttributeArray(iid));
    std::size_t k = first[l];
    for (auto voxel = leaves[l]->cbeginValueOn(); voxel; ++voxel)
      for (auto index = leaves[l]->beginIndexVoxel(voxel.getCoord()); index; ++index, ++k)
        ids[k] = id.get(*index);
  });
  const auto [lowest, highest] = std::minmax_element(ids.begin(), ids.end());
  const int64_t lo = *lowest;
  bool dense = int64_t(*highest) - lo + 1 == static_cast<int64_t>(n);
  std::vector<std::size_t> place(n); // leaf-order slot -> id-order slot
  if (dense) {
    std::vector<std::uint8_t> taken(n, 0);
    for (std::size_t k = 0; k < n && dense; ++k) {
      const std::size_t at = static_cast<std::size_t>(ids[k] - lo);
      dense = !taken[at]; // a repeated id: the sort below finds and names it
      taken[at] = 1;
      place[k] = at;
    }
  }
  if (!dense) {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t(0));
    tbb::parallel_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
    for (std::size_t k = 0; k < n; ++k)
      place[order[k]] = k;
  }

  frame.resize(n);
  tbb::parallel_for(std::size_t(0), leaves.size(), [&](std::size_t l) {
    const auto& leaf = *leaves[l];
    vp::AttributeHandle<openvdb::Vec3f> P(leaf.constAttributeArray(iP));
    vp::AttributeHandle<openvdb::Vec3f> v(leaf.constAttributeArray(iv));
    vp::AttributeHandle<float> rho(leaf.constAttributeArray(irho));
    vp::AttributeHandle<float> p(leaf.constAttributeArray(ip));
    std::size_t k = first[l];
    for (auto voxel = leaf.cbeginValueOn(); voxel; ++voxel) {
      const openvdb::Vec3d centre = voxel.getCoord().asVec3d();
      for (auto index = leaf.beginIndexVoxel(voxel.getCoord()); index; ++index, ++k) {
        const std::size_t at = place[k];
        const openvdb::Vec3d world = transform.indexToWorld(centre + P.get(*index));
        frame.position[at] = {world.x(), world.y(), world.z()};
        const openvdb::Vec3f velocity = v.get(*index);
        frame.velocity[at] = {velocity.x(), velocity.y(), velocity.z()};
        frame.density[at] = rho.get(*index);
        frame.pressure[at] = p.get(*index);
        frame.id[at] = ids[k];
      }
    }
  });
  for (std::size_t k = 1; k < n; ++k)
    if (frame.id[k] == frame.id[k - 1])
      throw InputError(path + ": particle id " + std::to_string(frame.id[k]) +
                       " appears more than once");

  if (const std::string fault = describe_non_finite(frame); !fault.empty())
    throw InputError(path + ": " + fault);
  return frame;
}

} // namespace tait::cache
