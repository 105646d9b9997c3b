#include "tait/cache/point_files.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <new>
#include <numeric>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "tait/atomic_file.h"

namespace tait::cache {
namespace {

// ---------------------------------------------------------------- byte order helpers

bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

template <typename T> void append_raw(std::string& out, T value, bool little_endian) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  if (little_endian != host_is_little_endian()) std::reverse(bytes, bytes + sizeof(T));
  out.append(reinterpret_cast<const char*>(bytes), sizeof(T));
}

// The scalar types of PLY and legacy VTK headers: one table of names, and each type's size and
// decoding from it.
enum class Scalar { f32, f64, i8, u8, i16, u16, i32, u32, i64, u64, unknown };

Scalar scalar_code(const std::string& type) {
  static const std::pair<const char*, Scalar> names[] = {
      {"float", Scalar::f32},         {"float32", Scalar::f32},
      {"double", Scalar::f64},        {"float64", Scalar::f64},
      {"char", Scalar::i8},           {"int8", Scalar::i8},
      {"uchar", Scalar::u8},          {"uint8", Scalar::u8},
      {"unsigned_char", Scalar::u8},  {"short", Scalar::i16},
      {"int16", Scalar::i16},         {"ushort", Scalar::u16},
      {"uint16", Scalar::u16},        {"unsigned_short", Scalar::u16},
      {"int", Scalar::i32},           {"int32", Scalar::i32},
      {"uint", Scalar::u32},          {"uint32", Scalar::u32},
      {"unsigned_int", Scalar::u32},  {"long", Scalar::i64},
      {"vtktypeint64", Scalar::i64},  {"vtkIdType", Scalar::i64},
      {"int64", Scalar::i64},         {"unsigned_long", Scalar::u64},
      {"vtktypeuint64", Scalar::u64}, {"uint64", Scalar::u64}};
  for (const auto& [name, code] : names)
    if (type == name) return code;
  return Scalar::unknown;
}

bool known_type(const std::string& type) {
  return scalar_code(type) != Scalar::unknown;
}

// Bytes of a value of the named type (0 for an unknown type).
std::size_t scalar_size(const std::string& type) {
  static const std::size_t sizes[] = {4, 8, 1, 1, 2, 2, 4, 4, 8, 8, 0};
  return sizes[static_cast<int>(scalar_code(type))];
}

// A binary scalar of type `code` from memory, in the given byte order, as double.
double decode_scalar(const unsigned char* p, Scalar code, bool little_endian) {
  auto get = [&](auto tag) {
    using T = decltype(tag);
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, p, sizeof(T));
    if (little_endian != host_is_little_endian()) std::reverse(bytes, bytes + sizeof(T));
    T v;
    std::memcpy(&v, bytes, sizeof(T));
    return static_cast<double>(v);
  };
  switch (code) {
  case Scalar::f32:
    return get(float{});
  case Scalar::f64:
    return get(double{});
  case Scalar::i8:
    return get(std::int8_t{});
  case Scalar::u8:
    return get(std::uint8_t{});
  case Scalar::i16:
    return get(std::int16_t{});
  case Scalar::u16:
    return get(std::uint16_t{});
  case Scalar::i32:
    return get(std::int32_t{});
  case Scalar::u32:
    return get(std::uint32_t{});
  case Scalar::i64:
    return get(std::int64_t{});
  default:
    return get(std::uint64_t{});
  }
}

// Reads one binary value of the named scalar type as double; false at end of input or for an
// unknown type.
bool read_binary_scalar(std::istream& in, const std::string& type, bool little_endian,
                        double& value) {
  const Scalar code = scalar_code(type);
  const std::size_t size = scalar_size(type);
  unsigned char bytes[8];
  if (code == Scalar::unknown || !in.read(reinterpret_cast<char*>(bytes), size)) return false;
  value = decode_scalar(bytes, code, little_endian);
  return true;
}

// Bytes from the read position to the end of the file (the position is restored).
std::size_t remaining_bytes(std::istream& in) {
  const std::streampos here = in.tellg();
  if (here < 0) return 0;
  in.seekg(0, std::ios::end);
  const std::streampos end = in.tellg();
  in.seekg(here);
  return end > here ? static_cast<std::size_t>(end - here) : 0;
}

// Whether `count` records can fit in the rest of the file: `binary_bytes` each in a binary
// file, at least one character per number (`values` each) in a text file. A header that
// declares more records than that is refused before anything is allocated for them (a damaged
// count would otherwise ask for terabytes); the bound is loose for text, so a short text file
// still gets the reader's precise message (line and property).
bool records_fit(std::size_t count, std::size_t binary_bytes, std::size_t values, bool binary,
                 std::size_t remaining) {
  const std::size_t each = binary ? binary_bytes : std::max<std::size_t>(values, 1);
  return each == 0 || count <= (remaining + 1) / each;
}

std::ifstream open_input(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open (" + std::strerror(errno) + ")");
  return in;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  try {
    write_file_atomically(path, bytes);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw RunError(e.what());
  }
}

// Attribute names other tools use, mapped to the cache attribute (component) they fill.
enum class Slot { none, x, y, z, vx, vy, vz, rho, p, id };

Slot slot_for(const std::string& name) {
  static const std::map<std::string, Slot> names = {
      {"x", Slot::x},           {"y", Slot::y},           {"z", Slot::z},
      {"vx", Slot::vx},         {"vy", Slot::vy},         {"vz", Slot::vz},
      {"velocity_x", Slot::vx}, {"velocity_y", Slot::vy}, {"velocity_z", Slot::vz},
      {"u", Slot::vx},          {"v", Slot::vy},          {"w", Slot::vz},
      {"rho", Slot::rho},       {"density", Slot::rho},   {"p", Slot::p},
      {"pressure", Slot::p},    {"id", Slot::id},         {"ids", Slot::id}};
  auto it = names.find(name);
  return it == names.end() ? Slot::none : it->second;
}

// Collects values per slot while a reader walks the file, then builds a ParticleFrame.
struct SlotColumns {
  std::size_t n = 0;
  std::map<Slot, std::vector<double>> columns;

  void reserve(std::size_t count) { n = count; }
  std::vector<double>& column(Slot slot) {
    auto& c = columns[slot];
    if (c.size() != n) c.assign(n, 0.0);
    return c;
  }
  bool has(Slot slot) const { return columns.count(slot) > 0; }

  ParticleFrame build(const std::string& path) const {
    for (Slot s : {Slot::x, Slot::y, Slot::z})
      if (!has(s)) throw InputError(path + ": point positions need properties x, y and z");
    ParticleFrame frame;
    frame.position.resize(n);
    const auto &x = columns.at(Slot::x), &y = columns.at(Slot::y), &z = columns.at(Slot::z);
    for (std::size_t i = 0; i < n; ++i)
      frame.position[i] = {x[i], y[i], z[i]};
    if (has(Slot::vx) || has(Slot::vy) || has(Slot::vz)) {
      frame.velocity.assign(n, {0.f, 0.f, 0.f});
      for (int c = 0; c < 3; ++c) {
        const Slot s = c == 0 ? Slot::vx : c == 1 ? Slot::vy : Slot::vz;
        if (!has(s)) continue;
        const auto& col = columns.at(s);
        for (std::size_t i = 0; i < n; ++i)
          frame.velocity[i][c] = static_cast<float>(col[i]);
      }
    }
    if (has(Slot::rho)) {
      const auto& col = columns.at(Slot::rho);
      frame.density.assign(col.begin(), col.end());
    }
    if (has(Slot::p)) {
      const auto& col = columns.at(Slot::p);
      frame.pressure.assign(col.begin(), col.end());
    }
    frame.id.resize(n);
    if (has(Slot::id)) {
      const auto& col = columns.at(Slot::id);
      for (std::size_t i = 0; i < n; ++i)
        frame.id[i] = static_cast<std::int32_t>(col[i]);
    } else {
      std::iota(frame.id.begin(), frame.id.end(), 0);
    }
    for (std::size_t i = 0; i < n; ++i)
      for (double c : frame.position[i])
        if (!std::isfinite(c))
          throw InputError(path + ": position of point " + std::to_string(i) + " is not finite");
    return frame;
  }
};

// Metadata carried as "comment tait KEY VALUE" lines (PLY) or in the VTK title line.
void parse_meta_pair(FrameMetadata& meta, const std::string& key, const std::string& value) {
  try {
    if (key == "frame")
      meta.frame = std::stoi(value);
    else if (key == "time")
      meta.time = std::stod(value);
    else if (key == "particle_mass")
      meta.particle_mass = std::stod(value);
    else if (key == "rest_density")
      meta.rest_density = std::stod(value);
    else if (key == "particle_spacing")
      meta.particle_spacing = std::stod(value);
    else if (key == "support_radius")
      meta.support_radius = std::stod(value);
    else if (key == "kernel")
      meta.kernel = value;
    else if (key == "scene_name")
      meta.scene_name = value;
  } catch (const std::exception&) {
    // An unparsable informational value is ignored: the points themselves are what matter.
  }
}

std::string meta_pairs(const FrameMetadata& m) {
  std::ostringstream out;
  out.precision(17);
  out << "frame " << m.frame << " time " << m.time << " particle_mass " << m.particle_mass
      << " rest_density " << m.rest_density << " particle_spacing " << m.particle_spacing
      << " support_radius " << m.support_radius;
  return out.str();
}

void parse_meta_line(FrameMetadata& meta, const std::string& text) {
  std::istringstream in(text);
  std::string key, value;
  while (in >> key >> value)
    parse_meta_pair(meta, key, value);
}

// ---------------------------------------------------------------- PLY

struct PlyProperty {
  std::string name;
  std::string type;       // scalar type, or the item type of a list
  std::string count_type; // non-empty for list properties
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::vector<PlyProperty> properties;
};

ParticleFrame read_ply(const std::string& path) {
  std::ifstream in = open_input(path);
  std::string line;
  std::size_t line_number = 0;
  auto fail = [&](const std::string& what) {
    throw InputError(path + ": line " + std::to_string(line_number) + ": " + what);
  };
  auto next_line = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  if (!next_line() || line != "ply") fail("not a PLY file (first line is not 'ply')");
  std::string format;
  std::vector<PlyElement> elements;
  FrameMetadata meta;
  bool header_done = false;
  while (next_line()) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "format") {
      words >> format;
      if (format != "ascii" && format != "binary_little_endian" && format != "binary_big_endian")
        fail("unknown PLY format '" + format + "'");
    } else if (keyword == "comment") {
      std::string tag;
      words >> tag;
      if (tag == "tait") {
        std::string rest;
        std::getline(words, rest);
        parse_meta_line(meta, rest);
      }
    } else if (keyword == "obj_info" || keyword.empty()) {
    } else if (keyword == "element") {
      PlyElement element;
      long long count = -1;
      words >> element.name >> count;
      if (element.name.empty() || count < 0) fail("element needs a name and a count");
      element.count = static_cast<std::size_t>(count);
      elements.push_back(element);
    } else if (keyword == "property") {
      if (elements.empty()) fail("property before any element");
      PlyProperty property;
      std::string type;
      words >> type;
      if (type == "list")
        words >> property.count_type >> property.type >> property.name;
      else {
        property.type = type;
        words >> property.name;
      }
      if (property.name.empty() || !known_type(property.type) ||
          (!property.count_type.empty() && !known_type(property.count_type)))
        fail("malformed property line '" + line + "'");
      elements.back().properties.push_back(property);
    } else if (keyword == "end_header") {
      header_done = true;
      break;
    } else {
      fail("unknown header keyword '" + keyword + "'");
    }
  }
  if (!header_done) fail("header ends before 'end_header'");
  if (format.empty()) fail("header has no 'format' line");

  const bool ascii = format == "ascii";
  const bool little = format == "binary_little_endian";
  SlotColumns columns;
  bool found_vertex = false;
  for (const PlyElement& element : elements) {
    const bool is_vertex = element.name == "vertex";
    std::size_t record_bytes = 0;
    for (const auto& property : element.properties)
      record_bytes +=
          scalar_size(property.count_type.empty() ? property.type : property.count_type);
    if (!records_fit(element.count, record_bytes, element.properties.size(), !ascii,
                     remaining_bytes(in)))
      throw InputError(path + ": element '" + element.name + "' declares " +
                       std::to_string(element.count) +
                       " entries, more than the rest of the file can hold (" +
                       std::to_string(remaining_bytes(in)) +
                       " bytes): truncated file or wrong count in the header");
    if (is_vertex) {
      found_vertex = true;
      columns.reserve(element.count);
    }
    // Binary records without properties take no bytes: nothing to read (and a damaged count
    // must not spin through 10^12 empty records).
    const std::size_t entries = ascii || record_bytes > 0 ? element.count : 0;
    std::vector<Slot> slots;
    for (const auto& property : element.properties)
      slots.push_back(is_vertex && property.count_type.empty() ? slot_for(property.name)
                                                               : Slot::none);
    std::vector<std::vector<double>*> targets;
    for (Slot s : slots)
      targets.push_back(s == Slot::none ? nullptr : &columns.column(s));
    bool has_lists = false;
    for (const auto& property : element.properties)
      has_lists = has_lists || !property.count_type.empty();
    if (!ascii && !has_lists) {
      // Fixed-size binary records: the element's bytes in one read, decoded from memory (a
      // value at a time through the stream cost 0.3 s per million points).
      std::vector<unsigned char> block(entries * record_bytes);
      in.read(reinterpret_cast<char*>(block.data()), static_cast<std::streamsize>(block.size()));
      if (static_cast<std::size_t>(in.gcount()) != block.size())
        throw InputError(path + ": element '" + element.name + "' ends after " +
                         std::to_string(static_cast<std::size_t>(in.gcount()) / record_bytes) +
                         " of " + std::to_string(element.count) + " entries (file truncated)");
      std::vector<Scalar> codes;
      std::vector<std::size_t> offsets;
      std::size_t offset = 0;
      for (const auto& property : element.properties) {
        codes.push_back(scalar_code(property.type));
        offsets.push_back(offset);
        offset += scalar_size(property.type);
      }
      for (std::size_t i = 0; i < entries; ++i) {
        const unsigned char* record = block.data() + i * record_bytes;
        for (std::size_t k = 0; k < element.properties.size(); ++k)
          if (targets[k]) (*targets[k])[i] = decode_scalar(record + offsets[k], codes[k], little);
      }
      if (is_vertex) break;
      continue;
    }
    for (std::size_t i = 0; i < entries; ++i) {
      std::istringstream words;
      if (ascii) {
        if (!next_line())
          throw InputError(path + ": element '" + element.name + "' ends after " +
                           std::to_string(i) + " of " + std::to_string(element.count) +
                           " entries (file truncated)");
        words.str(line);
      }
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const auto& property = element.properties[k];
        auto read_value = [&](const std::string& type, double& value) {
          if (ascii) return static_cast<bool>(words >> value);
          return read_binary_scalar(in, type, little, value);
        };
        double value = 0;
        std::size_t items = 1;
        if (!property.count_type.empty()) {
          if (!read_value(property.count_type, value) || !(value >= 0 && value <= 4294967295.0))
            throw InputError(path + ": element '" + element.name + "' entry " + std::to_string(i) +
                             ": bad list length for '" + property.name + "'");
          items = static_cast<std::size_t>(value);
        }
        for (std::size_t item = 0; item < items; ++item) {
          if (!read_value(property.type, value)) {
            if (ascii)
              throw InputError(path + ": line " + std::to_string(line_number) +
                               ": missing or malformed value for property '" + property.name + "'");
            throw InputError(path + ": element '" + element.name + "' ends after " +
                             std::to_string(i) + " of " + std::to_string(element.count) +
                             " entries (file truncated)");
          }
          if (targets[k]) (*targets[k])[i] = value;
        }
      }
    }
    if (is_vertex) break; // nothing after the points is needed
  }
  if (!found_vertex) throw InputError(path + ": PLY file has no 'vertex' element");
  ParticleFrame frame = columns.build(path);
  frame.meta = meta;
  return frame;
}

// ---------------------------------------------------------------- VTK (legacy)

class VtkReader {
public:
  explicit VtkReader(const std::string& path) : path_(path), in_(open_input(path)) {}

  ParticleFrame read() {
    std::string line = next_line("header");
    if (line.rfind("# vtk DataFile Version", 0) != 0)
      fail("not a legacy VTK file (no '# vtk DataFile Version' header)");
    FrameMetadata meta;
    const std::string title = next_line("title");
    if (title.rfind("tait ", 0) == 0) parse_meta_line(meta, title.substr(5));
    const std::string encoding = word(next_line("ASCII or BINARY"), 0);
    if (encoding != "ASCII" && encoding != "BINARY") fail("expected ASCII or BINARY");
    binary_ = encoding == "BINARY";
    const std::string dataset = next_line("DATASET");
    if (word(dataset, 0) != "DATASET") fail("expected DATASET");
    const std::string kind = word(dataset, 1);
    if (kind != "POLYDATA" && kind != "UNSTRUCTURED_GRID")
      fail("DATASET " + kind + " is not a point set (POLYDATA or UNSTRUCTURED_GRID expected)");

    SlotColumns columns;
    std::size_t n = 0;
    bool have_points = false;
    std::string section;
    while (next_section(section)) {
      std::istringstream words(section);
      std::string keyword;
      words >> keyword;
      if (keyword == "POINTS") {
        std::string type;
        words >> n >> type;
        if (!words || !known_type(type)) fail("malformed POINTS line");
        if (have_points) fail("a second POINTS section");
        if (!records_fit(n, 3 * scalar_size(type), 3, binary_, remaining_bytes(in_)))
          fail("POINTS declares " + std::to_string(n) +
               " points, more than the rest of the file can hold (" +
               std::to_string(remaining_bytes(in_)) +
               " bytes): truncated file or wrong count in the header");
        columns.reserve(n);
        auto &x = columns.column(Slot::x), &y = columns.column(Slot::y),
             &z = columns.column(Slot::z);
        for (std::size_t i = 0; i < n; ++i) {
          x[i] = value(type, "POINTS", i);
          y[i] = value(type, "POINTS", i);
          z[i] = value(type, "POINTS", i);
        }
        have_points = true;
      } else if (keyword == "VERTICES" || keyword == "LINES" || keyword == "POLYGONS" ||
                 keyword == "TRIANGLE_STRIPS" || keyword == "CELLS") {
        std::size_t a = 0, b = 0;
        words >> a >> b;
        if (!words) fail("malformed " + keyword + " line");
        skip_cells(keyword, a, b);
      } else if (keyword == "CELL_TYPES") {
        std::size_t count = 0;
        words >> count;
        skip_values("int", count, keyword);
      } else if (keyword == "POINT_DATA") {
        std::size_t count = 0;
        words >> count;
        if (!have_points || count != n)
          fail("POINT_DATA " + std::to_string(count) + " does not match POINTS " +
               std::to_string(n));
        in_point_data_ = true;
      } else if (keyword == "CELL_DATA") {
        in_point_data_ = false;
        words >> cell_count_;
      } else if (keyword == "SCALARS") {
        std::string name, type;
        int components = 1;
        words >> name >> type;
        if (!(words >> components)) components = 1;
        if (!known_type(type)) fail("unknown type in SCALARS " + name);
        if (components < 1 || components > 4)
          fail("SCALARS " + name + " has " + std::to_string(components) +
               " components (1 to 4 allowed)");
        // A LOOKUP_TABLE line follows in the files ParaView writes; it is optional.
        std::streampos before = in_.tellg();
        std::string lookup;
        if (read_line(lookup) && word(lookup, 0) != "LOOKUP_TABLE") {
          in_.seekg(before);
          --line_number_;
        }
        read_array(name, type, components, columns);
      } else if (keyword == "VECTORS" || keyword == "NORMALS") {
        std::string name, type;
        words >> name >> type;
        if (!known_type(type)) fail("unknown type in " + keyword + " " + name);
        read_array(keyword == "VECTORS" ? name : std::string("normals"), type, 3, columns);
      } else if (keyword == "FIELD") {
        std::string name;
        int arrays = 0;
        words >> name >> arrays;
        for (int a = 0; a < arrays; ++a) {
          std::string header = next_line("FIELD array");
          std::istringstream h(header);
          std::string array_name, type;
          int components = 0;
          std::size_t tuples = 0;
          h >> array_name >> components >> tuples >> type;
          if (!h || !known_type(type) || components < 1) fail("malformed FIELD array line");
          if (tuples > 0 && !records_fit(tuples, components * scalar_size(type), components,
                                         binary_, remaining_bytes(in_)))
            fail("FIELD array " + array_name +
                 " declares more values than the rest of the file "
                 "can hold: truncated file or wrong count in the header");
          if (in_point_data_ && tuples == n)
            read_array(array_name, type, components, columns);
          else
            skip_values(type, tuples * components, array_name);
        }
      } else if (keyword == "METADATA") {
        // Skip informational blocks up to the blank line that ends them.
        std::string skip;
        while (read_line(skip) && !skip.empty()) {
        }
      } else {
        fail("unexpected section '" + keyword + "'");
      }
    }
    if (!have_points) fail("no POINTS section");
    ParticleFrame frame = columns.build(path_);
    frame.meta = meta;
    return frame;
  }

private:
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_ + ": line " + std::to_string(line_number_) + ": " + what);
  }

  bool read_line(std::string& line) {
    if (!std::getline(in_, line)) return false;
    ++line_number_;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  }
  std::string next_line(const char* expected) {
    std::string line;
    if (!read_line(line)) fail(std::string("file ends where ") + expected + " was expected");
    return line;
  }
  // The next non-blank keyword line; false at end of file.
  bool next_section(std::string& line) {
    while (read_line(line)) {
      if (line.find_first_not_of(" \t") != std::string::npos) return true;
    }
    return false;
  }
  static std::string word(const std::string& line, int index) {
    std::istringstream in(line);
    std::string w;
    for (int i = 0; i <= index; ++i)
      if (!(in >> w)) return {};
    return w;
  }

  double value(const std::string& type, const std::string& section, std::size_t index) {
    double v = 0;
    if (binary_) {
      if (!read_binary_scalar(in_, type, /*little_endian=*/false, v))
        throw InputError(path_ + ": section " + section + " ends at entry " +
                         std::to_string(index) + " (file truncated)");
    } else {
      if (!(in_ >> v))
        throw InputError(path_ + ": section " + section + " ends at entry " +
                         std::to_string(index) + " (file truncated or malformed)");
    }
    return v;
  }
  void finish_data() {
    // Binary and ASCII data both end with the rest of the current line (a newline).
    std::string rest;
    std::getline(in_, rest);
    if (!binary_) ++line_number_;
  }
  void skip_values(const std::string& type, std::size_t count, const std::string& section) {
    for (std::size_t i = 0; i < count; ++i)
      value(type, section, i);
    finish_data();
  }
  void skip_cells(const std::string& keyword, std::size_t a, std::size_t b) {
    // Version 5.1 files follow with OFFSETS and CONNECTIVITY arrays; older ones give b ints.
    std::streampos before = in_.tellg();
    std::string next;
    if (read_line(next) && word(next, 0) == "OFFSETS") {
      skip_values(word(next, 1), a, "OFFSETS");
      std::string connectivity = next_line("CONNECTIVITY");
      if (word(connectivity, 0) != "CONNECTIVITY") fail("expected CONNECTIVITY");
      skip_values(word(connectivity, 1), b, "CONNECTIVITY");
      return;
    }
    in_.seekg(before);
    --line_number_;
    skip_values("int", b, keyword);
  }
  void read_array(const std::string& name, const std::string& type, int components,
                  SlotColumns& columns) {
    const std::size_t n = in_point_data_ ? columns.n : cell_count_;
    std::vector<Slot> slots(components, Slot::none);
    if (in_point_data_) {
      if (components == 1)
        slots[0] = slot_for(name);
      else if (components == 3 &&
               (name == "v" || name == "velocity" || name == "Velocity" || name == "velocities"))
        slots = {Slot::vx, Slot::vy, Slot::vz};
    }
    std::vector<std::vector<double>*> targets;
    for (Slot s : slots)
      targets.push_back(s == Slot::none || s == Slot::x || s == Slot::y || s == Slot::z
                            ? nullptr
                            : &columns.column(s));
    for (std::size_t i = 0; i < n; ++i)
      for (int c = 0; c < components; ++c) {
        const double v = value(type, name, i);
        if (targets[c]) (*targets[c])[i] = v;
      }
    finish_data();
  }

  std::string path_;
  std::ifstream in_;
  std::size_t line_number_ = 0;
  bool binary_ = false;
  bool in_point_data_ = false;
  std::size_t cell_count_ = 0;
};

// ---------------------------------------------------------------- XYZ

ParticleFrame read_xyz(const std::string& path) {
  std::ifstream in = open_input(path);
  std::vector<double> x, y, z;
  std::string line;
  std::size_t line_number = 0;
  while (std::getline(in, line)) {
    ++line_number;
    const auto start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    std::istringstream words(line);
    double a, b, c;
    if (!(words >> a >> b >> c))
      throw InputError(path + ": line " + std::to_string(line_number) +
                       ": expected three numbers 'x y z'");
    x.push_back(a);
    y.push_back(b);
    z.push_back(c);
  }
  SlotColumns columns;
  columns.reserve(x.size());
  columns.columns[Slot::x] = std::move(x);
  columns.columns[Slot::y] = std::move(y);
  columns.columns[Slot::z] = std::move(z);
  return columns.build(path);
}

std::string lower_extension(const std::string& path) {
  const auto dot = path.find_last_of('.');
  if (dot == std::string::npos || path.find('/', dot) != std::string::npos) return {};
  std::string ext = path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

} // namespace

void write_ply(const std::string& path, const ParticleFrame& frame) {
  frame.check_consistent(path);
  const std::size_t n = frame.size();
  const bool has_v = !frame.velocity.empty(), has_rho = !frame.density.empty(),
             has_p = !frame.pressure.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment written by tait\n";
  header << "comment tait " << meta_pairs(frame.meta) << "\n";
  if (!frame.meta.scene_name.empty() &&
      frame.meta.scene_name.find_first_of(" \n") == std::string::npos)
    header << "comment tait scene_name " << frame.meta.scene_name << "\n";
  header << "element vertex " << n << "\n";
  header << "property float x\nproperty float y\nproperty float z\n";
  if (has_v) header << "property float vx\nproperty float vy\nproperty float vz\n";
  if (has_rho) header << "property float rho\n";
  if (has_p) header << "property float p\n";
  header << "property int id\nend_header\n";
  std::string bytes = header.str();
  const std::size_t record = 4 * (3 + (has_v ? 3 : 0) + has_rho + has_p + 1);
  bytes.reserve(bytes.size() + n * record);
  for (std::size_t i = 0; i < n; ++i) {
    for (double c : frame.position[i])
      append_raw(bytes, static_cast<float>(c), true);
    if (has_v)
      for (float c : frame.velocity[i])
        append_raw(bytes, c, true);
    if (has_rho) append_raw(bytes, frame.density[i], true);
    if (has_p) append_raw(bytes, frame.pressure[i], true);
    append_raw(bytes, frame.id[i], true);
  }
  write_bytes(path, bytes);
}

void write_vtk(const std::string& path, const ParticleFrame& frame) {
  frame.check_consistent(path);
  const std::size_t n = frame.size();
  std::ostringstream header;
  // The title line carries the metadata, so that tait reads the spacing back.
  header << "# vtk DataFile Version 3.0\ntait " << meta_pairs(frame.meta)
         << "\nBINARY\nDATASET POLYDATA\nPOINTS " << n << " float\n";
  std::string bytes = header.str();
  for (std::size_t i = 0; i < n; ++i)
    for (double c : frame.position[i])
      append_raw(bytes, static_cast<float>(c), false);
  bytes += "\nVERTICES " + std::to_string(n) + " " + std::to_string(2 * n) + "\n";
  for (std::size_t i = 0; i < n; ++i) {
    append_raw(bytes, std::int32_t(1), false);
    append_raw(bytes, static_cast<std::int32_t>(i), false);
  }
  bytes += "\nPOINT_DATA " + std::to_string(n) + "\n";
  if (!frame.velocity.empty()) {
    bytes += "VECTORS v float\n";
    for (std::size_t i = 0; i < n; ++i)
      for (float c : frame.velocity[i])
        append_raw(bytes, c, false);
    bytes += "\n";
  }
  auto scalars = [&](const char* name, const std::vector<float>& values) {
    if (values.empty()) return;
    bytes += std::string("SCALARS ") + name + " float 1\nLOOKUP_TABLE default\n";
    for (float v : values)
      append_raw(bytes, v, false);
    bytes += "\n";
  };
  scalars("rho", frame.density);
  scalars("p", frame.pressure);
  bytes += "SCALARS id int 1\nLOOKUP_TABLE default\n";
  for (std::int32_t v : frame.id)
    append_raw(bytes, v, false);
  bytes += "\n";
  write_bytes(path, bytes);
}

void write_point_file(const std::string& path, const ParticleFrame& frame) {
  const std::string ext = lower_extension(path);
  if (ext == "ply") return write_ply(path, frame);
  if (ext == "vtk") return write_vtk(path, frame);
  throw InputError(path + ": unknown particle file extension (use .ply or .vtk)");
}

ParticleFrame read_point_file(const std::string& path) {
  const std::string ext = lower_extension(path);
  try {
    if (ext == "ply") return read_ply(path);
    if (ext == "vtk") return VtkReader(path).read();
    if (ext == "xyz" || ext == "txt") return read_xyz(path);
  } catch (const std::bad_alloc&) {
    // Counts are checked against the file size first; this is the last line of defence.
    throw InputError(path + ": the point file's header asks for more memory than is available");
  } catch (const std::length_error&) {
    throw InputError(path + ": the point file's header declares an impossible size");
  }
  throw InputError(path + ": unknown point file extension (expected .ply, .vtk or .xyz)");
}

} // namespace tait::cache
