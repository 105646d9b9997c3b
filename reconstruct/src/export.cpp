// Mesh files: binary PLY and binary glTF 2.0 written directly (assimp's exporters cannot carry a
// velocity attribute, and its glb2 exporter is slow), OBJ and STL through assimp, and reading any
// mesh back through assimp for `tait info` and the tests. The only translation unit that includes
// assimp.
#include "tait/reconstruct/export.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <unordered_map>

#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <nlohmann/json.hpp>

#include "tait/atomic_file.h"
#include "tait/errors.h"
#include "tait/reconstruct/mesh_info.h"

namespace tait::reconstruct {
namespace {

void check_finite(const TriangleMesh& mesh, const std::string& path) {
  for (const auto& p : mesh.positions)
    for (double x : p)
      if (!std::isfinite(x)) throw InputError(path + ": mesh has a non-finite vertex position");
  for (const auto& n : mesh.normals)
    for (float x : n)
      if (!std::isfinite(x)) throw InputError(path + ": mesh has a non-finite normal");
  for (const auto& v : mesh.velocities)
    for (float x : v)
      if (!std::isfinite(x)) throw InputError(path + ": mesh has a non-finite velocity");
  for (const auto& t : mesh.triangles)
    for (std::uint32_t i : t)
      if (i >= mesh.positions.size()) throw InputError(path + ": triangle index out of range");
}

template <typename T> void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T)); // little-endian hosts only (x86-64, aarch64)
}

std::string ply_bytes(const TriangleMesh& mesh) {
  const bool normals = mesh.normals.size() == mesh.positions.size() && !mesh.positions.empty();
  const bool velocity = mesh.velocities.size() == mesh.positions.size() && !mesh.positions.empty();
  std::ostringstream header;
  header << "ply\nformat binary_little_endian 1.0\ncomment tait surface, metres, Y-up\n"
         << "element vertex " << mesh.positions.size() << "\n"
         << "property float x\nproperty float y\nproperty float z\n";
  if (normals) header << "property float nx\nproperty float ny\nproperty float nz\n";
  if (velocity) header << "property float vx\nproperty float vy\nproperty float vz\n";
  header << "element face " << mesh.triangles.size() << "\n"
         << "property list uchar int vertex_indices\nend_header\n";
  std::string out = header.str();
  const std::size_t per_vertex = 4 * (3 + (normals ? 3 : 0) + (velocity ? 3 : 0));
  out.reserve(out.size() + mesh.positions.size() * per_vertex + mesh.triangles.size() * 13);
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    for (int k = 0; k < 3; ++k)
      put(out, static_cast<float>(mesh.positions[i][k]));
    if (normals)
      for (int k = 0; k < 3; ++k)
        put(out, mesh.normals[i][k]);
    if (velocity)
      for (int k = 0; k < 3; ++k)
        put(out, mesh.velocities[i][k]);
  }
  for (const auto& t : mesh.triangles) {
    put(out, static_cast<std::uint8_t>(3));
    for (int k = 0; k < 3; ++k)
      put(out, static_cast<std::int32_t>(t[k]));
  }
  return out;
}

template <typename T> void put_array(std::string& out, const T* data, std::size_t count) {
  out.append(reinterpret_cast<const char*>(data), count * sizeof(T)); // little-endian hosts
}

// glTF 2.0 constants (Khronos glTF 2.0 specification, sections 3.6 and 5).
constexpr std::uint32_t kGlbMagic = 0x46546C67;     // "glTF"
constexpr std::uint32_t kGlbVersion = 2;            // container version 2 = glTF 2.0
constexpr std::uint32_t kGlbChunkJson = 0x4E4F534A; // "JSON"
constexpr std::uint32_t kGlbChunkBin = 0x004E4942;  // "BIN\0"
constexpr int kGltfFloat = 5126;                    // accessor componentType FLOAT
constexpr int kGltfUnsignedInt = 5125;              // accessor componentType UNSIGNED_INT
constexpr int kGltfArrayBuffer = 34962;             // bufferView target ARRAY_BUFFER
constexpr int kGltfElementArrayBuffer = 34963;      // bufferView target ELEMENT_ARRAY_BUFFER
constexpr int kGltfTriangles = 4;                   // primitive mode TRIANGLES

/// Binary glTF 2.0 (.glb): one scene, one node, one mesh with one indexed triangle primitive;
/// POSITION (with min/max, as the specification requires), NORMAL and the application-specific
/// attribute _VELOCITY (m/s) as float VEC3, indices UNSIGNED_INT, each in its own tightly packed
/// bufferView of the single BIN chunk. Positions are written as they are: tait's world is Y-up in
/// metres, as glTF's is (the assimp glb2 exporter it replaces also wrote them untransformed).
/// An empty mesh gives a scene with one node and no mesh (accessors may not be empty).
std::string glb_bytes(const TriangleMesh& mesh) {
  using nlohmann::json;
  const std::size_t nv = mesh.positions.size();
  const bool geometry = nv > 0 && !mesh.triangles.empty();
  const bool normals = geometry && mesh.normals.size() == nv;
  const bool velocity = geometry && mesh.velocities.size() == nv;
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "tait reconstruct"}};
  doc["scene"] = 0;
  json scene = json::object();
  scene["name"] = "tait";
  scene["nodes"] = json::array({0});
  doc["scenes"] = json::array({std::move(scene)});
  json node = {{"name", "tait_surface"}};
  std::string bin;
  if (geometry) {
    node["mesh"] = 0;
    const std::size_t index_bytes = mesh.triangles.size() * 3 * sizeof(std::uint32_t);
    bin.reserve(nv * 12 * (1 + normals + velocity) + index_bytes);
    json views = json::array(), accessors = json::array(), attributes = json::object();
    // Appends a float VEC3 attribute (12 bytes per vertex: every offset stays 4-byte aligned).
    auto add_vec3 = [&](const std::string& name, const float* data, json extra) {
      json view = {{"buffer", 0},
                   {"byteOffset", bin.size()},
                   {"byteLength", nv * 12},
                   {"target", kGltfArrayBuffer}};
      put_array(bin, data, nv * 3);
      json accessor = {{"bufferView", views.size()},
                       {"componentType", kGltfFloat},
                       {"count", nv},
                       {"type", "VEC3"}};
      accessor.update(extra);
      attributes[name] = accessors.size();
      views.push_back(std::move(view));
      accessors.push_back(std::move(accessor));
    };
    std::vector<float> xyz(nv * 3);
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::numeric_limits<float>::max();
      hi[a] = std::numeric_limits<float>::lowest();
    }
    for (std::size_t v = 0; v < nv; ++v)
      for (int a = 0; a < 3; ++a) {
        const float x = static_cast<float>(mesh.positions[v][a]);
        xyz[3 * v + a] = x;
        lo[a] = std::min(lo[a], x);
        hi[a] = std::max(hi[a], x);
      }
    add_vec3("POSITION", xyz.data(),
             {{"min", {lo[0], lo[1], lo[2]}}, {"max", {hi[0], hi[1], hi[2]}}});
    if (normals) add_vec3("NORMAL", mesh.normals.front().data(), json::object());
    if (velocity) add_vec3("_VELOCITY", mesh.velocities.front().data(), json::object());
    views.push_back({{"buffer", 0},
                     {"byteOffset", bin.size()},
                     {"byteLength", index_bytes},
                     {"target", kGltfElementArrayBuffer}});
    put_array(bin, mesh.triangles.front().data(), mesh.triangles.size() * 3);
    accessors.push_back({{"bufferView", views.size() - 1},
                         {"componentType", kGltfUnsignedInt},
                         {"count", mesh.triangles.size() * 3},
                         {"type", "SCALAR"}});
    json primitive = json::object();
    primitive["attributes"] = std::move(attributes);
    primitive["indices"] = accessors.size() - 1;
    primitive["material"] = 0;
    primitive["mode"] = kGltfTriangles;
    json material = json::object();
    material["name"] = "fluid";
    material["pbrMetallicRoughness"] = {{"metallicFactor", 0.0}, {"roughnessFactor", 0.1}};
    json surface = json::object();
    surface["name"] = "surface";
    surface["primitives"] = json::array({std::move(primitive)});
    json buffer = json::object();
    buffer["byteLength"] = bin.size();
    doc["buffers"] = json::array({std::move(buffer)});
    doc["bufferViews"] = std::move(views);
    doc["accessors"] = std::move(accessors);
    doc["materials"] = json::array({std::move(material)});
    doc["meshes"] = json::array({std::move(surface)});
  }
  doc["nodes"] = json::array({std::move(node)});

  std::string text = doc.dump();
  text.append((4 - text.size() % 4) % 4, ' '); // JSON chunk padded with spaces
  bin.append((4 - bin.size() % 4) % 4, '\0');  // BIN chunk padded with zeros
  const std::size_t total = 12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size());
  if (total > std::numeric_limits<std::uint32_t>::max())
    throw RunError("mesh too large for a binary glTF file (4 GiB)");
  std::string out;
  out.reserve(total);
  put(out, kGlbMagic);
  put(out, kGlbVersion);
  put(out, static_cast<std::uint32_t>(total));
  put(out, static_cast<std::uint32_t>(text.size()));
  put(out, kGlbChunkJson);
  out += text;
  if (!bin.empty()) {
    put(out, static_cast<std::uint32_t>(bin.size()));
    put(out, kGlbChunkBin);
    out += bin;
  }
  return out;
}

/// The JSON chunk of a .glb file, or an empty string when the file is not binary glTF 2.0.
std::string glb_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::uint32_t header[5] = {0, 0, 0, 0, 0};
  if (!in.read(reinterpret_cast<char*>(header), sizeof header)) return {};
  if (header[0] != kGlbMagic || header[1] != kGlbVersion || header[4] != kGlbChunkJson) return {};
  if (header[3] > header[2]) return {};
  std::string text(header[3], ' ');
  if (!in.read(text.data(), static_cast<std::streamsize>(text.size()))) return {};
  return text;
}

/// True when some primitive of a .glb file has a _VELOCITY attribute.
bool glb_has_velocity(const std::string& path) {
  const auto doc = nlohmann::json::parse(glb_json(path), nullptr, false);
  if (doc.is_discarded() || !doc.is_object() || !doc.contains("meshes")) return false;
  for (const auto& m : doc["meshes"])
    for (const auto& p :
         !m.is_object() ? nlohmann::json::array() : m.value("primitives", nlohmann::json::array()))
      if (p.is_object() && p.contains("attributes") && p["attributes"].contains("_VELOCITY"))
        return true;
  return false;
}

/// An aiScene holding one mesh (owned; aiScene's destructor frees the arrays).
std::unique_ptr<aiScene> make_scene(const TriangleMesh& mesh, bool with_normals) {
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("tait_surface");
  scene->mRootNode->mNumMeshes = 1;
  scene->mRootNode->mMeshes = new unsigned int[1]{0};
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };
  aiString name("fluid");
  scene->mMaterials[0]->AddProperty(&name, AI_MATKEY_NAME);
  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh* [1] { new aiMesh() };
  aiMesh* m = scene->mMeshes[0];
  m->mName = "surface";
  m->mMaterialIndex = 0;
  m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  m->mNumVertices = static_cast<unsigned int>(mesh.positions.size());
  m->mVertices = new aiVector3D[m->mNumVertices];
  for (std::size_t i = 0; i < mesh.positions.size(); ++i)
    m->mVertices[i] = aiVector3D(static_cast<float>(mesh.positions[i][0]),
                                 static_cast<float>(mesh.positions[i][1]),
                                 static_cast<float>(mesh.positions[i][2]));
  if (with_normals) {
    m->mNormals = new aiVector3D[m->mNumVertices];
    for (std::size_t i = 0; i < mesh.normals.size(); ++i)
      m->mNormals[i] = aiVector3D(mesh.normals[i][0], mesh.normals[i][1], mesh.normals[i][2]);
  }
  m->mNumFaces = static_cast<unsigned int>(mesh.triangles.size());
  m->mFaces = new aiFace[m->mNumFaces];
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    aiFace& face = m->mFaces[f];
    face.mNumIndices = 3;
    face.mIndices =
        new unsigned int[3]{mesh.triangles[f][0], mesh.triangles[f][1], mesh.triangles[f][2]};
  }
  return scene;
}

const char* assimp_id(MeshFormat format) {
  switch (format) {
  case MeshFormat::obj:
    return "objnomtl"; // one file, no .mtl beside it
  case MeshFormat::glb:
    return "glb2"; // not used: tait writes GLB itself (glb_bytes)
  case MeshFormat::stl:
    return "stlb";
  case MeshFormat::ply:
    return "plyb";
  }
  return "glb2";
}

/// Property names in a PLY header (to report attributes assimp does not surface).
std::vector<std::string> ply_vertex_properties(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> names;
  std::string line;
  bool in_vertex = false;
  while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "element") {
      std::string element;
      words >> element;
      in_vertex = element == "vertex";
    } else if (word == "property" && in_vertex) {
      std::string type, name;
      words >> type >> name;
      names.push_back(name);
    }
  }
  return names;
}

} // namespace

std::string mesh_format_extension(MeshFormat format) {
  return to_string(format);
}

void export_mesh(const std::string& path, const TriangleMesh& mesh, MeshFormat format) {
  check_finite(mesh, path);
  if (format == MeshFormat::ply) {
    write_file_atomically(path, ply_bytes(mesh));
    return;
  }
  if (format == MeshFormat::glb) {
    write_file_atomically(path, glb_bytes(mesh));
    return;
  }
  const bool with_normals = mesh.normals.size() == mesh.positions.size() &&
                            !mesh.positions.empty() && format != MeshFormat::stl;
  std::unique_ptr<aiScene> scene = make_scene(mesh, with_normals);
  // Exported to memory and written by our own checked writer: assimp's file writer does not
  // check its stream, so on a full disk it published truncated OBJ/STL files with exit 0.
  Assimp::Exporter exporter;
  const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), assimp_id(format));
  if (!blob || !blob->data)
    throw RunError(path + ": cannot write mesh: " + exporter.GetErrorString());
  write_file_atomically(path, std::string(static_cast<const char*>(blob->data), blob->size));
}

bool host_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

// Reads a binary little-endian PLY triangle mesh (what tait writes: scalar vertex properties,
// faces as "list uchar int|uint"), welding nothing. False when the file has another layout, so
// the caller falls back to assimp. assimp 5.2's binary PLY reader misreads some valid files
// (face indices taken from the wrong bytes), so tait's own meshes are read here.
bool read_binary_ply_mesh(const std::string& path, TriangleMesh& mesh, bool& normals) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  if (!std::getline(in, line) || line != "ply") return false;
  std::size_t vertices = 0, faces = 0, stride = 0, x_at = 0;
  bool little = false, in_vertex = false, in_face = false, face_ok = false, have_x = false;
  int x_count = 0;
  normals = false;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (keyword == "format") {
      std::string format;
      words >> format;
      little = format == "binary_little_endian";
    } else if (keyword == "element") {
      std::string name;
      std::size_t count = 0;
      words >> name >> count;
      in_vertex = name == "vertex";
      in_face = name == "face";
      if (in_vertex)
        vertices = count;
      else if (in_face)
        faces = count;
      else if (count > 0)
        return false; // other elements: leave to assimp
    } else if (keyword == "property") {
      std::string type, name;
      words >> type;
      if (in_vertex) {
        words >> name;
        if (type != "float" && type != "float32") return false;
        if (name == "x") {
          x_at = stride;
          have_x = true;
        }
        x_count += name == "x" || name == "y" || name == "z";
        normals = normals || name == "nx";
        stride += 4;
      } else if (in_face) {
        std::string count_type, index_type;
        words >> count_type >> index_type >> name;
        face_ok = type == "list" && (count_type == "uchar" || count_type == "uint8") &&
                  (index_type == "int" || index_type == "uint" || index_type == "int32" ||
                   index_type == "uint32");
      }
    } else if (keyword == "end_header") {
      break;
    }
  }
  if (!little || !have_x || x_count != 3 || x_at != 0 || (faces > 0 && !face_ok)) return false;
  std::vector<char> vertex_bytes(vertices * stride);
  if (!in.read(vertex_bytes.data(), static_cast<std::streamsize>(vertex_bytes.size())))
    return false;
  mesh.positions.resize(vertices);
  for (std::size_t v = 0; v < vertices; ++v) {
    float xyz[3];
    std::memcpy(xyz, &vertex_bytes[v * stride], sizeof xyz);
    mesh.positions[v] = {xyz[0], xyz[1], xyz[2]};
  }
  for (std::size_t f = 0; f < faces; ++f) {
    unsigned char n = 0;
    if (!in.read(reinterpret_cast<char*>(&n), 1)) return false;
    std::vector<std::uint32_t> idx(n);
    if (n > 0 && !in.read(reinterpret_cast<char*>(idx.data()), 4 * n)) return false;
    for (std::uint32_t i : idx)
      if (i >= vertices) return false;
    for (unsigned k = 2; k < n; ++k)
      mesh.triangles.push_back({idx[0], idx[k - 1], idx[k]});
  }
  return host_little_endian();
}

MeshSummary summarize_mesh_file(const std::string& path) {
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(path + ": cannot open mesh file");
  }
  MeshSummary s;
  TriangleMesh mesh;
  bool any_normals = false, any_colors = false, any_uv = false;
  const bool own_ply = read_binary_ply_mesh(path, mesh, any_normals);
  if (!own_ply) {
    mesh = TriangleMesh{};
    any_normals = false;
    Assimp::Importer importer;
    // No post-processing: assimp 5.2's aiProcess_Triangulate crashes on some valid all-triangle
    // PLY files (seen on tait's own meshes); polygons are fanned into triangles below instead.
    const aiScene* scene = importer.ReadFile(path, 0);
    if (!scene || !scene->mRootNode)
      throw InputError(path + ": not a readable mesh file (" + importer.GetErrorString() + ")");

    // Weld by exact position: STL is a triangle soup and OBJ/glTF readers split vertices by
    // normal; counts then match the mesh that was written.
    struct Key {
      float x, y, z;
      bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct Hash {
      std::size_t operator()(const Key& k) const {
        std::uint32_t a, b, c;
        std::memcpy(&a, &k.x, 4);
        std::memcpy(&b, &k.y, 4);
        std::memcpy(&c, &k.z, 4);
        return (static_cast<std::size_t>(a) * 73856093u) ^
               (static_cast<std::size_t>(b) * 19349663u) ^
               (static_cast<std::size_t>(c) * 83492791u);
      }
    };
    std::unordered_map<Key, std::uint32_t, Hash> index;
    for (unsigned int mi = 0; mi < scene->mNumMeshes; ++mi) {
      const aiMesh* m = scene->mMeshes[mi];
      any_normals = any_normals || m->HasNormals();
      any_colors = any_colors || m->HasVertexColors(0);
      any_uv = any_uv || m->HasTextureCoords(0);
      std::vector<std::uint32_t> remap(m->mNumVertices);
      for (unsigned int v = 0; v < m->mNumVertices; ++v) {
        const Key key{m->mVertices[v].x, m->mVertices[v].y, m->mVertices[v].z};
        auto [it, inserted] = index.emplace(key, static_cast<std::uint32_t>(mesh.positions.size()));
        if (inserted) mesh.positions.push_back({key.x, key.y, key.z});
        remap[v] = it->second;
      }
      for (unsigned int f = 0; f < m->mNumFaces; ++f) {
        const aiFace& face = m->mFaces[f];
        for (unsigned int k = 0; k < face.mNumIndices; ++k)
          if (face.mIndices[k] >= m->mNumVertices)
            throw InputError(path + ": face " + std::to_string(f) + " names vertex " +
                             std::to_string(face.mIndices[k]) + " of " +
                             std::to_string(m->mNumVertices));
        // Points and lines are not surface; polygons (quads from other tools) become a fan.
        for (unsigned int k = 2; k < face.mNumIndices; ++k)
          mesh.triangles.push_back(
              {remap[face.mIndices[0]], remap[face.mIndices[k - 1]], remap[face.mIndices[k]]});
      }
    }
  }
  const MeshMetrics metrics = compute_metrics(mesh);
  s.vertices = metrics.vertices;
  s.triangles = metrics.triangles;
  s.closed = metrics.closed;
  s.manifold = metrics.manifold;
  s.components = metrics.components;
  s.area = metrics.area;
  s.volume = metrics.volume;
  if (!mesh.positions.empty()) {
    s.bounds_min = mesh.positions[0];
    s.bounds_max = mesh.positions[0];
    for (const auto& p : mesh.positions)
      for (int k = 0; k < 3; ++k) {
        s.bounds_min[k] = std::min(s.bounds_min[k], p[k]);
        s.bounds_max[k] = std::max(s.bounds_max[k], p[k]);
      }
  }
  s.has_normals = any_normals;
  if (any_normals) s.vertex_attributes.push_back("normal");
  const std::string ext = path.size() >= 4 ? path.substr(path.size() - 4) : std::string();
  if (ext == ".ply" || ext == ".PLY") {
    const auto names = ply_vertex_properties(path);
    if (std::find(names.begin(), names.end(), "vx") != names.end())
      s.vertex_attributes.push_back("velocity");
  }
  if (ext == ".glb" || ext == ".GLB") {
    // assimp skips application-specific glTF attributes: look for tait's _VELOCITY directly.
    if (glb_has_velocity(path)) s.vertex_attributes.push_back("velocity");
  }
  if (any_colors) s.vertex_attributes.push_back("color");
  if (any_uv) s.vertex_attributes.push_back("texcoord");
  return s;
}

} // namespace tait::reconstruct
