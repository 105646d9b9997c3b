// Reading a collider mesh file through assimp (the only translation unit that includes assimp)
// and placing it in the world.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <unordered_map>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include "internal.h"
#include "tait/errors.h"
#include "tait/numbers.h"

namespace tait::colliders {
namespace {

using Vec3 = std::array<double, 3>;
using Mat3 = std::array<Vec3, 3>;

Mat3 multiply(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        c[i][j] += a[i][k] * b[k][j];
  return c;
}

/// R = Rz * Ry * Rx: rotation about the fixed x axis first, then y, then z.
Mat3 rotation(const Vec3& degrees) {
  const double x = degrees[0] * kPi / 180.0, y = degrees[1] * kPi / 180.0,
               z = degrees[2] * kPi / 180.0;
  const Mat3 rx{{{1, 0, 0}, {0, std::cos(x), -std::sin(x)}, {0, std::sin(x), std::cos(x)}}};
  const Mat3 ry{{{std::cos(y), 0, std::sin(y)}, {0, 1, 0}, {-std::sin(y), 0, std::cos(y)}}};
  const Mat3 rz{{{std::cos(z), -std::sin(z), 0}, {std::sin(z), std::cos(z), 0}, {0, 0, 1}}};
  return multiply(rz, multiply(ry, rx));
}

struct Key {
  double x, y, z;
  bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct KeyHash {
  std::size_t operator()(const Key& k) const {
    std::uint64_t a, b, c;
    std::memcpy(&a, &k.x, 8);
    std::memcpy(&b, &k.y, 8);
    std::memcpy(&c, &k.z, 8);
    return static_cast<std::size_t>(a * 0x9E3779B97F4A7C15ull ^ b * 0xC2B2AE3D27D4EB4Full ^
                                    c * 0x165667B19E3779F9ull);
  }
};

/// Collects the triangles of every mesh under `node`, transformed by the node hierarchy.
struct Collector {
  const aiScene* scene;
  std::vector<Vec3> vertices;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::unordered_map<Key, std::uint32_t, KeyHash> index;
  std::size_t non_polygons = 0;
  std::size_t degenerate = 0;

  std::uint32_t weld(const aiVector3D& p) {
    // Exact-position welding: STL is a triangle soup and OBJ/glTF readers split vertices by
    // normal or texture coordinate; the collider needs the shared topology.
    const Key k{p.x + 0.0, p.y + 0.0, p.z + 0.0}; // + 0.0: -0 and 0 weld
    auto [it, fresh] = index.try_emplace(k, static_cast<std::uint32_t>(vertices.size()));
    if (fresh) vertices.push_back({k.x, k.y, k.z});
    return it->second;
  }

  void visit(const aiNode* node, const aiMatrix4x4& parent) {
    const aiMatrix4x4 m = parent * node->mTransformation;
    for (unsigned i = 0; i < node->mNumMeshes; ++i) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[i]];
      std::vector<std::uint32_t> ids(mesh->mNumVertices);
      for (unsigned v = 0; v < mesh->mNumVertices; ++v)
        ids[v] = weld(m * mesh->mVertices[v]);
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices < 3) {
          ++non_polygons;
          continue;
        }
        // Polygons are fanned here rather than by aiProcess_Triangulate: assimp 5.2's
        // triangulation crashes on some valid all-triangle PLY files (reconstruct/src/export.cpp).
        for (unsigned k = 1; k + 1 < face.mNumIndices; ++k) {
          const std::array<std::uint32_t, 3> t{ids[face.mIndices[0]], ids[face.mIndices[k]],
                                               ids[face.mIndices[k + 1]]};
          if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
            ++degenerate;
            continue;
          }
          triangles.push_back(t);
        }
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c)
      visit(node->mChildren[c], m);
  }
};

bool finite(const Vec3& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

} // namespace

ColliderMesh load_collider(const std::string& path, const ColliderPlacement& placement) {
  const std::string prefix = path + ": cannot read mesh: ";
  if (!(placement.scale > 0.0) || !std::isfinite(placement.scale) ||
      !finite(placement.translation) || !finite(placement.rotation_degrees))
    throw InputError(path + ": bad placement: scale must be > 0 and all numbers finite");
  {
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw InputError(prefix + "cannot open file");
  }
  Assimp::Importer importer;
  // Identical vertices are joined within each mesh, and across meshes by the exact-position
  // weld; points and lines are dropped in Collector::visit (a collider is a surface).
  const aiScene* scene = importer.ReadFile(path, aiProcess_JoinIdenticalVertices);
  if (!scene || !scene->mRootNode) {
    std::string msg = importer.GetErrorString();
    for (char& c : msg)
      if (c == '\n' || c == '\r') c = ' ';
    throw InputError(prefix + (msg.empty() ? "not a mesh file" : msg));
  }
  Collector collect{scene, {}, {}, {}, 0, 0};
  collect.visit(scene->mRootNode, aiMatrix4x4());
  if (collect.triangles.empty()) throw InputError(prefix + "no triangles in the file");

  ColliderMesh mesh;
  mesh.source = path;
  const Mat3 r = rotation(placement.rotation_degrees);
  mesh.vertices.reserve(collect.vertices.size());
  for (const Vec3& p : collect.vertices) {
    Vec3 q{};
    for (int i = 0; i < 3; ++i)
      q[i] = placement.translation[i] +
             placement.scale * (r[i][0] * p[0] + r[i][1] * p[1] + r[i][2] * p[2]);
    if (!finite(q)) throw InputError(prefix + "non-finite vertex position");
    mesh.vertices.push_back(q);
  }
  mesh.triangles = std::move(collect.triangles);
  if (collect.non_polygons > 0)
    mesh.warnings.push_back(path + ": " + std::to_string(collect.non_polygons) +
                            " point or line primitives ignored");
  if (collect.degenerate > 0)
    mesh.warnings.push_back(path + ": " + std::to_string(collect.degenerate) +
                            " degenerate triangles (repeated vertex) dropped");
  detail::check_mesh(mesh);
  return mesh;
}

} // namespace tait::colliders
