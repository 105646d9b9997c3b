// tait_colliders against oracles: analytic placement, exact polyhedral volumes, the sphere and
// cup analytically, brute-force sample spacing. Tolerances and their reasons are stated at each
// assertion.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <unordered_map>

#include "tait/colliders/collider.h"
#include "tait/errors.h"
#include "tait/numbers.h"

namespace {

using tait::colliders::ColliderMesh;
using tait::colliders::ColliderPlacement;
using tait::colliders::load_collider;
using tait::colliders::sample_surface;
using tait::colliders::SignedDistanceField;
using tait::colliders::SolidTest;
using Vec3 = std::array<double, 3>;

using tait::kPi;

std::string mesh_path(const std::string& name) {
  return std::string(TAIT_SOURCE_DIR) + "/data/meshes/" + name;
}

std::string temp_dir() {
  const std::string dir = std::string(TAIT_BINARY_DIR) + "/tests/colliders_tmp";
  std::filesystem::create_directories(dir);
  return dir;
}

ColliderPlacement scaled(double s) {
  ColliderPlacement p;
  p.scale = s;
  return p;
}

double norm(const Vec3& v) {
  return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
}

double dist(const Vec3& a, const Vec3& b) {
  return norm({a[0] - b[0], a[1] - b[1], a[2] - b[2]});
}

bool has_warning(const ColliderMesh& m, const std::string& part) {
  for (const auto& w : m.warnings)
    if (w.find(part) != std::string::npos) return true;
  return false;
}

/// Radius of the largest origin-centred sphere inside the polyhedron: the smallest distance
/// from the origin to a face plane. An inscribed polyhedron (vertices on radius R) lies between
/// the spheres of radius r_in and R.
double inner_radius(const ColliderMesh& m) {
  double r = 1e300;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const Vec3 n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    r = std::min(r, std::abs(n[0] * a[0] + n[1] * a[1] + n[2] * a[2]) / norm(n));
  }
  return r;
}

/// Uniform random points on the mesh surface (area-weighted triangle, then uniform barycentric).
std::vector<Vec3> random_surface_points(const ColliderMesh& m, std::size_t count,
                                        std::uint32_t seed) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.vertices[t[0]], &b = m.vertices[t[1]], &c = m.vertices[t[2]];
    const Vec3 u{b[0] - a[0], b[1] - a[1], b[2] - a[2]}, v{c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    total += 0.5 * norm({u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                         u[0] * v[1] - u[1] * v[0]});
    cumulative.push_back(total);
  }
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<Vec3> out;
  for (std::size_t k = 0; k < count; ++k) {
    const auto it = std::lower_bound(cumulative.begin(), cumulative.end(), uni(rng) * total);
    const auto& t =
        m.triangles[std::min<std::size_t>(it - cumulative.begin(), m.triangles.size() - 1)];
    double s = uni(rng), r = uni(rng);
    if (s + r > 1.0) {
      s = 1.0 - s;
      r = 1.0 - r;
    }
    Vec3 p{};
    for (int i = 0; i < 3; ++i)
      p[i] = m.vertices[t[0]][i] + s * (m.vertices[t[1]][i] - m.vertices[t[0]][i]) +
             r * (m.vertices[t[2]][i] - m.vertices[t[0]][i]);
    out.push_back(p);
  }
  return out;
}

/// Largest distance from any probe to its nearest sample (cell-grid search over a 3x3x3 block
/// of cells of size `cell`; a probe with no sample within `cell` counts as infinitely far).
double largest_gap(const std::vector<Vec3>& samples, const std::vector<Vec3>& probes, double cell) {
  auto key = [cell](const Vec3& p, int dx, int dy, int dz) {
    const long long x = static_cast<long long>(std::floor(p[0] / cell)) + dx;
    const long long y = static_cast<long long>(std::floor(p[1] / cell)) + dy;
    const long long z = static_cast<long long>(std::floor(p[2] / cell)) + dz;
    return (x * 73856093LL) ^ (y * 19349663LL) ^ (z * 83492791LL);
  };
  std::unordered_multimap<long long, std::size_t> grid;
  for (std::size_t i = 0; i < samples.size(); ++i)
    grid.emplace(key(samples[i], 0, 0, 0), i);
  double worst = 0.0;
  for (const Vec3& p : probes) {
    double best = 1e300;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          auto range = grid.equal_range(key(p, dx, dy, dz));
          for (auto it = range.first; it != range.second; ++it)
            best = std::min(best, dist(p, samples[it->second]));
        }
    worst = std::max(worst, best > cell ? 1e300 : best);
  }
  return worst;
}

double smallest_pair_distance(const std::vector<Vec3>& s) {
  double best = 1e300;
  for (std::size_t i = 0; i < s.size(); ++i)
    for (std::size_t j = i + 1; j < s.size(); ++j)
      best = std::min(best, dist(s[i], s[j]));
  return best;
}

// Independent rotation oracle: rotate the vector about x, then about y, then about z, one
// elementary rotation at a time (not the library's composed matrix).
Vec3 rotate_sequentially(Vec3 p, const Vec3& degrees) {
  const double x = degrees[0] * kPi / 180, y = degrees[1] * kPi / 180, z = degrees[2] * kPi / 180;
  p = {p[0], std::cos(x) * p[1] - std::sin(x) * p[2], std::sin(x) * p[1] + std::cos(x) * p[2]};
  p = {std::cos(y) * p[0] + std::sin(y) * p[2], p[1], -std::sin(y) * p[0] + std::cos(y) * p[2]};
  p = {std::cos(z) * p[0] - std::sin(z) * p[1], std::sin(z) * p[0] + std::cos(z) * p[1], p[2]};
  return p;
}

bool contains_vertex(const ColliderMesh& m, const Vec3& p, double tol) {
  for (const auto& v : m.vertices)
    if (dist(v, p) <= tol) return true;
  return false;
}

TEST(Colliders, PlacementMovesBoxVerticesWhereTranslationRotationScaleSay) {
  // A hand-computed case: Rz(90) maps (x, y, z) to (-y, x, z); scale 2, then translate.
  ColliderPlacement quarter;
  quarter.rotation_degrees = {0, 0, 90};
  quarter.scale = 2.0;
  quarter.translation = {10, 0, 0};
  const ColliderMesh q = load_collider(mesh_path("box.obj"), quarter);
  // Tolerance 1e-12 m: double rounding of cos(90 deg) ~ 6e-17 times unit coordinates.
  EXPECT_TRUE(contains_vertex(q, {10 - 2 * 0.5, 2 * 0.5, 2 * 0.5}, 1e-12));  // from (.5,.5,.5)
  EXPECT_TRUE(contains_vertex(q, {10 - 2 * 0.5, -2 * 0.5, 2 * 0.5}, 1e-12)); // from (-.5,.5,.5)

  ColliderPlacement place;
  place.translation = {1.0, -2.0, 3.5};
  place.rotation_degrees = {30, 45, 60};
  place.scale = 0.25;
  const ColliderMesh m = load_collider(mesh_path("box.obj"), place);
  ASSERT_EQ(m.vertices.size(), 8u);
  ASSERT_EQ(m.triangles.size(), 12u);
  for (double x : {-0.5, 0.5})
    for (double y : {-0.5, 0.5})
      for (double z : {-0.5, 0.5}) {
        Vec3 p = rotate_sequentially({0.25 * x, 0.25 * y, 0.25 * z}, place.rotation_degrees);
        for (int i = 0; i < 3; ++i)
          p[i] += place.translation[i];
        EXPECT_TRUE(contains_vertex(m, p, 1e-12)) << x << " " << y << " " << z;
      }
  // A rigid motion with uniform scale: volume s^3, area 6 s^2 (1e-12: rounding only).
  EXPECT_NEAR(m.volume, 0.25 * 0.25 * 0.25, 1e-12);
  EXPECT_NEAR(m.area, 6 * 0.25 * 0.25, 1e-12);
  EXPECT_TRUE(m.closed && m.manifold && m.outward);
}

TEST(Colliders, BadPlacementIsAnInputError) {
  EXPECT_THROW(load_collider(mesh_path("box.obj"), scaled(0.0)), tait::InputError);
  EXPECT_THROW(load_collider(mesh_path("box.obj"), scaled(-1.0)), tait::InputError);
}

TEST(Colliders, BoxIsClosedOutwardWithExactVolume) {
  const ColliderMesh m = load_collider(mesh_path("box.obj"), scaled(3.0));
  EXPECT_TRUE(m.closed);
  EXPECT_TRUE(m.manifold);
  EXPECT_TRUE(m.outward);
  EXPECT_TRUE(m.warnings.empty()) << m.warnings.front();
  // Exact: the cube's volume is a sum of tetrahedra with coordinates +-1.5 (1e-12: rounding).
  EXPECT_NEAR(m.volume, 27.0, 1e-12);
  EXPECT_NEAR(m.area, 54.0, 1e-12);
  for (int i = 0; i < 3; ++i) {
    EXPECT_DOUBLE_EQ(m.min[i], -1.5);
    EXPECT_DOUBLE_EQ(m.max[i], 1.5);
  }
}

TEST(Colliders, SphereIsClosedOutwardAndItsVolumeIsWithinThePolyhedralBound) {
  const double R = 0.2;
  const ColliderMesh m = load_collider(mesh_path("sphere.obj"), scaled(R));
  EXPECT_TRUE(m.closed && m.manifold && m.outward);
  EXPECT_TRUE(m.warnings.empty());
  EXPECT_GE(m.triangles.size(), 1000u);
  // The inscribed polyhedron lies between the spheres of radius r_in and R, so its volume lies
  // between theirs (the polyhedral deficit bound), and so does its area.
  const double r_in = inner_radius(m);
  EXPECT_GT(r_in, 0.99 * R); // smooth enough: within 1% of R everywhere
  EXPECT_LE(m.volume, 4.0 / 3.0 * kPi * R * R * R);
  EXPECT_GE(m.volume, 4.0 / 3.0 * kPi * r_in * r_in * r_in);
  EXPECT_LE(m.area, 4.0 * kPi * R * R);
  std::printf("sphere R=%.2f: volume %.6g vs analytic %.6g (deficit %.3f%%), r_in/R = %.5f\n", R,
              m.volume, 4.0 / 3.0 * kPi * R * R * R,
              100 * (1 - m.volume / (4.0 / 3.0 * kPi * R * R * R)), r_in / R);
}

TEST(Colliders, OpenPlaneWarnsAndTheInsideTestRefusesIt) {
  const std::string path = mesh_path("open_plane.obj");
  const ColliderMesh m = load_collider(path, ColliderPlacement{});
  EXPECT_FALSE(m.closed);
  EXPECT_FALSE(m.outward);
  EXPECT_EQ(m.volume, 0.0);
  EXPECT_NEAR(m.area, 1.0, 1e-12);
  ASSERT_TRUE(has_warning(m, "not closed"));
  EXPECT_NE(m.warnings.front().find(path), std::string::npos);
  // An open mesh is still usable as an obstacle: it samples.
  EXPECT_FALSE(sample_surface(m, 0.1).empty());
  try {
    SolidTest test(m);
    FAIL() << "SolidTest accepted an open mesh";
  } catch (const tait::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_THROW(SignedDistanceField(m, 0.05, 0.1), tait::InputError);
}

TEST(Colliders, InvertedAndStlMeshesAreFixedAndWelded) {
  const ColliderMesh box = load_collider(mesh_path("box.obj"), ColliderPlacement{});
  // Inside out: every triangle reversed. Loading reverses it back and says so.
  const std::string inverted = temp_dir() + "/inverted_box.obj";
  {
    std::ofstream f(inverted);
    for (const auto& v : box.vertices)
      f << "v " << v[0] << " " << v[1] << " " << v[2] << "\n";
    for (const auto& t : box.triangles)
      f << "f " << t[0] + 1 << " " << t[2] + 1 << " " << t[1] + 1 << "\n";
  }
  const ColliderMesh inv = load_collider(inverted, ColliderPlacement{});
  EXPECT_TRUE(inv.outward);
  EXPECT_NEAR(inv.volume, 1.0, 1e-12);
  EXPECT_TRUE(has_warning(inv, "inside out"));
  // Two disjoint boxes, the second inside out: only that component is reversed (volume 2).
  const std::string pair = temp_dir() + "/box_pair.obj";
  {
    std::ofstream f(pair);
    for (double shift : {0.0, 3.0})
      for (const auto& v : box.vertices)
        f << "v " << v[0] + shift << " " << v[1] << " " << v[2] << "\n";
    for (const auto& t : box.triangles)
      f << "f " << t[0] + 1 << " " << t[1] + 1 << " " << t[2] + 1 << "\n";
    for (const auto& t : box.triangles)
      f << "f " << t[0] + 9 << " " << t[2] + 9 << " " << t[1] + 9 << "\n";
  }
  const ColliderMesh two = load_collider(pair, ColliderPlacement{});
  EXPECT_TRUE(two.outward);
  EXPECT_NEAR(two.volume, 2.0, 1e-12);
  EXPECT_TRUE(has_warning(two, "inside out"));
  EXPECT_TRUE(SolidTest(two).inside({3.0, 0.1, 0.2}));
  // ASCII STL: a triangle soup (36 corners); welding must give back 8 vertices, closed.
  const std::string stl = temp_dir() + "/box.stl";
  {
    std::ofstream f(stl);
    f << "solid box\n";
    for (const auto& t : box.triangles) {
      f << "facet normal 0 0 0\nouter loop\n";
      for (auto i : t)
        f << "vertex " << box.vertices[i][0] << " " << box.vertices[i][1] << " "
          << box.vertices[i][2] << "\n";
      f << "endloop\nendfacet\n";
    }
    f << "endsolid box\n";
  }
  const ColliderMesh s = load_collider(stl, ColliderPlacement{});
  EXPECT_EQ(s.vertices.size(), 8u);
  EXPECT_TRUE(s.closed && s.manifold && s.outward);
  EXPECT_NEAR(s.volume, 1.0, 1e-12);
}

TEST(Colliders, PlyIsReadAndANonManifoldMeshIsRefusedByTheInsideTest) {
  const ColliderMesh box = load_collider(mesh_path("box.obj"), ColliderPlacement{});
  // ASCII PLY of the box: same topology and volume.
  const std::string ply = temp_dir() + "/box.ply";
  {
    std::ofstream f(ply);
    f << "ply\nformat ascii 1.0\nelement vertex " << box.vertices.size()
      << "\nproperty float x\nproperty float y\nproperty float z\nelement face "
      << box.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
    for (const auto& v : box.vertices)
      f << v[0] << " " << v[1] << " " << v[2] << "\n";
    for (const auto& t : box.triangles)
      f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
  }
  const ColliderMesh p = load_collider(ply, ColliderPlacement{});
  EXPECT_TRUE(p.closed && p.manifold && p.outward);
  EXPECT_NEAR(p.volume, 1.0, 1e-12);
  // Three triangles on one edge (a "book" of three pages): not manifold.
  const std::string book = temp_dir() + "/book.obj";
  std::ofstream(book) << "v 0 0 0\nv 0 1 0\nv 1 0 0\nv -1 0 0\nv 0 0 1\n"
                         "f 1 2 3\nf 2 1 4\nf 1 2 5\n";
  const ColliderMesh b = load_collider(book, ColliderPlacement{});
  EXPECT_FALSE(b.manifold);
  EXPECT_TRUE(has_warning(b, "not manifold"));
  EXPECT_THROW(SolidTest{b}, tait::InputError);
}

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned v = bytes[i] << 16 | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                       (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += table[v >> 18 & 63];
    out += table[v >> 12 & 63];
    out += i + 1 < bytes.size() ? table[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

TEST(Colliders, GltfIsReadWithItsNodeTransform) {
  const ColliderMesh box = load_collider(mesh_path("box.obj"), ColliderPlacement{});
  std::vector<unsigned char> buffer;
  auto put = [&buffer](const void* data, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(data);
    buffer.insert(buffer.end(), b, b + n);
  };
  for (const auto& v : box.vertices)
    for (double c : v) {
      const float f = static_cast<float>(c);
      put(&f, 4);
    }
  for (const auto& t : box.triangles)
    for (auto i : t) {
      const std::uint16_t s = static_cast<std::uint16_t>(i);
      put(&s, 2);
    }
  // glTF 2.0, one node translated by (0, 5, 0) holding the box; the reader must apply it.
  const std::string gltf = temp_dir() + "/box.gltf";
  std::ofstream(gltf)
      << R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
      << R"("nodes":[{"mesh":0,"translation":[0,5,0]}],)"
      << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
      << R"("accessors":[{"bufferView":0,"componentType":5126,"count":8,"type":"VEC3",)"
      << R"("min":[-0.5,-0.5,-0.5],"max":[0.5,0.5,0.5]},)"
      << R"({"bufferView":1,"componentType":5123,"count":36,"type":"SCALAR"}],)"
      << R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":96},)"
      << R"({"buffer":0,"byteOffset":96,"byteLength":72}],)"
      << R"("buffers":[{"byteLength":168,"uri":"data:application/octet-stream;base64,)"
      << base64(buffer) << R"("}]})";
  const ColliderMesh g = load_collider(gltf, ColliderPlacement{});
  EXPECT_EQ(g.vertices.size(), 8u);
  EXPECT_TRUE(g.closed && g.manifold && g.outward);
  EXPECT_NEAR(g.volume, 1.0, 1e-6); // float positions: exact for +-0.5, 1e-6 is slack
  EXPECT_NEAR(g.min[1], 4.5, 1e-6);
  EXPECT_NEAR(g.max[1], 5.5, 1e-6);
}

TEST(Colliders, BadFilesAreInputErrorsNamingTheFile) {
  const std::string missing = temp_dir() + "/no_such_mesh.obj";
  const std::string garbage = temp_dir() + "/garbage.ply";
  const std::string empty = temp_dir() + "/empty.obj";
  {
    std::ofstream(garbage) << "ply\nformat nonsense 9.9\nthis is not a mesh\n";
    std::ofstream(empty) << "# nothing here\n";
  }
  for (const std::string& path : {missing, garbage, empty}) {
    try {
      load_collider(path, ColliderPlacement{});
      ADD_FAILURE() << path << " was accepted";
    } catch (const tait::InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": cannot read mesh: ", 0), 0u) << what;
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    }
  }
}

TEST(Colliders, SphereSamplesCoverTheSurfaceWithoutCrowding) {
  const double R = 0.2, h = 0.01;
  const ColliderMesh m = load_collider(mesh_path("sphere.obj"), scaled(R));
  const auto samples = sample_surface(m, h);
  EXPECT_EQ(samples, sample_surface(m, h)); // deterministic

  // Coverage: every one of 200k random surface points within 0.75 h of a sample. The rejection
  // radius 0.7 h makes the sampling maximal up to the candidate lattice, whose points are within
  // 0.08 h / sqrt(3) = 0.046 h of any surface point, so the bound is 0.746 h.
  const auto probes = random_surface_points(m, 200000, 12345);
  const double gap = largest_gap(samples, probes, h);
  EXPECT_LT(gap, 0.75 * h);
  // Crowding: no two samples closer than the rejection radius (brute force over all pairs).
  const double closest = smallest_pair_distance(samples);
  EXPECT_GE(closest, tait::colliders::kSampleRejectionFraction * h * (1 - 1e-12));
  // Count: random-order disk rejection packs like random sequential adsorption (jamming
  // coverage 0.547 of discs of radius 0.35 h: 0.697 / 0.7^2 = 1.42 per h^2); the band [1.2, 1.7]
  // allows for the ordered lattice candidates and the triangle seams.
  const double ratio = samples.size() / (m.area / (h * h));
  EXPECT_GT(ratio, 1.2);
  EXPECT_LT(ratio, 1.7);
  std::printf("sphere R=%.2f h=%.3f: %zu samples, %.3f per area/h^2, largest gap %.3f h, "
              "closest pair %.3f h\n",
              R, h, samples.size(), ratio, gap / h, closest / h);
  // On the surface: every sample within the polyhedron's distance of the sphere.
  for (const Vec3& p : samples)
    ASSERT_LE(std::abs(norm(p) - R), R - inner_radius(m) + 1e-12);
}

TEST(Colliders, BoxSamplesCoverEdgesAndCorners) {
  const double h = 0.02;
  const ColliderMesh m = load_collider(mesh_path("box.obj"), scaled(0.3));
  const auto samples = sample_surface(m, h);
  const double gap = largest_gap(samples, random_surface_points(m, 100000, 7), h);
  EXPECT_LT(gap, 0.75 * h); // same bound as on the sphere
  EXPECT_GE(smallest_pair_distance(samples), 0.7 * h * (1 - 1e-12));
  std::printf("box 0.3 m h=%.3f: %zu samples, %.3f per area/h^2, largest gap %.3f h\n", h,
              samples.size(), samples.size() / (m.area / (h * h)), gap / h);
}

TEST(Colliders, SolidTestAgreesWithTheAnalyticSphereAwayFromTheSurface) {
  const double R = 0.2;
  const ColliderMesh m = load_collider(mesh_path("sphere.obj"), scaled(R));
  const SolidTest solid(m);
  // The polyhedron lies between radius r_in and R: points with |r - R| > R - r_in have a known
  // answer; margin 1e-9 m for rounding.
  const double tess = R - inner_radius(m) + 1e-9;
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> uni(-1.5 * R, 1.5 * R);
  int tested = 0, wrong = 0;
  double worst_distance = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Vec3 p{uni(rng), uni(rng), uni(rng)};
    const double r = norm(p);
    // Distance to the polyhedron differs from the sphere's |r - R| by at most the tessellation.
    worst_distance = std::max(worst_distance, std::abs(solid.distance(p) - std::abs(r - R)));
    if (std::abs(r - R) <= tess) continue;
    ++tested;
    if (solid.inside(p) != (r < R)) ++wrong;
  }
  EXPECT_GT(tested, 15000);
  EXPECT_EQ(wrong, 0);
  EXPECT_LE(worst_distance, tess);
  std::printf("SolidTest: %d points, %d wrong; distance within %.2e m of |r-R| (bound %.2e)\n",
              tested, wrong, worst_distance, tess);
}

TEST(Colliders, ConcurrentQueriesGiveTheSerialAnswers) {
  const ColliderMesh m = load_collider(mesh_path("sphere.obj"), scaled(0.2));
  const SolidTest solid(m);
  const SignedDistanceField sdf(m, 0.01, 0.03);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> uni(-0.25, 0.25);
  std::vector<Vec3> points(4000);
  for (auto& p : points)
    p = {uni(rng), uni(rng), uni(rng)};
  std::vector<double> serial(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    serial[i] = (solid.inside(points[i]) ? 1.0 : 0.0) + solid.distance(points[i]) +
                sdf.signed_distance(points[i]) + sdf.gradient(points[i])[0];
  // Four threads over the same objects (2 cores: still interleaved): bitwise equal results.
  std::vector<double> parallel(points.size());
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (std::size_t i = t; i < points.size(); i += 4)
        parallel[i] = (solid.inside(points[i]) ? 1.0 : 0.0) + solid.distance(points[i]) +
                      sdf.signed_distance(points[i]) + sdf.gradient(points[i])[0];
    });
  for (auto& th : threads)
    th.join();
  EXPECT_EQ(serial, parallel);
}

TEST(Colliders, CupHollowIsNotInsideItsWallAndBottomAre) {
  const ColliderMesh m = load_collider(mesh_path("cup.obj"), ColliderPlacement{});
  EXPECT_TRUE(m.closed && m.manifold && m.outward);
  // Exact polygonal volume: 64-gon area (n/2) sin(2 pi / n) r^2 times heights. Tolerance 1e-7:
  // cup.obj stores 9 significant digits (5e-10 relative per coordinate, ~4e-8 measured).
  const double n = 64, k = n / 2 * std::sin(2 * kPi / n);
  EXPECT_NEAR(m.volume, k * (1.0 * 1.0 * 1.2 - 0.9 * 0.9 * 1.1), 1e-7);
  const SolidTest solid(m);
  // Cup: outer radius 1, height 1.2, wall 0.1 (0.9 < r < 1), bottom 0.1 (0 < y < 0.1). Points
  // are kept 0.02 from every face (the 64-gon's chords cut at most 1 - cos(pi/64) = 0.0012 in).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  int counts[4] = {0, 0, 0, 0}, wrong = 0;
  for (int i = 0; i < 8000; ++i) {
    const double a = 2 * kPi * uni(rng);
    const int kind = i % 4;
    double r = 0, y = 0;
    if (kind == 0) { // hollow
      r = 0.88 * std::sqrt(uni(rng));
      y = 0.12 + 1.06 * uni(rng);
    } else if (kind == 1) { // wall
      r = 0.92 + 0.06 * uni(rng);
      y = 0.02 + 1.16 * uni(rng);
    } else if (kind == 2) { // bottom
      r = 0.98 * std::sqrt(uni(rng));
      y = 0.02 + 0.06 * uni(rng);
    } else { // outside: around, above or below
      r = 1.02 + 0.5 * uni(rng);
      y = -0.3 + 1.8 * uni(rng);
    }
    const bool expect_inside = kind == 1 || kind == 2;
    ++counts[kind];
    if (solid.inside({r * std::cos(a), y, r * std::sin(a)}) != expect_inside) ++wrong;
  }
  EXPECT_EQ(wrong, 0);
  // Right above the rim centre and at the cup's centre: outside the solid.
  EXPECT_FALSE(solid.inside({0, 0.6, 0}));
  EXPECT_FALSE(solid.inside({0, 1.3, 0}));
  EXPECT_TRUE(solid.inside({0.95, 1.19, 0}));
}

TEST(Colliders, SignedDistanceFieldMatchesTheAnalyticSphere) {
  const double R = 0.2, voxel = 0.01, band = 0.04;
  const ColliderMesh m = load_collider(mesh_path("sphere.obj"), scaled(R));
  const SignedDistanceField sdf(m, voxel, band);
  const SolidTest solid(m);
  EXPECT_DOUBLE_EQ(sdf.band(), band);
  double worst_vs_mesh = 0.0;
  const double tess = R - inner_radius(m);
  std::mt19937 rng(2024);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double worst = 0.0, worst_normal = 0.0;
  int wrong_sign = 0, tested = 0;
  for (int k = 0; k < 20000; ++k) {
    Vec3 dir{uni(rng), uni(rng), uni(rng)};
    const double l = norm(dir);
    if (l < 1e-3 || l > 1) continue;
    const double r = R + 0.03 * uni(rng); // within 3 voxels of the surface, inside the band
    const Vec3 p{dir[0] / l * r, dir[1] / l * r, dir[2] / l * r};
    const double d = sdf.signed_distance(p);
    ++tested;
    worst = std::max(worst, std::abs(d - (r - R)));
    // Against the exact signed distance to the polyhedron itself (CGAL): OpenVDB's own error.
    const double exact = solid.inside(p) ? -solid.distance(p) : solid.distance(p);
    worst_vs_mesh = std::max(worst_vs_mesh, std::abs(d - exact));
    if (std::abs(r - R) > tess + 0.2 * voxel && (d < 0) != (r < R)) ++wrong_sign;
    const Vec3 g = sdf.gradient(p);
    worst_normal =
        std::max(worst_normal, 1.0 - (g[0] * dir[0] + g[1] * dir[1] + g[2] * dir[2]) / l);
  }
  // Value within 0.2 voxel of the analytic distance: the tessellation (tess ~ 0.03 voxel here)
  // plus trilinear interpolation of float distances between voxel centres.
  EXPECT_LT(worst, 0.2 * voxel);
  // Against the mesh's exact distance: trilinear interpolation and float storage only.
  EXPECT_LT(worst_vs_mesh, 0.1 * voxel);
  EXPECT_EQ(wrong_sign, 0);
  // Normals within ~8 degrees (1 - cos 8 deg = 0.01) of the radial direction.
  EXPECT_LT(worst_normal, 0.01);
  // Beyond the band: +band outside, -band inside.
  EXPECT_DOUBLE_EQ(sdf.signed_distance({0.5, 0, 0}), band);
  EXPECT_DOUBLE_EQ(sdf.signed_distance({0, 0, 0}), -band);
  std::printf("SDF (voxel %.3f, band %.3f): %d points within 3 voxels, worst |error| %.3f voxel "
              "vs sphere (tessellation %.3f voxel), %.3f voxel vs mesh, worst 1-cos(normal) "
              "%.2e\n",
              voxel, band, tested, worst / voxel, tess / voxel, worst_vs_mesh / voxel,
              worst_normal);
}

} // namespace
